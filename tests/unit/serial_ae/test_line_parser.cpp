// The AE board's line protocol on byte buffers: no device, no timing.
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "aecal/core/error.hpp"
#include "aecal/serial_ae/line_parser.hpp"

using aecal::AeReading;
using namespace aecal::serial_ae;

namespace {

std::vector<AeReading> feedAll(LineParser& parser, std::string_view bytes) {
  std::vector<AeReading> out;
  parser.feed(bytes, out);
  return out;
}

LineFault faultOf(std::string_view line, const LineFormat& format = {}) {
  return parseLine(line, format).fault;
}

}  // namespace

TEST_CASE("default line ntotal,DLY,ES,TC parses into the reading's fields", "[serial_ae][parser]") {
  const LineResult r = parseLine("128,1043,64,87", LineFormat{});
  REQUIRE(r.fault == LineFault::None);
  REQUIRE(r.reading);
  CHECK(r.reading->ntotal == 128);
  CHECK(r.reading->dly_samples == 1043.0);
  CHECK(r.reading->es == 64);
  CHECK(r.reading->tc == 87);
  CHECK(r.reading->t_s == 0.0);  // stamping is the sensor's job

  // Decimal DLY, blanks around fields, an explicit '+'.
  const LineResult d = parseLine(" 128 , 1043.25\t,+64 , 87 ", LineFormat{});
  REQUIRE(d.reading);
  CHECK(d.reading->dly_samples == 1043.25);  // exactly representable in binary
  CHECK(d.reading->es == 64);
}

TEST_CASE("line ends: LF, CR and CRLF, and blank lines are ignored, not faults",
          "[serial_ae][parser]") {
  LineParser parser;
  const auto out = feedAll(parser, "128,1,1,1\r\n128,2,2,2\n128,3,3,3\r\n\n   \n");
  REQUIRE(out.size() == 3);
  CHECK(out[2].dly_samples == 3.0);
  CHECK(parser.stats().lines_ok == 3);
  // Each \r\n closes the line at \r and an empty line at \n; plus "\n" and "   \n".
  CHECK(parser.stats().empty_lines == 4);
  CHECK(parser.stats().rejected() == 0);
  CHECK(parser.stats().summary().empty());
}

TEST_CASE("a partial line is kept until its end arrives, however the stream is cut",
          "[serial_ae][parser]") {
  const std::string stream = "128,1043,64,87\n128,1044.5,65,90\r\nxx,1,1,1\n\x01\x02\n128,7,7,7\n";
  LineParser reference;
  const auto expected = feedAll(reference, stream);
  REQUIRE(expected.size() == 3);

  SECTION("every single cut point") {
    for (std::size_t cut = 0; cut <= stream.size(); ++cut) {
      LineParser parser;
      std::vector<AeReading> out;
      parser.feed(std::string_view(stream).substr(0, cut), out);
      parser.feed(std::string_view(stream).substr(cut), out);
      REQUIRE(out.size() == expected.size());
      for (std::size_t i = 0; i < out.size(); ++i)
        CHECK(out[i].dly_samples == expected[i].dly_samples);
      CHECK(parser.stats() == reference.stats());
    }
  }
  SECTION("one byte at a time") {
    LineParser parser;
    std::vector<AeReading> out;
    for (const char c : stream) {
      parser.feed(std::string_view(&c, 1), out);
    }
    CHECK(out.size() == expected.size());
    CHECK(parser.stats() == reference.stats());
  }
  SECTION("a partial line produces nothing until completed") {
    LineParser parser;
    CHECK(feedAll(parser, "128,10").empty());
    CHECK(parser.partialBytes() == 6);
    const auto out = feedAll(parser, "43,64,87\n");
    REQUIRE(out.size() == 1);
    CHECK(out[0].dly_samples == 1043.0);
    CHECK(parser.partialBytes() == 0);
  }
}

TEST_CASE("garbage bytes make a garbage line, counted, and the next line still parses",
          "[serial_ae][parser]") {
  LineParser parser;
  const std::string noise =
      std::string("\x00\xff\xfe", 3) + "128,1,2,3\n" + "\x1b[0m\n" + "128,1043,64,87\n";
  const auto out = feedAll(parser, noise);
  REQUIRE(out.size() == 1);
  CHECK(out[0].tc == 87);
  CHECK(parser.stats().garbage == 2);
  CHECK(parser.stats().summary() == "2 garbage lines");
  // The message shows the offending bytes escaped, so it can be printed.
  CHECK(parser.lastRejection().find("\\x1b") != std::string::npos);
  CHECK(faultOf(std::string("128,1,2,3\x7f")) == LineFault::Garbage);
}

