// What the input checksum costs on a large data set (docs/benchmarks.md "Input checksum"):
// reading a CSV data set of N observations (default 10^6) alone, then followed by
// datasetSha256 (the files hashed again after parsing, as `aecal solve` did), then
// readDatasetChecksummed (each file read once, hashed on a second thread while parsed).
// Median wall time of R repetitions (default 5). Usage: bench_input_checksum [N] [R] [DIR]
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "aecal/io/dataset_io.hpp"
#include "aecal_test/synthetic.hpp"

namespace {
template <class F>
double medianS(int reps, F&& f) {
  std::vector<double> t;
  for (int i = 0; i < reps; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}
}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 1000000;
  const int reps = argc > 2 ? std::atoi(argv[2]) : 5;
  const std::filesystem::path dir = argc > 3 ? argv[3] : std::filesystem::temp_directory_path();
  aecal::test::SyntheticOptions o;
  o.count = n;
  o.sigma_lateral_mm = 0.1;
  o.sigma_axial_mm = 0.05;
  const std::filesystem::path csv = dir / "bench_input_checksum.csv";
  aecal::io::writeDataset(aecal::test::makeSynthetic(o), csv);
  const auto bytes = std::filesystem::file_size(csv);
  std::size_t sink = 0;
  const double read_s =
      medianS(reps, [&] { sink += aecal::io::readDataset(csv).observations.size(); });
  const double after_s = medianS(reps, [&] {
    sink += aecal::io::readDataset(csv).observations.size();
    sink += aecal::io::datasetSha256(csv).size();
  });
  const double together_s = medianS(reps, [&] {
    const aecal::io::ChecksummedDataset d = aecal::io::readDatasetChecksummed(csv);
    sink += d.dataset.observations.size() + d.sha256.size();
  });
  fmt::print("{} observations, CSV {:.1f} MB, median of {} runs (sink {})\n", n,
             static_cast<double>(bytes) / 1e6, reps, sink);
  fmt::print("read only                          {:7.3f} s\n", read_s);
  fmt::print("read, then hash the files again    {:7.3f} s  (+{:.1f} %)\n", after_s,
             100.0 * (after_s / read_s - 1.0));
  fmt::print("read and hash on a second thread   {:7.3f} s  (+{:.1f} %)\n", together_s,
             100.0 * (together_s / read_s - 1.0));
  std::filesystem::remove(csv);
  std::filesystem::remove(aecal::io::sidecarPathFor(csv));
  return 0;
}
