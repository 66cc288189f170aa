// Journal (write, read back, torn line, exactly-once bookkeeping), planner properties and the
// safety guard (refusal before anything is sent).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>

#include <unistd.h>

#include <catch2/catch.hpp>

#include "aecal/collect/journal.hpp"
#include "aecal/collect/planner.hpp"
#include "aecal/collect/safety.hpp"
#include "aecal/core/error.hpp"
#include "aecal/core/motion.hpp"
#include "aecal_test/scratch_dir.hpp"
#include "aecal_test/synthetic.hpp"

using namespace aecal;
using namespace aecal::collect;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) { return aecal::test::scratchFile("collect", name); }

JournalObservation sampleObservation(int target, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  JournalObservation o;
  o.target = target;
  o.observation.base_T_tool.linear() = test::axisAngle(Eigen::Vector3d(u(rng), u(rng), u(rng)));
  o.observation.base_T_tool.translation() = Eigen::Vector3d(400 * u(rng), 300 * u(rng), 200);
  o.observation.p_image = Eigen::Vector3d(10 * u(rng), 0, 20 + 5 * u(rng));
  o.observation.reading = AeReading{128, 520.25 + u(rng), 60 + target, 97, 12.5 + target};
  o.observation.time_s = 3.25 * target;
  o.observation.tags = {"rot_x+30_p" + std::to_string(target)};
  o.observation.tc_profile = {{0.0, 0}, {2.0, 31}, {2.85, 97}};
  o.cost = {"fast", 3, 18, 1.47, 0.83, 0.71, 1.2, true};
  return o;
}

Teach sampleTeach() {
  Teach t;
  t.base_T_tool_O.translation() = Eigen::Vector3d(400, -150, 200);
  t.base_t_Px = Eigen::Vector3d(430, -150, 200);
  t.base_t_Py = Eigen::Vector3d(400, -120, 200);
  t.tool_t_image_offset = Eigen::Vector3d(0, 0, 100);
  return t;
}

/// Counts what reaches the arm.
class FakeRobot final : public Robot {
 public:
  Eigen::Isometry3d pose() override { return at; }
  void moveTo(const Eigen::Isometry3d& base_T_tool, const MoveLimits&,
              std::chrono::milliseconds) override {
    ++moves;
    at = base_T_tool;
  }
  void stop() noexcept override {}
  RobotState state() override { return RobotState::Ready; }
  std::string name() const override { return "fake arm"; }
  Eigen::Isometry3d at = Eigen::Isometry3d::Identity();
  int moves = 0;
};

}  // namespace

TEST_CASE("journal round trip keeps every number bit for bit", "[collect][journal]") {
  const fs::path path = scratch("roundtrip.jsonl");
  std::mt19937_64 rng(5);
  const Protocol protocol = quickProtocol();
  std::vector<JournalObservation> written;
  {
    JournalWriter w = JournalWriter::create(path, protocol, sampleTeach(), ProbeGeometry{}, "fast",
                                            {{"seed", 7}});
    JournalObservation origin = sampleObservation(-1, rng);
    w.writeOrigin(origin);
    for (int k : {0, 1, 2}) {
      written.push_back(sampleObservation(k, rng));
      w.writeObservation(written.back());
    }
    w.writePause("protective stop", "sim UR5: stopped", 12.0);
  }
  const JournalContents c = readJournal(path);
  CHECK(c.warning.empty());
  CHECK(c.protocol.targets.size() == protocol.targets.size());
  CHECK(c.protocol.targets[3].rotation_rad == protocol.targets[3].rotation_rad);
  CHECK(c.strategy == "fast");
  CHECK(c.context.at("seed") == 7);
  CHECK(c.teach.base_t_Py == sampleTeach().base_t_Py);
  REQUIRE(c.origin.has_value());
  REQUIRE(c.observations.size() == 3);
  for (std::size_t i = 0; i < 3; ++i) {
    const Observation& a = written[i].observation;
    const Observation& b = c.observations[i].observation;
    CHECK(b.base_T_tool.matrix() == a.base_T_tool.matrix());
    CHECK(b.p_image == a.p_image);
    CHECK(b.reading->dly_samples == a.reading->dly_samples);
    CHECK(b.reading->es == a.reading->es);
    CHECK(b.tags == a.tags);
    CHECK(b.tc_profile.size() == 3);
    CHECK(c.observations[i].cost.gap_mm == written[i].cost.gap_mm);
  }
  CHECK(c.hasTarget(2));
  CHECK_FALSE(c.hasTarget(3));
  CHECK_FALSE(c.ended);
  const Dataset d = datasetFromJournal(c, path.filename().string());
  CHECK(d.observations.size() == 3);
  CHECK(d.provenance.find("quick") != std::string::npos);
  // A new run never overwrites a journal.
  CHECK_THROWS_AS(JournalWriter::create(path, protocol, sampleTeach(), ProbeGeometry{}, "fast", {}),
                  IoError);
  fs::remove(path);
}

