#pragma once
// The simulator config file (aecal simulate --config, aecal collect --sim CONFIG, and the copy
// a journal keeps): read by the input policy (aecal/core/input_file.hpp) and the JSON checks
// (aecal/core/json_text.hpp) like every other aecal input (docs/cli.md "Input files").
#include <string>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "aecal/core/error.hpp"
#include "aecal/core/input_file.hpp"
#include "aecal/core/json_text.hpp"
#include "aecal/sim/config.hpp"

namespace aecal::cli {

/// The config in `file`; `option` names where it came from ("--config"). ParseError at the
/// line and column of a JSON error; InvalidArgument naming the file and the field otherwise.
/// With `sets_sos`, whether the file sets probe.sos_m_per_s itself (else `aecal simulate`
/// localises with the water's SOS, docs/simulator.md).
inline aecal::sim::SimConfig readSimConfigFile(const std::string& file, const std::string& option,
                                               bool* sets_sos = nullptr) {
  const std::string text = readInputFile(file, "simulator config (" + option + ")");
  checkJsonText(text, file);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    const auto [line, column] =
        aecal::detail::jsonTextPosition(text, e.byte == 0 ? 0 : e.byte - 1, 1);
    throw ParseError(file, line, column, std::string("invalid JSON: ") + e.what());
  }
  if (sets_sos) {
    *sets_sos = j.is_object() && j.contains("probe") && j["probe"].is_object() &&
                j["probe"].contains("sos_m_per_s");
  }
  try {
    return j.get<aecal::sim::SimConfig>();
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(fmt::format("{}: {}", file, e.what()));
  } catch (const nlohmann::json::exception& e) {
    throw InvalidArgument(fmt::format("{}: {}", file, e.what()));
  }
}

/// The config a journal's header keeps (context.sim_config), with the journal named when it is
/// not one aecal wrote.
inline aecal::sim::SimConfig simConfigFromJournal(const nlohmann::json& sim_config,
                                                  const std::string& journal) {
  try {
    return sim_config.get<aecal::sim::SimConfig>();
  } catch (const std::exception& e) {
    throw ParseError(journal, 1, 0,
                     fmt::format("the header's context.sim_config: {}; aecal did not write it so "
                                 "(edited or damaged): restore it, or start a new collection "
                                 "with another --journal (docs/collect.md 'Journal and resume')",
                                 e.what()));
  }
}

}  // namespace aecal::cli
