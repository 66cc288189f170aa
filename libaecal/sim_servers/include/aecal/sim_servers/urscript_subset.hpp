#pragma once
/// \file
/// The URScript subset the simulated controller runs: `movel(p[...], a=, v=)`, `movej(p[...],
/// a=, v=)` (with a pose target), `stopl(a)`, `stopj(a)`, `sleep(t)`, `textmsg(...)` (ignored),
/// either as bare lines or inside one `def name(): ... end` program; `#` comments. A pure parser,
/// so its errors are tested on strings.

#include <array>
#include <string>
#include <string_view>
#include <vector>

namespace aecal::sim_servers {

/// One statement of the subset.
struct ScriptCommand {
  enum class Kind { Movel, Movej, Stopl, Stopj, Sleep };
  Kind kind = Kind::Movel;
  /// Target p[x, y, z, rx, ry, rz] [m, rotation vector rad] (movel, movej).
  std::array<double, 6> pose{};
  /// a [m/s^2] (movel, stopl; rad/s^2 for movej/stopj); 0 = not given.
  double a = 0.0;
  /// v [m/s] (movel; rad/s for movej); 0 = not given.
  double v = 0.0;
  /// sleep duration [s].
  double t = 0.0;
};

/// Parse a whole program text. Throws aecal::ParseError (file "URScript", 1-based line and
/// column) for anything outside the subset, naming the statement.
std::vector<ScriptCommand> parseUrScript(std::string_view text);

}  // namespace aecal::sim_servers