TEST_CASE("overlong lines are discarded unread and the buffer stays bounded",
          "[serial_ae][parser]") {
  LineFormat format;
  format.max_line_bytes = 32;
  LineParser parser(format);
  const std::string line32 = "128,1043,64,87" + std::string(18, ' ');  // exactly the bound
  REQUIRE(line32.size() == 32);
  CHECK(feedAll(parser, line32 + "\n").size() == 1);
  CHECK(parser.stats().overlong == 0);

  // One byte over the bound; a valid-looking tail must not be parsed as a line.
  CHECK(feedAll(parser, line32 + " \n").empty());
  CHECK(parser.stats().overlong == 1);
  CHECK(feedAll(parser, std::string(5000, '9') + "128,1,2,3\n128,5,5,5\n").size() == 1);
  CHECK(parser.stats().overlong == 2);

  // A stream with no line end at all never holds more than the bound.
  for (int i = 0; i < 100; ++i) {
    feedAll(parser, std::string(1000, '7'));
    REQUIRE(parser.partialBytes() <= format.max_line_bytes);
  }
  CHECK(parser.stats().overlong == 3);  // counted once per line, not per chunk
  CHECK(parser.stats().summary() == "3 overlong");
}

TEST_CASE("wrong field counts and non-numeric fields are faults, never readings",
          "[serial_ae][parser]") {
  CHECK(faultOf("128,1043,64") == LineFault::FieldCount);
  CHECK(faultOf("128,1043,64,87,5") == LineFault::FieldCount);
  CHECK(faultOf("AE board v1.2 ready") == LineFault::FieldCount);
  CHECK(faultOf("128,abc,64,87") == LineFault::NonNumeric);
  CHECK(faultOf("12x,1043,64,87") == LineFault::NonNumeric);
  CHECK(faultOf("128,1043,64.5,87") == LineFault::NonNumeric);  // ES is an element index
  CHECK(faultOf("128,1043,,87") == LineFault::NonNumeric);
  CHECK(faultOf("128,0x10,64,87") == LineFault::NonNumeric);
  CHECK(faultOf("128,1 2,64,87") == LineFault::NonNumeric);

  const LineResult r = parseLine("128,1043,sixty,87", LineFormat{});
  CHECK_FALSE(r.reading);
  CHECK(r.detail.find("es") != std::string::npos);
  CHECK(r.detail.find("sixty") != std::string::npos);
}

TEST_CASE("out-of-range fields are faults: limits, ES vs ntotal, non-finite DLY",
          "[serial_ae][parser]") {
  CHECK(faultOf("0,1043,1,87") == LineFault::OutOfRange);     // ntotal >= 1
  CHECK(faultOf("4097,1043,1,87") == LineFault::OutOfRange);  // ntotal <= 4096
  CHECK(faultOf("128,-1,64,87") == LineFault::OutOfRange);    // DLY >= 0
  CHECK(faultOf("128,65535.5,64,87") == LineFault::OutOfRange);
  CHECK(faultOf("128,inf,64,87") == LineFault::OutOfRange);
  CHECK(faultOf("128,nan,64,87") == LineFault::OutOfRange);
  CHECK(faultOf("128,1e400,64,87") == LineFault::OutOfRange);  // overflows double
  CHECK(faultOf("128,1043,129,87") == LineFault::OutOfRange);  // ES <= ntotal
  CHECK(faultOf("128,1043,-3,87") == LineFault::OutOfRange);
  CHECK(faultOf("128,1043,0,5") == LineFault::OutOfRange);             // ES = 0 only without counts
  CHECK(faultOf("128,1043,64,-1") == LineFault::OutOfRange);           // TC >= 0
  CHECK(faultOf("128,1043,64,99999999999") == LineFault::OutOfRange);  // overflows int

  // The edges themselves are valid.
  CHECK(faultOf("1,0,1,0") == LineFault::None);
  CHECK(faultOf("4096,65535,4096,65535") == LineFault::None);
  CHECK(faultOf("128,1043,0,0") == LineFault::None);  // no element above threshold
  CHECK(faultOf("128,1043,128,1") == LineFault::None);

  LineParser parser;
  feedAll(parser, "128,1043,129,87\n");
  CHECK(parser.stats().out_of_range == 1);
  CHECK(parser.lastRejection().find("129") != std::string::npos);
}

TEST_CASE("each fault category is counted separately and summarised", "[serial_ae][parser]") {
  LineFormat format;
  format.max_line_bytes = 16;
  LineParser parser(format);
  const auto out = feedAll(parser,
                           "\x01\n\x02\n\x03\n"      // 3 garbage
                           "12345678901234567890\n"  // 1 overlong
                           "1,2\n"                   // 1 field count
                           "a,b,c,d\nx,1,1,1\n"      // 2 non-numeric
                           "0,1,1,1\n"               // 1 out of range
                           "128,1043,64,87\n");      // 1 valid
  CHECK(out.size() == 1);
  const ParserStats& s = parser.stats();
  CHECK(s.garbage == 3);
  CHECK(s.overlong == 1);
  CHECK(s.field_count == 1);
  CHECK(s.non_numeric == 2);
  CHECK(s.out_of_range == 1);
  CHECK(s.rejected() == 8);
  CHECK(s.summary() ==
        "3 garbage lines, 1 overlong, 1 with wrong field count, 2 non-numeric, 1 out of range");
  const ParserStats before = s;
  feedAll(parser, "\x04\n");
  CHECK(parser.stats().since(before).garbage == 1);
  CHECK(parser.stats().since(before).rejected() == 1);
}

