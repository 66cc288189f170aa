// Teach file (docs/formats.md "Teach file"): exact round trips over random poses and probes,
// files without the optional probe, and every rejection names the file, line, column and field.

#include <catch2/catch.hpp>

#include <random>
#include <string>

#include "aecal/core/error.hpp"
#include "aecal/io/teach_io.hpp"
#include "aecal_test/random.hpp"
#include "io_test_util.hpp"

using namespace aecal;
using test::catchParseError;
using test::ScratchDir;

namespace {

io::TeachFile randomTeach(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> pos(-800.0, 800.0), off(-50.0, 50.0);
  io::TeachFile t;
  t.base_T_tool_O.linear() = test::randomRotation(rng);
  t.base_T_tool_O.translation() = Eigen::Vector3d(pos(rng), pos(rng), pos(rng));
  t.base_t_Px = t.base_T_tool_O.translation() + 30.0 * test::randomUnit(rng);
  t.base_t_Py = t.base_T_tool_O.translation() + 30.0 * test::randomUnit(rng);
  t.tool_t_image_offset = Eigen::Vector3d(off(rng), off(rng), off(rng));
  t.base_up = test::randomUnit(rng);
  t.robot = "UR at 192.0.2.10";
  t.created = "2026-03-02T10:15:00Z";
  if (rng() % 2 == 0) {  // half of them with a probe (the field is optional)
    std::uniform_int_distribution<int> elements(16, 256);
    std::uniform_real_distribution<double> aperture(10.0, 80.0), mhz(10.0, 100.0),
        depth(20.0, 150.0);
    ProbeGeometry p;
    p.element_count = elements(rng);
    p.aperture_mm = aperture(rng);
    p.sampling_rate_hz = mhz(rng) * 1e6;
    p.depth_mm = depth(rng);
    t.probe = p;
  }
  return t;
}

const char* kGood = R"({
  "format": "aecal-teach", "version": 1,
  "base_T_tool_O": [[1, 0, 0, 400], [0, -1, 0, -150], [0, 0, -1, 300], [0, 0, 0, 1]],
  "base_t_Px_mm": [430, -150, 300],
  "base_t_Py_mm": [400, -180, 300],
  "tool_t_image_offset_mm": [0, 0, 45],
  "base_up": [0, 0, 2]
})";

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

}  // namespace

TEST_CASE("teach file: write then read gives the same numbers bit for bit") {
  // The writer prints the shortest round-trip decimal of each double, so reading gives the same
  // bits; base_up is a unit vector already, so normalising it again changes at most the last ulp
  // (compared to 1e-15).
  std::mt19937_64 rng(20261214);
  ScratchDir dir("teach_roundtrip");
  for (int k = 0; k < 50; ++k) {
    const io::TeachFile t = randomTeach(rng);
    const auto path = dir / ("teach" + std::to_string(k) + ".json");
    io::writeTeach(t, path);
    const io::TeachFile r = io::readTeach(path);
    CHECK(r.base_T_tool_O.matrix() == t.base_T_tool_O.matrix());
    CHECK(r.base_t_Px == t.base_t_Px);
    CHECK(r.base_t_Py == t.base_t_Py);
    CHECK(r.tool_t_image_offset == t.tool_t_image_offset);
    CHECK((r.base_up - t.base_up).norm() < 1e-15);
    CHECK(r.robot == t.robot);
    CHECK(r.created == t.created);
    REQUIRE(r.probe.has_value() == t.probe.has_value());
    if (t.probe) {
      CHECK(r.probe->element_count == t.probe->element_count);
      CHECK(r.probe->aperture_mm == t.probe->aperture_mm);
      CHECK(r.probe->sampling_rate_hz == t.probe->sampling_rate_hz);
      CHECK(r.probe->depth_mm == t.probe->depth_mm);
    }
  }
}

TEST_CASE("teach file: the probe keeps its geometry, never a speed of sound") {
  io::TeachFile t;
  t.base_t_Px = Eigen::Vector3d(30, 0, 0);
  t.base_t_Py = Eigen::Vector3d(0, 30, 0);
  SECTION("without a probe the file has none and reads back without one") {
    const std::string text = io::teachToJsonText(t);
    CHECK(text.find("probe") == std::string::npos);
    CHECK_FALSE(io::parseTeach(text, "t.json").probe.has_value());
  }
  SECTION("the speed of sound is not written: it comes from the water when collecting") {
    ProbeGeometry p;
    p.element_count = 192;
    p.aperture_mm = 50.0;
    p.sos_m_per_s = 1482.0;
    t.probe = p;
    const std::string text = io::teachToJsonText(t);
    CHECK(text.find("sos") == std::string::npos);
    const io::TeachFile r = io::parseTeach(text, "t.json");
    REQUIRE(r.probe.has_value());
    CHECK(r.probe->element_count == 192);
    CHECK(r.probe->aperture_mm == 50.0);
    CHECK(r.probe->sos_m_per_s == ProbeGeometry{}.sos_m_per_s);
  }
}