TEST_CASE("the robot's reported pose round-trips through the journal, old lines read without it",
          "[collect][journal]") {
  const fs::path path = scratch("reported.jsonl");
  std::mt19937_64 rng(9);
  const auto withReport = [](JournalObservation o) {
    // The report: the recorded pose 0.17 mm back along the tool's y (any rigid pose will do).
    Eigen::Isometry3d r = o.observation.base_T_tool;
    r.translation() -= 0.17 * r.linear().col(1);
    o.observation.reported_base_T_tool = r;
    return o;
  };
  std::vector<JournalObservation> written;
  {
    JournalWriter w =
        JournalWriter::create(path, quickProtocol(), sampleTeach(), ProbeGeometry{}, "fast", {});
    w.writeOrigin(withReport(sampleObservation(-1, rng)));
    written.push_back(sampleObservation(0, rng));  // as aecal 0.1 wrote it: no report
    for (int k : {1, 2}) written.push_back(withReport(sampleObservation(k, rng)));
    for (const JournalObservation& o : written) w.writeObservation(o);
  }
  std::string text;
  {
    std::ifstream in(path, std::ios::binary);
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  CHECK(text.find("\"reported_base_T_tool\"") != std::string::npos);
  const JournalContents c = readJournal(path);
  REQUIRE(c.origin);
  CHECK(c.origin->observation.reported_base_T_tool.has_value());
  REQUIRE(c.observations.size() == 3);
  CHECK_FALSE(c.observations[0].observation.reported_base_T_tool);
  for (std::size_t i = 1; i < 3; ++i) {
    REQUIRE(c.observations[i].observation.reported_base_T_tool);
    CHECK(c.observations[i].observation.reported_base_T_tool->matrix() ==
          written[i].observation.reported_base_T_tool->matrix());
  }
  // A data set has the reports on all observations or none (docs/formats.md "Reported
  // poses"): a journal of 0.1 resumed by this aecal gives one without them; the journal keeps
  // them.
  for (const Observation& o : datasetFromJournal(c, "reported.jsonl").observations)
    CHECK_FALSE(o.reported_base_T_tool);
  JournalContents later = c;
  later.observations.erase(later.observations.begin());
  for (const Observation& o : datasetFromJournal(later, "reported.jsonl").observations)
    CHECK(o.reported_base_T_tool.has_value());
  // A damaged report is refused at its line, naming the field.
  {
    std::ofstream out(path, std::ios::app);
    JournalObservation bad = withReport(sampleObservation(3, rng));
    bad.observation.reported_base_T_tool->linear() *= 1.0 + 1e-4;  // not a rotation
    // The last line (observation 2), as target 3 with the damaged report.
    nlohmann::json j = nlohmann::json::parse(text.substr(text.rfind('\n', text.size() - 2) + 1));
    j["target"] = 3;
    j["reported_base_T_tool"] = poseToJson(*bad.observation.reported_base_T_tool);
    out << j.dump() << "\n";
  }
  try {
    readJournal(path);
    FAIL("expected a ParseError");
  } catch (const ParseError& e) {
    CHECK(e.line() == 6);
    CHECK_THAT(e.what(),
               Catch::Contains("reported_base_T_tool") && Catch::Contains("not a rotation matrix"));
  }
  fs::remove(path);
}

TEST_CASE("a torn last line is dropped and cut before appending", "[collect][journal]") {
  const fs::path path = scratch("torn.jsonl");
  std::mt19937_64 rng(6);
  {
    JournalWriter w =
        JournalWriter::create(path, quickProtocol(), sampleTeach(), ProbeGeometry{}, "paper", {});
    w.writeObservation(sampleObservation(0, rng));
  }
  {
    std::ofstream out(path, std::ios::app);
    out << R"({"type":"observation","target":1,"base_T)";  // a crash mid-write
  }
  JournalContents c = readJournal(path);
  CHECK(c.observations.size() == 1);
  CHECK(c.warning.find("torn") != std::string::npos);
  {
    JournalWriter w = JournalWriter::resume(path, c);
    w.writeObservation(sampleObservation(1, rng));
  }
  c = readJournal(path);
  CHECK(c.warning.empty());
  CHECK(c.observations.size() == 2);
  CHECK(c.observations[1].target == 1);
  fs::remove(path);
}

