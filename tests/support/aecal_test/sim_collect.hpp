#pragma once
/// \file
/// Collections on the simulated world, set up as `aecal collect --sim` does: the simulated
/// user's teach, and the probe with the speed of sound of the simulated water (shared by the
/// collect, adaptive, manual and live-view tests and the collection benchmarks). Include only
/// where aecal::sim and aecal::collect are linked.

#include <cstdint>
#include <string>

#include "aecal/collect/engine.hpp"
#include "aecal/sim/world.hpp"

namespace aecal::test {

/// Collect options of `strategy`'s preset with the world's localising probe.
inline collect::CollectOptions optionsFor(const sim::World& w,
                                          const std::string& strategy = "fast") {
  collect::CollectOptions o;
  o.strategy = strategy;
  o.applyStrategyPreset();
  o.probe = w.localisingProbe();
  return o;
}

/// The default simulator config with seed `seed`: what most simulated collections start from.
inline sim::SimConfig seededSimConfig(std::uint64_t seed) {
  sim::SimConfig config;
  config.seed = seed;
  return config;
}

}  // namespace aecal::test
