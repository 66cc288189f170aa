// The data set's pose column groups in CSV and JSON: the tracker's (tracker_T_marker,
// docs/formats.md "Tracker poses") and the robot's report (reported_base_T_tool, "Reported
// poses"), one mechanism: exact round trips, all or none, and every error at file:line:column.
// Expected locations are counted by hand from the literal text below.
#include <random>
#include <string>

#include <catch2/catch.hpp>

#include "aecal/core/error.hpp"
#include "aecal/io/dataset_io.hpp"
#include "aecal/io/result_io.hpp"
#include "aecal_test/synthetic.hpp"
#include "aecal_test/tracked.hpp"
#include "io_test_util.hpp"

using namespace aecal;
using test::catchParseError;

namespace {

const std::string kSidecar = R"({"format": "aecal-dataset-sidecar", "version": 1, "unit": "mm",
  "probe": {"element_count": 128, "aperture_mm": 38, "sampling_rate_hz": 40000000,
            "sos_m_per_s": 1540, "depth_mm": 40}}
)";

// One-character fields but p_z ("20", field 14): field k (0-based) starts at column 2k + 1 up
// to p_z and 2k + 2 after it. The tracker group is fields 15..26: tracker_tx_mm at column 32,
// tracker_ty_mm at 34, tracker_r11 at 38.
const std::string kHeader =
    "time_s,tx_mm,ty_mm,tz_mm,r11,r12,r13,r21,r22,r23,r31,r32,r33,p_x_mm,p_z_mm,"
    "tracker_tx_mm,tracker_ty_mm,tracker_tz_mm,tracker_r11,tracker_r12,tracker_r13,"
    "tracker_r21,tracker_r22,tracker_r23,tracker_r31,tracker_r32,tracker_r33\n";
const std::string kRow = "0,1,2,3,1,0,0,0,1,0,0,0,1,5,20,7,8,9,0,1,0,1,0,0,0,0,-1\n";

Dataset parse(const std::string& csv) {
  return io::parseDatasetCsv(csv, kSidecar, "t.csv", "t.meta.json");
}

Dataset trackedSynthetic() {
  test::SyntheticOptions so;
  so.count = 7;
  Dataset d = test::makeSynthetic(so);
  std::mt19937_64 rng(5);
  test::TrackerSetup s;
  s.sigma_mm = 0.2;
  s.sigma_rad = 1e-3;
  test::addTrackerPoses(d, s, rng);
  return d;
}

void checkSame(const Dataset& a, const Dataset& b) {
  REQUIRE(a.observations.size() == b.observations.size());
  for (std::size_t i = 0; i < a.observations.size(); ++i) {
    REQUIRE(b.observations[i].tracker_T_marker);
    const Eigen::Matrix4d A = a.observations[i].tracker_T_marker->matrix();
    const Eigen::Matrix4d B = b.observations[i].tracker_T_marker->matrix();
    for (int k = 0; k < 16; ++k) CHECK(test::sameBits(A(k / 4, k % 4), B(k / 4, k % 4)));
  }
  REQUIRE(b.truth);
  REQUIRE(b.truth->marker_T_image);
  REQUIRE(b.truth->P_tracker);
  CHECK((b.truth->marker_T_image->matrix() == a.truth->marker_T_image->matrix()));
  CHECK((*b.truth->P_tracker == *a.truth->P_tracker));
}

}  // namespace

TEST_CASE("tracker columns: CSV and JSON round trips are bit-exact", "[io][tracker]") {
  const Dataset d = trackedSynthetic();
  test::ScratchDir dir{"tracker_rt"};
  io::writeDataset(d, dir / "d.csv");
  const std::string csv = test::readFile(dir / "d.csv");
  CHECK(csv.substr(0, csv.find('\n'))
            .find(",tracker_tx_mm,tracker_ty_mm,tracker_tz_mm,"
                  "tracker_r11,") != std::string::npos);
  checkSame(d, io::readDataset(dir / "d.csv"));
  io::writeDataset(d, dir / "d.json");
  checkSame(d, io::readDataset(dir / "d.json"));
  // Without tracker poses, no columns and no keys: the files are as before.
  Dataset plain = d;
  for (Observation& ob : plain.observations) ob.tracker_T_marker.reset();
  plain.truth->marker_T_image.reset();
  plain.truth->P_tracker.reset();
  io::writeDataset(plain, dir / "p.csv");
  io::writeDataset(plain, dir / "p.json");
  CHECK(test::readFile(dir / "p.csv").find("tracker") == std::string::npos);
  CHECK(test::readFile(dir / "p.json").find("tracker") == std::string::npos);
  CHECK(test::readFile(dir / "p.meta.json").find("marker") == std::string::npos);
}