TEST_CASE("a damaged journal is a ParseError naming the line", "[collect][journal]") {
  const fs::path path = scratch("dup.jsonl");
  std::mt19937_64 rng(7);
  {
    JournalWriter w =
        JournalWriter::create(path, quickProtocol(), sampleTeach(), ProbeGeometry{}, "fast", {});
    w.writeObservation(sampleObservation(4, rng));
    w.writeObservation(sampleObservation(4, rng));  // the same target twice
  }
  try {
    readJournal(path);
    FAIL("expected a ParseError");
  } catch (const ParseError& e) {
    CHECK(e.line() == 3);
    CHECK(std::string(e.what()).find("recorded twice") != std::string::npos);
  }
  {
    std::ofstream out(path, std::ios::trunc);
    out << "{\"type\":\"observation\"}\n";
  }
  CHECK_THROWS_AS(readJournal(path), ParseError);
  CHECK_THROWS_AS(readJournal(scratch("missing.jsonl")), IoError);
  fs::remove(path);
}

TEST_CASE("a recorded pose whose rotation part is not a rotation is refused",
          "[collect][journal]") {
  // poseFromJson accepts R when |R^T R - I| (Frobenius) < 1e-6 and |det R - 1| < 1e-6. What
  // aecal writes passes by a wide margin: poseToJson prints each double so that it reads back
  // bit for bit, so a rotation read back is as orthonormal as the one recorded, ~1e-15.
  // A rotation scaled by s = 1 + 1e-4 (a hand edit, a pose in other units) has
  // R^T R - I = (s^2 - 1) I, |.| = sqrt(3) x 2e-4 = 3.5e-4, 350 times the tolerance, while
  // its determinant moves by 3e-4: the orthonormality test must catch it (the determinant
  // test alone would too, by 300x; a shear below keeps det R = 1 and only the first catches it).
  const Eigen::Isometry3d T(test::axisAngle(Eigen::Vector3d(0.3, -0.2, 0.5)));
  CHECK(poseFromJson(poseToJson(T), "pose").matrix() == T.matrix());
  Eigen::Isometry3d scaled = T;
  scaled.linear() *= 1.0 + 1e-4;
  CHECK_THROWS_WITH(poseFromJson(poseToJson(scaled), "base_T_tool"),
                    Catch::Contains("base_T_tool") && Catch::Contains("not a rotation matrix"));
  // A shear R (I + e E_xy), e = 1e-4: det = 1 exactly (a triangular factor with unit diagonal),
  // R^T R - I = e (E_xy + E_yx) + e^2 E_yy, |.| = sqrt(2) e = 1.4e-4.
  Eigen::Isometry3d sheared = T;
  Eigen::Matrix3d shear = Eigen::Matrix3d::Identity();
  shear(0, 1) = 1e-4;
  sheared.linear() = T.linear() * shear;
  CHECK_THROWS_WITH(poseFromJson(poseToJson(sheared), "base_T_tool"),
                    Catch::Contains("not a rotation matrix"));
  // The same through the reader: an observation line with the sheared pose is a ParseError at
  // its line.
  const fs::path path = scratch("shear.jsonl");
  std::mt19937_64 rng(8);
  JournalObservation o = sampleObservation(0, rng);
  {
    JournalWriter w =
        JournalWriter::create(path, quickProtocol(), sampleTeach(), ProbeGeometry{}, "fast", {});
    w.writeObservation(o);
    o.target = 1;
    o.observation.base_T_tool.linear() = o.observation.base_T_tool.linear() * shear;
    w.writeObservation(o);
  }
  try {
    readJournal(path);
    FAIL("expected a ParseError");
  } catch (const ParseError& e) {
    CHECK(e.line() == 3);
    CHECK_THAT(e.what(), Catch::Contains("not a rotation matrix"));
  }
  fs::remove(path);
}