TEST_CASE("teach file: a file from before the probe field reads without a probe") {
  CHECK_FALSE(io::parseTeach(kGood, "teach.json").probe.has_value());
  const std::string text = replaced(
      kGood, "\"base_up\": [0, 0, 2]",
      "\"base_up\": [0, 0, 2],\n  \"probe\": {\"element_count\": 192, \"aperture_mm\": 50, "
      "\"sampling_rate_hz\": 4e7, \"depth_mm\": 60}");
  const io::TeachFile t = io::parseTeach(text, "teach.json");
  REQUIRE(t.probe.has_value());
  CHECK(t.probe->element_count == 192);
  CHECK(t.probe->aperture_mm == 50.0);
  CHECK(t.probe->sampling_rate_hz == 4e7);
  CHECK(t.probe->depth_mm == 60.0);
}

TEST_CASE("teach file: a hand-written file reads with base_up normalised") {
  const io::TeachFile t = io::parseTeach(kGood, "teach.json");
  CHECK(t.base_T_tool_O.translation() == Eigen::Vector3d(400, -150, 300));
  CHECK(t.base_T_tool_O.linear() == Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix());
  CHECK(t.base_t_Px == Eigen::Vector3d(430, -150, 300));
  CHECK(t.base_t_Py == Eigen::Vector3d(400, -180, 300));
  CHECK(t.tool_t_image_offset == Eigen::Vector3d(0, 0, 45));
  CHECK(t.base_up == Eigen::Vector3d(0, 0, 1));
  CHECK(t.robot.empty());
}

TEST_CASE("teach file: base_up defaults to +z when absent") {
  const std::string text = replaced(kGood, ",\n  \"base_up\": [0, 0, 2]", "");
  CHECK(io::parseTeach(text, "t.json").base_up == Eigen::Vector3d::UnitZ());
}

