// SimConfig <-> JSON, unknown keys, validation, the parameter table.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "aecal/core/error.hpp"
#include "aecal/sim/config.hpp"
#include "aecal/sim/world.hpp"

using namespace aecal;
using namespace aecal::sim;

namespace {
std::string messageOf(const nlohmann::json& j) {
  try {
    (void)j.get<SimConfig>();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("config round-trips through JSON", "[sim][config]") {
  SimConfig c;
  c.seed = 99;
  c.water.temperature_c = 24.5;
  c.ae.P_base = {1.0, 2.0, 3.0};
  c.probe.element_count = 64;
  c.robot.box_max_base = {500.0, 600.0, 700.0};
  c.faults.push_back(Fault::byTime(FaultKind::ConnectionLoss, 3.0, 2.0));
  c.faults.push_back(Fault::byCount(FaultKind::GarbageReading, 4, 2));
  const nlohmann::json j = c;
  CHECK(j["water"]["temperature_c"] == 24.5);
  CHECK(j["ae"]["P_base"] == nlohmann::json({1.0, 2.0, 3.0}));
  CHECK(j["faults"][0]["kind"] == "connection_loss");
  const SimConfig back = j.get<SimConfig>();
  CHECK(nlohmann::json(back) == j);
  CHECK(back.seed == 99);
  CHECK(back.probe.element_count == 64);
  REQUIRE(back.faults.size() == 2);
  CHECK(back.faults[1].kind == FaultKind::GarbageReading);
  CHECK(back.faults[1].first == 4);
}

TEST_CASE("a partial config overrides only what it names", "[sim][config]") {
  const auto j = nlohmann::json::parse(R"({"ae": {"tc_max": 80}, "robot": {"settle_s": 0.5}})");
  const SimConfig c = j.get<SimConfig>();
  CHECK(c.ae.tc_max == 80.0);
  CHECK(c.robot.settle_s == 0.5);
  CHECK(c.ae.tc_threshold == SimConfig{}.ae.tc_threshold);
  CHECK(c.probe.sos_m_per_s == 1540.0);
}

TEST_CASE("unknown keys and wrong types are errors naming the key", "[sim][config]") {
  CHECK(messageOf(nlohmann::json::parse(R"({"ae": {"tc_maxx": 1}})")).find("'ae.tc_maxx'") !=
        std::string::npos);
  CHECK(messageOf(nlohmann::json::parse(R"({"rbot": {}})")).find("'rbot'") != std::string::npos);
  CHECK(messageOf(nlohmann::json::parse(R"({"robot": {"speed_mm_per_s": "fast"}})"))
            .find("'robot.speed_mm_per_s' must be a number") != std::string::npos);
  CHECK(messageOf(nlohmann::json::parse(R"({"ae": {"P_base": [1, 2]}})")).find("'ae.P_base'") !=
        std::string::npos);
  CHECK(messageOf(nlohmann::json::parse(R"({"ae": 3})")).find("'ae' must be an object") !=
        std::string::npos);
  CHECK(messageOf(nlohmann::json::parse(R"({"faults": [{"kind": "meteor"}]})")).find("meteor") !=
        std::string::npos);
  CHECK(messageOf(nlohmann::json::parse(R"({"faults": [{"kind": "drop_reading", "when": 1}]})"))
            .find("'faults[].when'") != std::string::npos);
  CHECK(messageOf(nlohmann::json::parse(R"({"seed": -1})")).find("'seed'") != std::string::npos);
}

TEST_CASE("validation names the parameter and its value", "[sim][config]") {
  SimConfig c;
  c.robot.speed_mm_per_s = -5.0;
  try {
    World w(c);
    FAIL("expected InvalidArgument");
  } catch (const InvalidArgument& e) {
    CHECK(std::string(e.what()).find("robot.speed_mm_per_s") != std::string::npos);
    CHECK(std::string(e.what()).find("-5") != std::string::npos);
  }
  SimConfig d;
  d.robot.box_min_base.z() = 1000.0;
  CHECK_THROWS_AS(d.validate(), InvalidArgument);
  CHECK_NOTHROW(SimConfig{}.validate());
}

TEST_CASE("the parameter table lists every key with its default", "[sim][config]") {
  const auto table = parameterTable();
  const nlohmann::json j = SimConfig{};
  // Every row is a JSON key and vice versa (faults aside).
  std::size_t leaves = 0;
  for (const auto& [group, value] : j.items()) {
    if (group == "faults") continue;
    leaves += value.is_object() ? value.size() : 1;
  }
  CHECK(table.size() == leaves);
  bool found = false;
  for (const auto& row : table) {
    CHECK_FALSE(row.description.empty());
    if (row.key == "ae.tc_max") {
      CHECK(row.value == "120");
      found = true;
    }
  }
  CHECK(found);
}