TEST_CASE("tracker columns: a hand-written CSV reads as tracker_T_marker", "[io][tracker]") {
  const Dataset d = parse(kHeader + kRow + kRow);
  REQUIRE(d.observations.size() == 2);
  REQUIRE(d.observations[1].tracker_T_marker);
  Eigen::Matrix4d M;
  M << 0, 1, 0, 7, 1, 0, 0, 8, 0, 0, -1, 9, 0, 0, 0, 1;
  CHECK((d.observations[1].tracker_T_marker->matrix() == M));
  CHECK((d.observations[1].base_T_tool.translation() == Eigen::Vector3d(1, 2, 3)));
  CHECK(d.warnings.empty());
}

TEST_CASE("tracker columns: errors name the file line and column and what to do", "[io][tracker]") {
  SECTION("the group is all twelve columns") {
    const std::string header = kHeader.substr(0, kHeader.rfind(",tracker_r33")) + "\n";
    const ParseError e = catchParseError([&] { (void)parse(header); });
    INFO(e.what());
    CHECK(e.line() == 1);
    CHECK_THAT(e.what(),
               Catch::Contains("missing column 'tracker_r33'") && Catch::Contains("go together"));
  }
  SECTION("a row without a tracker pose: all or none") {
    const std::string empty = "0,1,2,3,1,0,0,0,1,0,0,0,1,5,20,,,,,,,,,,,,\n";
    const ParseError e = catchParseError([&] { (void)parse(kHeader + kRow + empty); });
    INFO(e.what());
    CHECK(e.file() == "t.csv");
    CHECK(e.line() == 3);
    CHECK(e.column() == 32);
    CHECK_THAT(e.what(), Catch::StartsWith("t.csv:3:32: column 'tracker_tx_mm' is empty") &&
                             Catch::Contains("a tracker pose on every row"));
  }
  SECTION("not a number") {
    const std::string row = "0,1,2,3,1,0,0,0,1,0,0,0,1,5,20,7,x,9,0,1,0,1,0,0,0,0,-1\n";  // ty
    const ParseError e = catchParseError([&] { (void)parse(kHeader + row); });
    CHECK(e.line() == 2);
    CHECK(e.column() == 34);
    CHECK_THAT(e.what(), Catch::Contains("column 'tracker_ty_mm': expected a number, found 'x'"));
  }
  SECTION("not a rotation") {
    const std::string row = "0,1,2,3,1,0,0,0,1,0,0,0,1,5,20,7,8,9,0,1,0,1,0,0,0,0,-2\n";  // r33
    const ParseError e = catchParseError([&] { (void)parse(kHeader + row); });
    CHECK(e.line() == 2);
    CHECK(e.column() == 38);
    CHECK_THAT(e.what(), Catch::Contains("columns tracker_r11..tracker_r33"));
  }
  SECTION("a rounded rotation is projected, with its own warning") {
    const std::string row = "0,1,2,3,1,0,0,0,1,0,0,0,1,5,20,7,8,9,0,1,0,1,0,0,0,0,-1.001\n";
    const Dataset d = parse(kHeader + row);
    REQUIRE(d.warnings.size() == 1);
    CHECK_THAT(d.warnings[0], Catch::StartsWith("t.csv (tracker columns): 1 recorded rotation"));
  }
  SECTION("JSON: an observation without tracker_T_marker when another has one") {
    const Dataset d = trackedSynthetic();
    nlohmann::json j = io::datasetToJson(d);
    j["observations"][2].erase("tracker_T_marker");
    const std::string text = j.dump(1);
    const ParseError e = catchParseError([&] { (void)io::parseDatasetJson(text, "t.json"); });
    INFO(e.what());
    CHECK(e.line() > 0);
    CHECK_THAT(e.what(), Catch::Contains("/observations/2") &&
                             Catch::Contains("a tracker pose on every observation or on none"));
    nlohmann::json k = io::datasetToJson(d);
    for (std::size_t i = 0; i < k["observations"].size(); ++i)
      if (i != 3) k["observations"][i].erase("tracker_T_marker");
    const ParseError f = catchParseError([&] { (void)io::parseDatasetJson(k.dump(1), "t.json"); });
    CHECK_THAT(f.what(), Catch::Contains("/observations/3/tracker_T_marker"));
  }
  SECTION("JSON: the marker frame's truth comes in pairs") {
    const Dataset d = trackedSynthetic();
    nlohmann::json j = io::datasetToJson(d);
    j["truth"].erase("P_tracker_mm");
    const ParseError e = catchParseError([&] { (void)io::parseDatasetJson(j.dump(1), "t.json"); });
    CHECK_THAT(e.what(), Catch::Contains("/truth") && Catch::Contains("give both or neither"));
  }
  SECTION("the writer refuses some observations with and some without") {
    Dataset d = trackedSynthetic();
    d.observations[4].tracker_T_marker.reset();
    test::ScratchDir dir{"tracker_w"};
    CHECK_THROWS_AS(io::writeDataset(d, dir / "d.csv"), InvalidArgument);
    CHECK_THROWS_WITH(
        io::writeDataset(d, dir / "d.csv"),
        Catch::StartsWith("observation 4 has no tracker pose but observation 0 has one"));
  }
}