TEST_CASE("teach file: each error names the file, the line, the column and the field") {
  ScratchDir dir("teach_errors");
  const auto path = dir / "teach.json";
  const auto fails = [&](const std::string& text) {
    test::writeFile(path, text);
    return catchParseError([&] { (void)io::readTeach(path); });
  };
  SECTION("a missing field") {
    const ParseError e = fails(replaced(kGood, "\"base_t_Py_mm\": [400, -180, 300],", ""));
    CHECK(e.file() == path.string());
    CHECK(std::string(e.what()).find("base_t_Py_mm") != std::string::npos);
  }
  SECTION("a misspelt key") {
    const ParseError e = fails(replaced(kGood, "\"base_up\"", "\"base_upp\""));
    CHECK(std::string(e.what()).find("base_upp") != std::string::npos);
    CHECK(e.line() == 7);
  }
  SECTION("a pose that is not rigid") {
    const ParseError e = fails(replaced(kGood, "[0, -1, 0, -150]", "[0, -2, 0, -150]"));
    CHECK(std::string(e.what()).find("base_T_tool_O") != std::string::npos);
    CHECK(e.line() == 3);
  }
  SECTION("Px on top of O") {
    const ParseError e = fails(replaced(kGood, "[430, -150, 300]", "[400.5, -150, 300]"));
    test::checkLocation(e, path, 4, 19, "base_t_Px_mm");
    CHECK(std::string(e.what()).find("0.500 mm from O") != std::string::npos);
  }
  SECTION("Py on top of O") {
    const ParseError e = fails(replaced(kGood, "[400, -180, 300]", "[400, -150, 300]"));
    test::checkLocation(e, path, 5, 19, "base_t_Py_mm");
  }
  SECTION("a zero base_up") {
    const ParseError e = fails(replaced(kGood, "[0, 0, 2]", "[0, 0, 0]"));
    test::checkLocation(e, path, 7, 14, "base_up");
  }
  // The probe sits on line 8: "  \"probe\": {...}" after base_up.
  const auto withProbe = [&](const std::string& probe) {
    return replaced(kGood, "\"base_up\": [0, 0, 2]",
                    "\"base_up\": [0, 0, 2],\n  \"probe\": " + probe);
  };
  const std::string good_probe =
      R"({"element_count": 192, "aperture_mm": 50, "sampling_rate_hz": 4e7, "depth_mm": 60})";
  SECTION("a probe value that is not positive") {
    const ParseError e = fails(withProbe(replaced(good_probe, "50", "-50")));
    CHECK(e.file() == path.string());
    CHECK(e.line() == 8);
    CHECK(std::string(e.what()).find("/probe/aperture_mm") != std::string::npos);
    CHECK(std::string(e.what()).find("positive") != std::string::npos);
  }
  SECTION("a fractional element count") {
    const ParseError e = fails(withProbe(replaced(good_probe, "192", "192.5")));
    CHECK(std::string(e.what()).find("/probe/element_count") != std::string::npos);
  }
  SECTION("no elements") {
    const ParseError e = fails(withProbe(replaced(good_probe, "192", "0")));
    CHECK(std::string(e.what()).find("/probe/element_count") != std::string::npos);
  }
  SECTION("a missing probe key") {
    const ParseError e = fails(withProbe(replaced(good_probe, ", \"depth_mm\": 60", "")));
    CHECK(std::string(e.what()).find("/probe/depth_mm") != std::string::npos);
    CHECK(std::string(e.what()).find("missing") != std::string::npos);
  }
  SECTION("an unknown probe key") {
    const ParseError e = fails(withProbe(replaced(good_probe, "depth_mm", "depth")));
    CHECK(std::string(e.what()).find("/probe/depth") != std::string::npos);
    CHECK(std::string(e.what()).find("unknown key") != std::string::npos);
  }
  SECTION("a speed of sound in the probe") {
    const ParseError e = fails(
        withProbe(replaced(good_probe, "\"depth_mm\"", "\"sos_m_per_s\": 1480, \"depth_mm\"")));
    CHECK(e.line() == 8);
    CHECK(std::string(e.what()).find("/probe/sos_m_per_s") != std::string::npos);
    CHECK(std::string(e.what()).find("--water-temp") != std::string::npos);
  }
  SECTION("a probe that is not an object") {
    const ParseError e = fails(withProbe("128"));
    CHECK(std::string(e.what()).find("/probe") != std::string::npos);
  }
  SECTION("another file format") {
    const ParseError e = fails(replaced(kGood, "aecal-teach", "aecal-result"));
    CHECK(std::string(e.what()).find("aecal-teach") != std::string::npos);
  }
  SECTION("a newer version") {
    const ParseError e = fails(replaced(kGood, "\"version\": 1", "\"version\": 2"));
    CHECK(std::string(e.what()).find("update aecal") != std::string::npos);
  }
  SECTION("not JSON") {
    const ParseError e = fails("{\"format\": ");
    CHECK(e.line() == 1);
  }
}

TEST_CASE("teach file: a missing file is an IoError naming it") {
  try {
    (void)io::readTeach("/nonexistent/teach.json");
    FAIL("expected IoError");
  } catch (const ParseError&) {
    FAIL("a missing file is not a parse error");
  } catch (const IoError& e) {
    CHECK(std::string(e.what()).find("/nonexistent/teach.json") != std::string::npos);
  }
}

TEST_CASE("teach file: writing refuses what could not be read back") {
  io::TeachFile t;
  t.base_t_Px = Eigen::Vector3d(30, 0, 0);
  t.base_t_Py = Eigen::Vector3d(0, 30, 0);
  io::TeachFile bad = t;
  bad.base_t_Px.x() = std::nan("");
  CHECK_THROWS_AS(io::teachToJsonText(bad), InvalidArgument);
  bad = t;
  bad.base_T_tool_O.linear()(0, 0) = 2.0;
  CHECK_THROWS_AS(io::teachToJsonText(bad), InvalidArgument);
  bad = t;
  bad.base_up.setZero();
  CHECK_THROWS_AS(io::teachToJsonText(bad), InvalidArgument);
  bad = t;
  bad.probe = ProbeGeometry{};
  bad.probe->aperture_mm = 0.0;
  CHECK_THROWS_AS(io::teachToJsonText(bad), InvalidArgument);
  bad.probe = ProbeGeometry{};
  bad.probe->element_count = 0;
  CHECK_THROWS_AS(io::teachToJsonText(bad), InvalidArgument);
  bad.probe = ProbeGeometry{};
  bad.probe->sampling_rate_hz = std::nan("");
  CHECK_THROWS_AS(io::teachToJsonText(bad), InvalidArgument);
  CHECK_NOTHROW(io::parseTeach(io::teachToJsonText(t), "t.json"));
}
