// Format dispatch by extension and data-set checksums.
#include <future>

#include <fmt/format.h>

#include "aecal/core/error.hpp"
#include "aecal/io/dataset_io.hpp"
#include "aecal/io/output.hpp"
#include "aecal/io/sha256.hpp"
#include "detail.hpp"

namespace aecal::io {

namespace detail {
Dataset readDatasetJsonFile(const std::filesystem::path& path);
}

namespace {
enum class Format { Csv, Json };

Format formatOf(const std::filesystem::path& path) {
  return datasetFiles(path).size() == 2 ? Format::Csv : Format::Json;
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

ChecksummedDataset readDatasetChecksummed(const std::filesystem::path& path) {
  const std::vector<std::filesystem::path> files = datasetFiles(path);
  if (files.size() == 2) {
    std::error_code ec;
    // readDatasetCsv's message for a missing sidecar says how to write one.
    if (!std::filesystem::exists(files[1], ec)) return {readDataset(path), {}};
  }
  std::vector<std::string> texts;
  texts.push_back(detail::readTextFile(files[0], "data set"));
  if (files.size() == 2) texts.push_back(detail::readTextFile(files[1], "data-set sidecar"));
  // The texts are not modified until the hash is joined.
  std::future<std::string> sha = std::async(std::launch::async, [&files, &texts] {
    std::string s;
    for (std::size_t i = 0; i < files.size(); ++i)
      s += fmt::format("{}{}:{}", i ? ", " : "", files[i].filename().string(), sha256Hex(texts[i]));
    return s;
  });
  ChecksummedDataset out;
  try {
    out.dataset = files.size() == 2
                      ? parseDatasetCsv(texts[0], texts[1], files[0].string(), files[1].string())
                      : parseDatasetJson(texts[0], files[0].string());
  } catch (...) {
    sha.wait();
    throw;
  }
  out.sha256 = sha.get();
  return out;
}

}  // namespace aecal::io