TEST_CASE("the result JSON records the pose the solve used", "[io][tracker][result]") {
  CalibrationResult r;
  r.observability.observable = true;
  r.summary.converged = true;
  r.pose = PoseSource::Tracker;
  const nlohmann::json j = io::resultToJson(r);
  CHECK(j.at("pose") == "tracker");
  CHECK(io::resultFromJson(j, "r.json").pose == PoseSource::Tracker);
  nlohmann::json old = j;
  old.erase("pose");  // a file from before the tracker pose: the robot's
  CHECK(io::resultFromJson(old, "r.json").pose == PoseSource::Robot);
  old["pose"] = "marker";
  CHECK_THROWS_WITH(io::resultFromJson(old, "r.json"),
                    Catch::Contains("/pose") && Catch::Contains("\"robot\" or \"tracker\""));
}

namespace {

// kHeader / kRow with the reported group in the tracker group's place (the same columns).
const std::string kRepHeader =
    "time_s,tx_mm,ty_mm,tz_mm,r11,r12,r13,r21,r22,r23,r31,r32,r33,p_x_mm,p_z_mm,"
    "reported_tx_mm,reported_ty_mm,reported_tz_mm,reported_r11,reported_r12,reported_r13,"
    "reported_r21,reported_r22,reported_r23,reported_r31,reported_r32,reported_r33\n";

/// A synthetic data set whose every observation has the robot's report: the recorded pose
/// moved by up to 0.3 mm along its tool y (as a collection's onPeak does along image y).
Dataset reportedSynthetic(bool tracked) {
  Dataset d = tracked ? trackedSynthetic() : [] {
    test::SyntheticOptions so;
    so.count = 7;
    return test::makeSynthetic(so);
  }();
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (Observation& ob : d.observations) {
    Eigen::Isometry3d r = ob.base_T_tool;
    r.translation() -= u(rng) * r.linear().col(1);
    ob.reported_base_T_tool = r;
  }
  return d;
}

void checkSameReported(const Dataset& a, const Dataset& b) {
  REQUIRE(a.observations.size() == b.observations.size());
  for (std::size_t i = 0; i < a.observations.size(); ++i) {
    REQUIRE(b.observations[i].reported_base_T_tool);
    const Eigen::Matrix4d A = a.observations[i].reported_base_T_tool->matrix();
    const Eigen::Matrix4d B = b.observations[i].reported_base_T_tool->matrix();
    for (int k = 0; k < 16; ++k) CHECK(test::sameBits(A(k / 4, k % 4), B(k / 4, k % 4)));
    CHECK(b.observations[i].base_T_tool.matrix() == a.observations[i].base_T_tool.matrix());
  }
}

}  // namespace

