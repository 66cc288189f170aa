// The simulated controller's RTDE inputs (speed slider, digital and analog outputs), without
// sockets: what a client writes through an input recipe shows in the outputs, and the slider
// scales a program's motion the way the controller scales time.

#include <catch2/catch.hpp>

#include <limits>

#include "aecal/core/error.hpp"
#include "aecal/core/ur_pose.hpp"
#include "aecal/sim_servers/sim_controller.hpp"
#include "aecal/ur/urscript.hpp"

using namespace aecal;
using namespace aecal::sim_servers;

namespace {

/// A world whose arm lands exactly on its targets, so move durations follow the profile alone.
sim::SimConfig exactArm() {
  sim::SimConfig c;
  c.robot.repeatability_mm = 0.0;
  c.robot.repeatability_deg = 0.0;
  return c;
}

/// Duration [s] of a 10 mm movel at v = 0.05 m/s, a = 0.5 m/s^2 with the slider at `fraction`.
double moveDurationS(double fraction) {
  SimController c(exactArm(), SimControllerOptions{});
  c.setSpeedSliderFraction(fraction);
  Eigen::Isometry3d target = c.world().robot().truePose();
  target.translation().x() += 10.0;
  REQUIRE(c.runProgram(ur::urscript::movelProgram(toUrPose(target), 0.5, 0.05)));
  const double start = c.world().nowS();
  const auto end = c.world().robot().moveEndS();
  REQUIRE(end);
  return *end - start;
}

}  // namespace

TEST_CASE("speed slider: v scaled by s and a by s^2, so a move takes 1/s as long") {
  // Trapezoid, 10 mm at 50 mm/s and 500 mm/s^2: T = d/v + v/a = 0.2 + 0.1 = 0.3 s. With v*s and
  // a*s^2 the ramps still cover v^2/a = 5 mm < 10 mm (a trapezoid for every s), and
  // T(s) = d/(v s) + v/(a s) = T/s. The program carries the target in metres with 6 decimals,
  // so d is 10 mm only to sqrt(3) * 0.5 um and T(1) = 0.3 s to 0.87e-3 mm / 50 mm/s = 1.8e-5 s;
  // the same d enters every run, so T(s) * s = T(1) holds to rounding (1e-9 s).
  const double full = moveDurationS(1.0);
  CHECK(full == Approx(0.3).margin(1.8e-5));
  CHECK(moveDurationS(0.5) == Approx(full / 0.5).margin(1e-9));
  CHECK(moveDurationS(0.25) == Approx(full / 0.25).margin(1e-9));
  // 0 would never end the program: it runs as 1 % (30 s).
  CHECK(moveDurationS(0.0) == Approx(full / 0.01).margin(1e-9));
}

TEST_CASE("speed slider is reported, clamped to 0..1, NaN ignored") {
  SimController c(sim::SimConfig{}, SimControllerOptions{});
  CHECK(c.snapshot().speed_slider_fraction == 1.0);  // a booted controller's slider: 100 %
  c.setSpeedSliderFraction(0.4);
  CHECK(c.snapshot().speed_slider_fraction == 0.4);
  c.setSpeedSliderFraction(std::numeric_limits<double>::quiet_NaN());
  CHECK(c.snapshot().speed_slider_fraction == 0.4);
  c.setSpeedSliderFraction(1.5);
  CHECK(c.snapshot().speed_slider_fraction == 1.0);
  c.setSpeedSliderFraction(-0.1);
  CHECK(c.snapshot().speed_slider_fraction == 0.0);
}

TEST_CASE("digital outputs change only where the mask is set, analog outputs by index") {
  SimController c(sim::SimConfig{}, SimControllerOptions{});
  CHECK(c.snapshot().digital_output_bits == 0);
  c.setDigitalOutputs(0b1111, 0b1010);
  CHECK(c.snapshot().digital_output_bits == 0b1010);
  c.setDigitalOutputs(0b0011, 0b1111);  // bits 2, 3 untouched
  CHECK(c.snapshot().digital_output_bits == 0b1011);
  c.setDigitalOutputs(0, ~std::uint64_t{0});  // empty mask: nothing changes
  CHECK(c.snapshot().digital_output_bits == 0b1011);
  c.setDigitalOutputs(std::uint64_t{1} << 17, ~std::uint64_t{0});  // tool output 1
  CHECK(c.snapshot().digital_output_bits == (0b1011u | (1u << 17)));

  c.setStandardAnalogOutput(1, 0.75);
  CHECK(c.snapshot().standard_analog_output[1] == 0.75);
  CHECK(c.snapshot().standard_analog_output[0] == 0.0);
  c.setStandardAnalogOutput(0, 2.0);
  CHECK(c.snapshot().standard_analog_output[0] == 1.0);
  CHECK_THROWS_AS(c.setStandardAnalogOutput(2, 0.5), InvalidArgument);
  CHECK_THROWS_AS(c.setStandardAnalogOutput(-1, 0.5), InvalidArgument);
}
