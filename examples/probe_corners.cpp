// The smallest use of the installed package: the header-only core needs only Eigen.
#include <cstdio>

#include "aecal/core/probe.hpp"

int main() {
  aecal::ProbeGeometry probe;  // the paper's 128-element, 38 mm linear probe
  std::printf("pitch %.4f mm\n", probe.pitchMm());
  for (const auto& c : probe.corners())
    std::printf("corner (%g, %g, %g) mm\n", c.x(), c.y(), c.z());
  return 0;
}
