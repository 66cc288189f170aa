// Protocol JSON: degrees in the file, radians in memory; errors name the target index.
#include <cmath>

#include <catch2/catch.hpp>

#include "aecal/io/protocol_io.hpp"
#include "io_test_util.hpp"

using namespace aecal;
using test::catchParseError;
using test::checkLocation;

namespace {
// Lines: 1 name, 2 "targets", 3 target 0, 4 target 1, 5 target 2.
const std::string kText = R"({"name": "mine", "description": "three targets",
 "targets": [
  {"rotation_deg": [0, 30, 0], "ae_xz_mm": [-10, 18], "label": "rot_y+30"},
  {"rotation_deg": [-15, 0, 0], "ae_xz_mm": [10, 30]},
  {"rotation_deg": [0, 0, 45], "ae_xz_mm": [0, 25], "label": "rot_z+45"}
 ]}
)";

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto p = text.find(from);
  REQUIRE(p != std::string::npos);
  return text.replace(p, from.size(), to);
}
}  // namespace

TEST_CASE("protocol: a hand-written file, degrees to radians", "[io][protocol]") {
  test::ScratchDir dir("protocol");
  test::writeFile(dir / "p.json", kText);
  const Protocol p = io::readProtocol(dir / "p.json");
  CHECK(p.name == "mine");
  CHECK(p.description == "three targets");
  REQUIRE(p.targets.size() == 3);
  // 30 deg = pi/6 and 45 deg = pi/4: one multiplication by the rounded pi/180, so within 2 ulp.
  CHECK(p.targets[0].rotation_rad.y() == Approx(M_PI / 6).epsilon(4.5e-16));
  CHECK(p.targets[2].rotation_rad.z() == Approx(M_PI / 4).epsilon(4.5e-16));
  CHECK(p.targets[1].rotation_rad.x() == Approx(-M_PI / 12).epsilon(4.5e-16));
  CHECK(p.targets[0].rotation_rad.x() == 0.0);
  CHECK(p.targets[1].ae_xz_mm == Eigen::Vector2d(10, 30));
  CHECK(p.targets[0].label == "rot_y+30");
  CHECK(p.targets[1].label.empty());
}

TEST_CASE("protocol: named protocols round trip through a file", "[io][protocol]") {
  test::ScratchDir dir("protocol_rt");
  for (const Protocol& p : {quickProtocol(), fullProtocol()}) {
    io::writeProtocol(p, dir / "p.json");
    const Protocol back = io::readProtocol(dir / "p.json");
    CHECK(back.name == p.name);
    CHECK(back.description == p.description);
    REQUIRE(back.targets.size() == p.targets.size());
    for (std::size_t i = 0; i < p.targets.size(); ++i) {
      // rad -> deg -> rad: two roundings of a product/quotient, each <= 1/2 ulp relative, plus
      // pi/180's own rounding twice: within 4 ulp relative.
      for (int k = 0; k < 3; ++k) {
        CHECK(back.targets[i].rotation_rad(k) ==
              Approx(p.targets[i].rotation_rad(k)).epsilon(9e-16).margin(0));
      }
      CHECK(back.targets[i].ae_xz_mm == p.targets[i].ae_xz_mm);
      CHECK(back.targets[i].label == p.targets[i].label);
    }
  }
}

TEST_CASE("protocol: errors name the target index and the field", "[io][protocol]") {
  test::ScratchDir dir("protocol_err");
  const auto path = dir / "p.json";
  const auto read = [&](const std::string& text) {
    test::writeFile(path, text);
    return catchParseError([&] { (void)io::readProtocol(path); });
  };
  // Target 1 without ae_xz_mm: at target 1's object, line 4 column 3.
  checkLocation(read(replaced(kText, ", \"ae_xz_mm\": [10, 30]", "")), path, 4, 3,
                "/targets/1/ae_xz_mm (target 1): missing");
  // Two angles: at rotation_deg of target 2 (line 5, column 20), label in the message.
  checkLocation(read(replaced(kText, "[0, 0, 45]", "[0, 45]")), path, 5, 20,
                "target 2 \"rot_z+45\"): expected an array of 3");
  checkLocation(read(replaced(kText, "[0, 30, 0]", "[0, \"30\", 0]")), path, 3, 24,
                "/targets/0/rotation_deg/1");
  checkLocation(read(replaced(kText, "\"rot_y+30\"", "\"rot,y\"")), path, 3, 64,
                "/targets/0/label");
  checkLocation(read(replaced(kText, "[0, 25]", "[0, -25]")), path, 5, 48, "/targets/2/ae_xz_mm/1");
  checkLocation(read(replaced(kText, "[-15, 0, 0]", "[-150, 150, 0]")), path, 4, 20, "at most 180");
  checkLocation(read(replaced(kText, "\"rotation_deg\": [-15", "\"rotation_rad\": [-15")), path, 4,
                20, "/targets/1/rotation_rad (target 1): unknown key");
  checkLocation(read(R"({"name": "x", "targets": []})"), path, 1, 26, "at least one target");
  checkLocation(read(""), path, 1, 1, "empty file");
}
