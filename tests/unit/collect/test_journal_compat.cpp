// The journal's encodings are io's codecs in their journal layout (aecal/io/codecs.hpp): a
// journal written before they moved there (data/journal_quick_main_79e4f05.jsonl, written by
// `aecal collect --sim --protocol quick` at main 79e4f05) must read back, and rewriting what
// was read must give the same bytes, line for line.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "aecal/collect/journal.hpp"
#include "aecal/core/error.hpp"
#include "aecal/core/protocol.hpp"
#include "aecal/io/codecs.hpp"
#include "aecal/io/protocol_io.hpp"
#include "aecal_test/scratch_dir.hpp"

using namespace aecal;
using namespace aecal::collect;
namespace fs = std::filesystem;

namespace {

std::string readBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

}  // namespace

TEST_CASE("a journal written by an earlier aecal reads back and rewrites to the same bytes",
          "[collect][journal]") {
  const fs::path fixture = fs::path(AECAL_JOURNAL_FIXTURE_DIR) / "journal_quick_main_79e4f05.jsonl";
  const std::string old_text = readBytes(fixture);
  REQUIRE(!old_text.empty());
  const JournalContents c = parseJournal(old_text, fixture.string());
  // What the run recorded (out.txt of that run: 14 observations, the quick protocol, water at
  // 20 C: 1482.38 m/s).
  CHECK(c.protocol.name == "quick");
  CHECK(c.protocol.targets.size() == 14);
  CHECK(c.observations.size() == 14);
  REQUIRE(c.origin);
  CHECK(c.ended);
  CHECK(c.probe.sos_m_per_s == Approx(1482.38).margin(0.01));
  CHECK(c.warning.empty());
  // Written before the robot's report was kept (docs/collect.md "Search while moving").
  for (const JournalObservation& o : c.observations)
    CHECK_FALSE(o.observation.reported_base_T_tool);

  // Rewrite every line from what was read (estimates from their raw lines) with today's writer.
  const fs::path out = aecal::test::scratchFile("collect", "journal_rewrite.jsonl");
  fs::remove(out);
  {
    JournalWriter w =
        JournalWriter::create(out, c.protocol, c.teach, c.probe, c.strategy, c.context);
    std::size_t next = 0;
    for (const std::string& l : lines(old_text)) {
      const nlohmann::json j = nlohmann::json::parse(l);
      const std::string type = j.at("type").get<std::string>();
      if (type == "origin") {
        w.writeOrigin(*c.origin);
      } else if (type == "observation") {
        REQUIRE(next < c.observations.size());
        w.writeObservation(c.observations[next++]);
      } else if (type == "estimate") {
        std::optional<Eigen::Vector4d> sigma;
        if (const auto it = j.find("corner_sigma_mm"); it != j.end()) {
          const std::vector<double> v = it->get<std::vector<double>>();
          REQUIRE(v.size() == 4);
          sigma = Eigen::Vector4d(v[0], v[1], v[2], v[3]);
        }
        w.writeEstimate(j.at("observations").get<std::size_t>(),
                        poseFromJson(j.at("tool_T_image"), "pose"), sigma,
                        j.at("time_s").get<double>());
      } else if (type == "end") {
        w.writeEnd(j.at("time_s").get<double>());
      } else {
        REQUIRE(type == "header");
      }
    }
  }
  const std::vector<std::string> a = lines(old_text), b = lines(readBytes(out));
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    INFO("line " << i + 1);
    CHECK(a[i] == b[i]);
  }
  fs::remove(out);
}

TEST_CASE("a protocol and its targets round-trip through the journal layout to the bit",
          "[collect][journal]") {
  // Radians as the engine ran them (no degree conversion), and a protocol that grows from no
  // targets (manual mode): its targets arrive as "target" lines.
  const Protocol quick = *namedProtocol("quick");
  const nlohmann::json j = io::protocolToJson(quick, io::Layout::Journal);
  CHECK(j.at("targets").at(0).contains("rotation_rad"));
  const Protocol back = io::protocolFromJson(j, "protocol", io::Layout::Journal);
  REQUIRE(back.targets.size() == quick.targets.size());
  for (std::size_t k = 0; k < quick.targets.size(); ++k) {
    CHECK(back.targets[k].rotation_rad == quick.targets[k].rotation_rad);
    CHECK(back.targets[k].ae_xz_mm == quick.targets[k].ae_xz_mm);
    CHECK(back.targets[k].label == quick.targets[k].label);
  }
  // A protocol file needs a target; the journal's header may have none yet.
  Protocol empty;
  empty.name = "manual";
  CHECK(io::protocolFromJson(io::protocolToJson(empty, io::Layout::Journal), "protocol",
                             io::Layout::Journal)
            .targets.empty());
  CHECK_THROWS_AS(io::protocolFromJson(io::protocolToJson(empty), "p.json"), ParseError);

  const fs::path path = aecal::test::scratchFile("collect", "journal_targets.jsonl");
  fs::remove(path);
  Teach teach;
  teach.base_t_Px = {30, 0, 0};
  teach.base_t_Py = {0, 30, 0};
  {
    JournalWriter w = JournalWriter::create(path, empty, teach, ProbeGeometry{}, "manual", {});
    for (std::size_t k = 0; k < quick.targets.size(); ++k)
      w.writeTarget(k, quick.targets[k], static_cast<double>(k));
  }
  const JournalContents c = readJournal(path);
  REQUIRE(c.protocol.targets.size() == quick.targets.size());
  for (std::size_t k = 0; k < quick.targets.size(); ++k) {
    CHECK(c.protocol.targets[k].rotation_rad == quick.targets[k].rotation_rad);
    CHECK(c.protocol.targets[k].ae_xz_mm == quick.targets[k].ae_xz_mm);
  }
  CHECK(c.teach.base_t_Px == teach.base_t_Px);
  fs::remove(path);
}
