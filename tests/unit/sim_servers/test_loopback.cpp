// Which listening addresses warn (aecal-sim --bind, aecal collect --igtl-host): everything
// outside 127.0.0.0/8 and ::1 (docs/hardware.md, "Listening addresses").

#include <catch2/catch.hpp>

#include "aecal/core/loopback.hpp"

TEST_CASE("loopback addresses do not warn, every other address does") {
  for (const char* a : {"127.0.0.1", "127.1.2.3", "::1", "::ffff:127.0.0.1", "localhost"}) {
    INFO(a);
    CHECK(aecal::isLoopbackAddress(a));
    CHECK_FALSE(aecal::nonLoopbackWarning("--bind", a, "x"));
  }
  for (const char* a :
       {"0.0.0.0", "::", "192.168.1.10", "128.0.0.1", "::2", "10.0.0.1", "robot.local", ""}) {
    INFO(a);
    CHECK_FALSE(aecal::isLoopbackAddress(a));
    const auto w = aecal::nonLoopbackWarning("--igtl-host", a, "the live view");
    REQUIRE(w);
    CHECK_THAT(*w,
               Catch::StartsWith("warning: --igtl-host ") &&
                   Catch::Contains("the live view will accept connections from other machines"));
  }
}
