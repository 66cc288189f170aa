// Format dispatch by extension and data-set checksums.
#include <fmt/format.h>

#include "aecal/core/error.hpp"
#include "aecal/io/dataset_io.hpp"
#include "aecal/io/sha256.hpp"
#include "detail.hpp"

namespace aecal::io {

namespace detail {
Dataset readDatasetJsonFile(const std::filesystem::path& path);
}

namespace {
enum class Format { Csv, Json };

Format formatOf(const std::filesystem::path& path) {
  const std::string ext = path.extension().string();
  if (ext == ".csv" || ext == ".CSV") return Format::Csv;
  if (ext == ".json" || ext == ".JSON") return Format::Json;
  throw InvalidArgument(fmt::format(
      "data set '{}': unknown extension '{}'; use .csv (CSV + .meta.json sidecar) or .json",
      path.string(), ext));
}
}  // namespace

std::filesystem::path sidecarPathFor(const std::filesystem::path& csv_path) {
  std::filesystem::path p = csv_path;
  p.replace_extension(".meta.json");
  return p;
}

Dataset readDataset(const std::filesystem::path& path) {
  if (formatOf(path) == Format::Csv) return readDatasetCsv(path, sidecarPathFor(path));
  return detail::readDatasetJsonFile(path);
}

void writeDataset(const Dataset& dataset, const std::filesystem::path& path) {
  if (formatOf(path) == Format::Csv) {
    writeDatasetCsv(dataset, path, sidecarPathFor(path));
    return;
  }
  detail::writeTextFile(path, detail::prettyJson(detail::datasetToOrderedJson(dataset)));
}

std::string datasetSha256(const std::filesystem::path& path) {
  if (formatOf(path) == Format::Csv) {
    const std::filesystem::path sidecar = sidecarPathFor(path);
    return fmt::format("{}:{}, {}:{}", path.filename().string(), sha256File(path),
                       sidecar.filename().string(), sha256File(sidecar));
  }
  return fmt::format("{}:{}", path.filename().string(), sha256File(path));
}

}  // namespace aecal::io