TEST_CASE("planned target: the AE appears where asked, the image turned as asked",
          "[collect][planner]") {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 50; ++trial) {
    PlanningFrame f;
    f.tool_T_image = test::syntheticTrueX();
    f.base_T_tool_origin.linear() = test::axisAngle(Eigen::Vector3d(u(rng), u(rng), u(rng)));
    f.base_T_tool_origin.translation() = Eigen::Vector3d(300, -100, 250);
    f.P_base = f.base_T_tool_origin * (f.tool_T_image * Eigen::Vector3d(2 * u(rng), u(rng), 22));
    ProtocolTarget t;
    t.rotation_rad = 0.6 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    t.ae_xz_mm = Eigen::Vector2d(12 * u(rng), 25 + 8 * u(rng));
    const Eigen::Isometry3d B = planTargetPose(f, t);
    const Eigen::Vector3d p = (B * f.tool_T_image).inverse() * f.P_base;
    // Products of a few rigid transforms of ~500 mm: 1e-9 mm is far above rounding (~1e-13).
    CHECK((p - Eigen::Vector3d(t.ae_xz_mm.x(), 0, t.ae_xz_mm.y())).norm() < 1e-9);
    const Eigen::Matrix3d R_rel = ((f.base_T_tool_origin * f.tool_T_image).linear()).transpose() *
                                  (B * f.tool_T_image).linear();
    CHECK((R_rel - test::axisAngle(t.rotation_rad)).norm() < 1e-12);
    // Eq. 5 property: after translating the image by t the fixed point is seen at p - t.
    const Eigen::Vector3d shift(u(rng), 3 * u(rng), u(rng));
    const Eigen::Isometry3d B2 = translateImage(B, f.tool_T_image, shift);
    const Eigen::Vector3d p2 = (B2 * f.tool_T_image).inverse() * f.P_base;
    CHECK((p2 - (p - shift)).norm() < 1e-9);
    // The search start puts the AE `gap` ahead along +y.
    const Eigen::Vector3d p3 =
        (searchStartPose(B, f.tool_T_image, 5.0) * f.tool_T_image).inverse() * f.P_base;
    CHECK(p3.y() == Approx(5.0).margin(1e-9));
  }
}

TEST_CASE("moves outside the workspace or too fast are refused before sending",
          "[collect][safety]") {
  FakeRobot arm;
  arm.at.translation() = Eigen::Vector3d(0, 0, 300);
  SafetyLimits limits;
  limits.box_min_base = Eigen::Vector3d(-200, -200, 100);
  limits.box_max_base = Eigen::Vector3d(200, 200, 400);
  GuardedRobot guarded(arm, limits);
  MoveLimits ok;
  Eigen::Isometry3d goal = arm.at;
  goal.translation().z() = 399.0;
  guarded.moveTo(goal, ok, std::chrono::milliseconds(1000));
  CHECK(arm.moves == 1);
  goal.translation().z() = 401.0;  // 1 mm above the box
  try {
    guarded.moveTo(goal, ok, std::chrono::milliseconds(1000));
    FAIL("expected MoveRefused");
  } catch (const MoveRefused& e) {
    const std::string m = e.what();
    CHECK(m.find("base z") != std::string::npos);
    CHECK(m.find("401.0") != std::string::npos);
    CHECK(m.find("Nothing moved") != std::string::npos);
  }
  CHECK(arm.moves == 1);  // nothing reached the arm
  goal.translation().z() = 350.0;
  MoveLimits fast = ok;
  fast.speed_mm_per_s = limits.max_speed_mm_per_s * 1.01;
  CHECK_THROWS_AS(guarded.moveTo(goal, fast, std::chrono::milliseconds(1000)), MoveRefused);
  MoveLimits spin = ok;
  spin.angular_speed_rad_per_s = 2 * limits.max_angular_speed_rad_per_s;
  CHECK_THROWS_AS(guarded.moveTo(goal, spin, std::chrono::milliseconds(1000)), MoveRefused);
  Eigen::Isometry3d turned = arm.at;
  turned.linear() = test::axisAngle(Eigen::Vector3d(0, 0, 2.0));  // 115 deg in one move
  CHECK_THROWS_AS(guarded.moveTo(turned, ok, std::chrono::milliseconds(1000)), MoveRefused);
  CHECK(arm.moves == 1);
  CHECK(guarded.refusals() == 4);
  SafetyLimits empty;
  empty.box_min_base.x() = empty.box_max_base.x();
  CHECK_THROWS_AS(GuardedRobot(arm, empty), InvalidArgument);
}

