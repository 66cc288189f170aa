// The one-file JSON data set ("format": "aecal-dataset") and the pieces the CSV sidecar shares.
#include <iterator>

#include <fmt/format.h>

#include "aecal/core/bounds.hpp"
#include "aecal/core/error.hpp"
#include "aecal/io/dataset_io.hpp"
#include "detail.hpp"

namespace aecal::io {

using nlohmann::json;

namespace {

detail::ojson readingToJson(const AeReading& r) {
  return {{"ntotal", r.ntotal},
          {"dly_samples", r.dly_samples},
          {"es", r.es},
          {"tc", r.tc},
          {"t_s", r.t_s}};
}

AeReading readingFromJson(const detail::JsonCursor& c) {
  c.requireObject({"ntotal", "dly_samples", "es", "tc", "t_s"});
  // Ranges: aecal/core/bounds.hpp, the localisation's own.
  AeReading r;
  const detail::JsonCursor ntotal = c.member("ntotal");
  r.ntotal = ntotal.integer();
  if (const std::string p = bounds::ntotalProblem(r.ntotal); !p.empty()) ntotal.fail(p);
  r.dly_samples = c.member("dly_samples").boundedNumber(bounds::delayProblem);
  const detail::JsonCursor es = c.member("es");
  r.es = es.integer();
  if (const std::string p = bounds::esProblem(r.es, r.ntotal); !p.empty()) es.fail(p);
  const detail::JsonCursor tc = c.member("tc");
  r.tc = tc.integer();
  if (const std::string p = bounds::tcProblem(r.tc); !p.empty()) tc.fail(p);
  if (const auto t = c.optionalMember("t_s")) r.t_s = t->boundedNumber(bounds::timeProblem);
  return r;
}

/// The rotations projected so far: base_T_tool's, and each pose group's (detail::kPoseGroups).
struct Repairs {
  detail::RotationRepairs base;
  detail::RotationRepairs groups[std::size(detail::kPoseGroups)];
};

Observation observationFromJson(const detail::JsonCursor& c, std::size_t index, Repairs& repairs) {
  c.requireObject({"time_s", "base_T_tool", "p_image_xz", "reading", "ae_sensitivity", "tags",
                   "tc_profile", "tracker_T_marker", "reported_base_T_tool"});
  Observation ob;
  if (const auto t = c.optionalMember("time_s")) ob.time_s = t->boundedNumber(bounds::timeProblem);
  ob.base_T_tool = c.member("base_T_tool").rigidTransform(&repairs.base, index);
  const Eigen::Vector2d xz = c.member("p_image_xz").lengthsMm<2>();
  ob.p_image = Eigen::Vector3d(xz.x(), 0.0, xz.y());
  if (const auto r = c.optionalMember("reading")) ob.reading = readingFromJson(*r);
  // The AE board's setting, in its own units (docs/formats.md): any finite number.
  if (const auto a = c.optionalMember("ae_sensitivity")) ob.ae_sensitivity = a->finiteNumber();
  if (const auto tags = c.optionalMember("tags")) {
    const std::size_t n = tags->arraySize();
    for (std::size_t k = 0; k < n; ++k) {
      const detail::JsonCursor tc = tags->element(k);
      std::string tag = tc.string();
      if (const std::string p = detail::tagProblem(tag); !p.empty()) tc.fail(p);
      ob.tags.push_back(std::move(tag));
    }
  }
  if (const auto p = c.optionalMember("tc_profile")) ob.tc_profile = detail::tcProfileFromJson(*p);
  for (std::size_t g = 0; g < std::size(detail::kPoseGroups); ++g)
    if (const auto t = c.optionalMember(detail::kPoseGroups[g].key))
      ob.*detail::kPoseGroups[g].pose = t->rigidTransform(&repairs.groups[g], index);
  return ob;
}

Dataset datasetFromCursor(const detail::JsonCursor& c) {
  c.checkFormat("aecal-dataset", kDatasetFormatVersion);
  c.requireObject({"format", "version", "unit", "probe", "provenance", "truth", "observations"});
  Dataset d;
  d.unit = detail::unitFromJson(c.member("unit"));
  d.probe = detail::probeFromJson(c.member("probe"));
  if (const auto p = c.optionalMember("provenance")) d.provenance = p->string();
  if (const auto t = c.optionalMember("truth")) d.truth = detail::truthFromJson(*t);
  const detail::JsonCursor obs = c.member("observations");
  const std::size_t n = obs.arraySize();
  d.observations.reserve(n);
  Repairs repairs;
  for (std::size_t i = 0; i < n; ++i)
    d.observations.push_back(observationFromJson(obs.element(i), i, repairs));
  // Each pose group on all observations or none (docs/formats.md "Tracker poses").
  for (const detail::PoseGroup& g : detail::kPoseGroups) {
    const bool first = n > 0 && (d.observations.front().*g.pose).has_value();
    for (std::size_t i = 1; i < n; ++i) {
      const bool here = (d.observations[i].*g.pose).has_value();
      if (first && !here)
        obs.element(i).fail(fmt::format(
            "no {0}, but observation 0 has one: a data set has a {1} on every observation or on "
            "none (docs/formats.md \"{2}\"); drop the observations without one, or every {0}",
            g.key, g.noun, g.section));
      if (!first && here)
        obs.element(i).member(g.key).fail(
            fmt::format("observation 0 has no {0} but this one has: a data set has a {1} on every "
                        "observation or on none (docs/formats.md \"{2}\")",
                        g.key, g.noun, g.section));
    }
  }
  if (std::string w = repairs.base.warning(c.sourceName()); !w.empty())
    d.warnings.push_back(std::move(w));
  for (std::size_t g = 0; g < std::size(detail::kPoseGroups); ++g)
    if (std::string w = repairs.groups[g].warning(
            fmt::format("{} ({})", c.sourceName(), detail::kPoseGroups[g].key));
        !w.empty())
      d.warnings.push_back(std::move(w));
  return d;
}

}  // namespace

namespace detail {

ojson datasetToOrderedJson(const Dataset& dataset) {
  validateForWrite(dataset);
  ojson obs = ojson::array();
  for (const Observation& ob : dataset.observations) {
    ojson o = {{"time_s", ob.time_s},
               {"base_T_tool", transformToJson(ob.base_T_tool)},
               {"p_image_xz", {ob.p_image.x(), ob.p_image.z()}}};
    if (ob.reading) o["reading"] = readingToJson(*ob.reading);
    if (ob.ae_sensitivity) o["ae_sensitivity"] = *ob.ae_sensitivity;
    if (!ob.tags.empty()) o["tags"] = ob.tags;
    if (!ob.tc_profile.empty()) o["tc_profile"] = tcProfileToJson(ob.tc_profile);
    for (const PoseGroup& g : kPoseGroups)
      if (ob.*g.pose) o[g.key] = transformToJson(*(ob.*g.pose));
    obs.push_back(std::move(o));
  }
  ojson j = {{"format", "aecal-dataset"},
             {"version", kDatasetFormatVersion},
             {"unit", unitName(dataset.unit)},
             {"probe", probeToJson(dataset.probe)},
             {"provenance", dataset.provenance}};
  if (dataset.truth) j["truth"] = truthToJson(*dataset.truth);
  j["observations"] = std::move(obs);
  return j;
}

}  // namespace detail

json datasetToJson(const Dataset& dataset) {
  return detail::convertJson<json>(detail::datasetToOrderedJson(dataset));
}

Dataset parseDatasetJson(std::string_view text, const std::string& source_name) {
  const detail::JsonSource source{source_name, text};
  const json j = detail::parseJsonText(text, source_name);
  return datasetFromCursor(detail::JsonCursor(j, source));
}

Dataset datasetFromJson(const json& j, const std::string& source_name) {
  const detail::JsonSource source{source_name, {}};
  return datasetFromCursor(detail::JsonCursor(j, source));
}

namespace detail {

Dataset readDatasetJsonFile(const std::filesystem::path& path) {
  return parseDatasetJson(readTextFile(path, "data set"), path.string());
}

}  // namespace detail

}  // namespace aecal::io