TEST_CASE("resync drops the cut first line even when the cut looks valid", "[serial_ae][parser]") {
  LineParser parser;
  parser.resync();
  // Opening mid-line of "128,1043,12,87": the tail "28,1043,12,87" is a plausible reading.
  const auto out = feedAll(parser, "28,1043,12,87\n128,1043,12,87\n");
  REQUIRE(out.size() == 1);
  CHECK(out[0].ntotal == 128);
  CHECK(parser.stats().resync == 1);
  CHECK(parser.stats().rejected() == 0);
  // Opening exactly at a line start costs nothing but the blank line.
  LineParser aligned;
  aligned.resync();
  CHECK(feedAll(aligned, "\n128,1,1,1\n").size() == 1);
  CHECK(aligned.stats().resync == 0);
}

TEST_CASE("configurable column order, separator and skipped columns", "[serial_ae][parser]") {
  SECTION("semicolons, permuted, with a frame counter to skip") {
    const LineFormat f = LineFormat::fromSpec("skip;TC;es;dly;NTOTAL", ';');
    CHECK(f.spec() == "skip;tc;es;dly;ntotal");
    const LineResult r = parseLine("frame12;87;64;1043;128", f);
    REQUIRE(r.reading);
    CHECK(r.reading->tc == 87);
    CHECK(r.reading->es == 64);
    CHECK(r.reading->dly_samples == 1043.0);
    CHECK(r.reading->ntotal == 128);
    CHECK(parseLine("128,1043,64,87", f).fault == LineFault::FieldCount);
  }
  SECTION("blank separator means runs of blanks and tabs") {
    const LineFormat f = LineFormat::fromSpec("ntotal dly es tc", ' ');
    const LineResult r = parseLine("  128   1043\t64 87", f);
    REQUIRE(r.reading);
    CHECK(r.reading->tc == 87);
  }
  SECTION("invalid specs say what is wrong") {
    CHECK_THROWS_AS(LineFormat::fromSpec("ntotal,dly,es"), aecal::InvalidArgument);
    CHECK_THROWS_AS(LineFormat::fromSpec("ntotal,dly,es,tc,tc"), aecal::InvalidArgument);
    CHECK_THROWS_WITH(LineFormat::fromSpec("ntotal,delay,es,tc"),
                      Catch::Contains("unknown column 'delay'"));
    CHECK_THROWS_WITH(LineFormat::fromSpec("ntotal.dly.es.tc", '.'), Catch::Contains("separator"));
    LineFormat tiny;
    tiny.max_line_bytes = 2;
    CHECK_THROWS_AS(LineParser(tiny), aecal::InvalidArgument);
  }
}

TEST_CASE("formatLine is the inverse of parseLine on random valid readings",
          "[serial_ae][parser][formatter]") {
  std::mt19937_64 rng(20240517);  // fixed seed: reproducible
  std::uniform_int_distribution<int> ntotal_d(1, 4096);
  std::uniform_real_distribution<double> dly_d(0.0, 65535.0);
  std::uniform_int_distribution<int> tc_d(0, 65535);
  const std::vector<LineFormat> formats{LineFormat{},
                                        LineFormat::fromSpec("skip;tc;es;dly;ntotal", ';'),
                                        LineFormat::fromSpec("es tc dly ntotal", ' ')};
  for (const LineFormat& format : formats) {
    for (int i = 0; i < 500; ++i) {
      AeReading r;
      r.ntotal = ntotal_d(rng);
      r.es = std::uniform_int_distribution<int>(1, r.ntotal)(rng);
      r.tc = tc_d(rng);
      // Half integer DLYs (what a board sends), half arbitrary doubles.
      r.dly_samples = (i % 2 == 0) ? std::round(dly_d(rng)) : dly_d(rng);
      const std::string line = formatLine(r, format);
      REQUIRE(line.back() == '\n');
      REQUIRE(line.size() <= format.max_line_bytes);
      LineParser parser(format);
      const auto out = feedAll(parser, line);
      REQUIRE(out.size() == 1);
      CHECK(out[0].ntotal == r.ntotal);
      CHECK(out[0].dly_samples == r.dly_samples);  // shortest round-trip decimal: exact
      CHECK(out[0].es == r.es);
      CHECK(out[0].tc == r.tc);
    }
  }
  CHECK(formatLine(AeReading{128, 1043.0, 64, 87, 5.0}) == "128,1043,64,87\n");
}