TEST_CASE("reported columns: CSV and JSON round trips are bit-exact, with and without",
          "[io][reported]") {
  test::ScratchDir dir{"reported_rt"};
  for (const bool tracked : {false, true}) {
    INFO("with the tracker group: " << tracked);
    const Dataset d = reportedSynthetic(tracked);
    io::writeDataset(d, dir / "d.csv");
    const std::string csv = test::readFile(dir / "d.csv");
    const std::string header = csv.substr(0, csv.find('\n'));
    // After every other column, the tracker group first (docs/formats.md).
    CHECK_THAT(header, Catch::EndsWith(",reported_tx_mm,reported_ty_mm,reported_tz_mm,"
                                       "reported_r11,reported_r12,reported_r13,reported_r21,"
                                       "reported_r22,reported_r23,reported_r31,reported_r32,"
                                       "reported_r33"));
    CHECK((header.find("tracker_tx_mm") != std::string::npos) == tracked);
    const Dataset c = io::readDataset(dir / "d.csv");
    checkSameReported(d, c);
    if (tracked) checkSame(d, c);
    io::writeDataset(d, dir / "d.json");
    const Dataset j = io::readDataset(dir / "d.json");
    checkSameReported(d, j);
    if (tracked) checkSame(d, j);
    // What was read writes the same bytes again.
    io::writeDataset(c, dir / "e.csv");
    CHECK(test::readFile(dir / "e.csv") == csv);
  }
  // Without the reports, no columns and no keys: the files are as before.
  Dataset plain = reportedSynthetic(false);
  for (Observation& ob : plain.observations) ob.reported_base_T_tool.reset();
  io::writeDataset(plain, dir / "p.csv");
  io::writeDataset(plain, dir / "p.json");
  CHECK(test::readFile(dir / "p.csv").find("reported") == std::string::npos);
  CHECK(test::readFile(dir / "p.json").find("reported") == std::string::npos);
  for (const Observation& ob : io::readDataset(dir / "p.csv").observations)
    CHECK_FALSE(ob.reported_base_T_tool);
}

TEST_CASE("reported columns: a hand-written CSV reads as reported_base_T_tool", "[io][reported]") {
  const Dataset d = parse(kRepHeader + kRow + kRow);
  REQUIRE(d.observations.size() == 2);
  REQUIRE(d.observations[1].reported_base_T_tool);
  CHECK_FALSE(d.observations[1].tracker_T_marker);
  Eigen::Matrix4d M;
  M << 0, 1, 0, 7, 1, 0, 0, 8, 0, 0, -1, 9, 0, 0, 0, 1;
  CHECK((d.observations[1].reported_base_T_tool->matrix() == M));
  CHECK((d.observations[1].base_T_tool.translation() == Eigen::Vector3d(1, 2, 3)));
  CHECK(d.warnings.empty());
}