TEST_CASE("straight-path clearance: exact on a chord through the AE's circle, bounds hold",
          "[collect][safety]") {
  // Image 100 mm along the tool axis, axes aligned with the tool's; AE 12 mm deep on the image
  // centre line; up = -image z (the probe looks straight down).
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(0, 0, 100);
  Eigen::Isometry3d B0 = Eigen::Isometry3d::Identity();
  B0.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  B0.translation() = Eigen::Vector3d(300, 0, 400);
  const Eigen::Vector3d p(0, 0, 12), up(0, 0, 1);
  const Eigen::Vector3d P = B0 * (X * p);
  const double R = 112.0;  // tooltip to AE [mm]
  SECTION("pure translation: the depth is linear in u, so its minimum is at an end") {
    const Eigen::Isometry3d B1 = translateImage(B0, X, Eigen::Vector3d(5, 0, -8));  // AE at z 20
    const PathClearance c = straightPathClearance(B0, B1, X, P, up, 19.0);
    // The bound subtracts at most half a step (1/128) of the 9.4 mm move.
    CHECK(c.ae_depth_min_mm <= 12.0 + 1e-9);
    CHECK(c.ae_depth_min_mm >= 12.0 - 0.5 / 128 * std::sqrt(89.0) - 1e-9);
    CHECK(c.face_drop_max_mm <= 0.5 / 128 * std::sqrt(89.0) + 1e-9);
  }
  for (const double deg : {15.0, 30.0, 60.0}) {
    INFO(deg << " deg about the AE");
    // Rotating about the AE keeps it at p on the arc; moveL takes the chord, whose midpoint is
    // R (1 - cos(a/2)) nearer the AE, along the tool axis (= image z) at mid-rotation.
    const Eigen::Isometry3d B1 =
        rotateImageAboutPoint(B0, X, p, Eigen::Vector3d(deg * M_PI / 180.0, 0, 0));
    const double exact = 12.0 - R * (1.0 - std::cos(0.5 * deg * M_PI / 180.0));
    const PathClearance c = straightPathClearance(B0, B1, X, P, up, 19.0);
    // u = 1/2 is a sample, so the result is the exact minimum less the inter-sample bound:
    // half a step of |dt| + angle * r, with |dt| = 2 R sin(a/2) and r <= R + |dt| + ...
    const double a = deg * M_PI / 180.0, dt = 2 * R * std::sin(0.5 * a);
    const double r = std::max(R + dt, std::hypot(19.0, 100.0));
    CHECK(c.ae_depth_min_mm <= exact + 1e-9);
    CHECK(c.ae_depth_min_mm >= exact - 0.5 / 128 * (dt + a * r) - 1e-9);
    // The face (on the rotation axis's direction, 12 mm above the AE) is at 12 cos(a) above it
    // at the end; at mid-chord the probe is the mid-arc pose (face 12 cos(a/2) above the AE)
    // moved R (1 - cos(a/2)) towards the AE along a line tilted a/2 from the vertical. It dips
    // below the ends by the difference, which the result must not understate.
    const double mid_drop =
        12.0 * std::cos(a) -
        (12.0 * std::cos(0.5 * a) - R * (1.0 - std::cos(0.5 * a)) * std::cos(0.5 * a));
    CHECK(c.face_drop_max_mm >= mid_drop - 1e-9);
    CHECK(c.face_drop_max_mm <=
          R * (1.0 - std::cos(0.5 * a)) + 12.0 * (1.0 - std::cos(a)) + 0.5 / 128 * (dt + a * r));
  }
  // 60 deg at 12 mm: the chord cuts 15 mm towards the AE, behind the face: never straight.
  const Eigen::Isometry3d B60 = rotateImageAboutPoint(B0, X, p, Eigen::Vector3d(M_PI / 3, 0, 0));
  CHECK(straightPathClearance(B0, B60, X, P, up, 19.0).ae_depth_min_mm < 0);
  // A turn about the vertical image z axis through the AE leaves the tooltip where it is and
  // the face level: only the inter-sample bound (half a step of 0.35 rad * 112 mm) remains.
  const Eigen::Isometry3d Bt = rotateImageAboutPoint(B0, X, p, Eigen::Vector3d(0, 0, 0.35));
  const PathClearance ct = straightPathClearance(B0, Bt, X, P, up, 19.0);
  CHECK(ct.face_drop_max_mm <= 0.5 / 128 * 0.35 * R + 1e-9);
  CHECK(ct.ae_depth_min_mm >= 12.0 - 0.5 / 128 * 0.35 * R - 1e-9);
  CHECK_THROWS_AS(straightPathClearance(B0, B0, X, P, up, 19.0, 0), InvalidArgument);
  CHECK_THROWS_AS(straightPathClearance(B0, B0, X, P, Eigen::Vector3d::Zero(), 19.0),
                  InvalidArgument);
}