TEST_CASE("reported columns: errors name the file line and column and what to do",
          "[io][reported]") {
  SECTION("the group is all twelve columns") {
    const std::string header = kRepHeader.substr(0, kRepHeader.rfind(",reported_r33")) + "\n";
    const ParseError e = catchParseError([&] { (void)parse(header); });
    INFO(e.what());
    CHECK(e.file() == "t.csv");
    CHECK(e.line() == 1);
    CHECK_THAT(e.what(), Catch::Contains("missing column 'reported_r33'") &&
                             Catch::Contains("the reported columns reported_tx_mm,") &&
                             Catch::Contains("go together") &&
                             Catch::Contains("\"Reported poses\""));
  }
  SECTION("a row without a reported pose: all or none") {
    const std::string empty = "0,1,2,3,1,0,0,0,1,0,0,0,1,5,20,,,,,,,,,,,,\n";
    const ParseError e = catchParseError([&] { (void)parse(kRepHeader + kRow + empty); });
    test::checkLocation(e, "t.csv", 3, 32, "column 'reported_tx_mm' is empty");
    CHECK_THAT(e.what(), Catch::Contains("a reported pose on every row") &&
                             Catch::Contains("or the reported columns"));
  }
  SECTION("the group on some rows only: one field empty") {
    const std::string row = "0,1,2,3,1,0,0,0,1,0,0,0,1,5,20,7,8,9,0,1,0,1,0,0,0,0,\n";  // r33
    const ParseError e = catchParseError([&] { (void)parse(kRepHeader + kRow + row); });
    test::checkLocation(e, "t.csv", 3, 54, "column 'reported_r33' is empty");
  }
  SECTION("not a number, not a rotation, too far") {
    const std::string nan = "0,1,2,3,1,0,0,0,1,0,0,0,1,5,20,7,x,9,0,1,0,1,0,0,0,0,-1\n";
    test::checkLocation(catchParseError([&] { (void)parse(kRepHeader + nan); }), "t.csv", 2, 34,
                        "column 'reported_ty_mm': expected a number, found 'x'");
    const std::string rot = "0,1,2,3,1,0,0,0,1,0,0,0,1,5,20,7,8,9,0,1,0,1,0,0,0,0,-2\n";
    test::checkLocation(catchParseError([&] { (void)parse(kRepHeader + rot); }), "t.csv", 2, 38,
                        "columns reported_r11..reported_r33");
    const std::string far = "0,1,2,3,1,0,0,0,1,0,0,0,1,5,20,7,8,9e9,0,1,0,1,0,0,0,0,-1\n";
    test::checkLocation(catchParseError([&] { (void)parse(kRepHeader + far); }), "t.csv", 2, 36,
                        "column 'reported_tz_mm'");
  }
  SECTION("a rounded rotation is projected, with its own warning") {
    const std::string row = "0,1,2,3,1,0,0,0,1,0,0,0,1,5,20,7,8,9,0,1,0,1,0,0,0,0,-1.001\n";
    const Dataset d = parse(kRepHeader + row);
    REQUIRE(d.warnings.size() == 1);
    CHECK_THAT(d.warnings[0], Catch::StartsWith("t.csv (reported columns): 1 recorded rotation"));
  }
  SECTION("JSON: an observation without reported_base_T_tool when another has one") {
    const Dataset d = reportedSynthetic(false);
    nlohmann::json j = io::datasetToJson(d);
    j["observations"][2].erase("reported_base_T_tool");
    const ParseError e = catchParseError([&] { (void)io::parseDatasetJson(j.dump(1), "t.json"); });
    INFO(e.what());
    CHECK(e.file() == "t.json");
    CHECK(e.line() > 0);
    CHECK_THAT(e.what(), Catch::Contains("/observations/2") &&
                             Catch::Contains("no reported_base_T_tool") &&
                             Catch::Contains("a reported pose on every observation or on none"));
    nlohmann::json k = io::datasetToJson(d);
    for (std::size_t i = 0; i < k["observations"].size(); ++i)
      if (i != 3) k["observations"][i].erase("reported_base_T_tool");
    const ParseError f = catchParseError([&] { (void)io::parseDatasetJson(k.dump(1), "t.json"); });
    CHECK_THAT(f.what(), Catch::Contains("/observations/3/reported_base_T_tool"));
  }
  SECTION("the writer refuses some observations with and some without") {
    Dataset d = reportedSynthetic(true);
    d.observations[4].reported_base_T_tool.reset();
    test::ScratchDir dir{"reported_w"};
    CHECK_THROWS_WITH(
        io::writeDataset(d, dir / "d.csv"),
        Catch::StartsWith("observation 4 has no reported pose but observation 0 has one") &&
            Catch::Contains("\"Reported poses\""));
    CHECK_THROWS_AS(io::writeDataset(d, dir / "d.json"), InvalidArgument);
  }
}
