#pragma once
/// \file
/// Runs a parsed URScript program (urscript_program.hpp) in simulated time, as the controller
/// does: the threads the main program starts with `run`, then the main program, take turns in
/// each controller cycle; each runs until it
/// waits (sync() for one controller cycle, a move until the arm stops, sleep), so statements in
/// between take no time. A thread that runs 100 000 statements without waiting is an infinite
/// loop: the program stops with a runtime error, as on a controller. The world is reached
/// through a Host (SimController), so the runner is tested without one.

#include <array>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "aecal/sim_servers/urscript_program.hpp"

namespace aecal::sim_servers {

/// One motion a program commands.
struct MoveCommand {
  enum class Kind { Movel, Movej, Stopl, Stopj };
  Kind kind = Kind::Movel;
  /// Target p[x, y, z, rx, ry, rz] [m, rotation vector rad] (movel, movej).
  std::array<double, 6> pose{};
  /// a [m/s^2] (movel, stopl; rad/s^2 for movej, stopj); 0 = not given.
  double a = 0.0;
  /// v [m/s] (movel; rad/s for movej); 0 = not given.
  double v = 0.0;
};

namespace urscript {

/// A URScript value.
struct Value {
  enum class Kind { Number, Bool, String, Pose, List, Thread };
  Kind kind = Kind::Number;
  double number = 0.0;    ///< Number; Bool 0 / 1; Thread: its id
  std::vector<double> v;  ///< Pose (6 elements), List
  std::string text;       ///< String
};

/// What a program can reach of the controller. Register kinds: 'i' integer, 'f' float,
/// 'b' boolean (value 0 / 1).
class Host {
 public:
  virtual ~Host() = default;
  virtual double nowS() const = 0;    ///< simulated time [s]
  virtual double cycleS() const = 0;  ///< the controller cycle sync() waits for [s]
  /// Start a move or a stop; throws aecal::Error when the controller refuses it.
  virtual void move(const MoveCommand& c) = 0;
  virtual bool moving() const = 0;
  virtual double inputRegister(char kind, int index) const = 0;
  virtual double outputRegister(char kind, int index) const = 0;
  virtual void setOutputRegister(char kind, int index, double value) = 0;
  /// rtde_set_watchdog(variable, min_frequency_hz, action): action "IGNORE", "PAUSE", "STOP".
  virtual void setWatchdog(const std::string& variable, double hz, const std::string& action) = 0;
  virtual std::array<double, 6> actualTcpPose() = 0;
  virtual std::array<double, 6> targetTcpPose() = 0;
  virtual std::array<double, 6> actualQ() = 0;
  /// The pose (UR units) the arm reaches at joint positions `q` (forward kinematics).
  virtual std::array<double, 6> poseOfJoints(const std::array<double, 6>& q) = 0;
  virtual void textMessage(const std::string& text) = 0;
};

/// See file comment.
class Runner {
 public:
  explicit Runner(Host& host) : host_(host) {}

  /// Replace whatever runs by `program`, from its first statement.
  void start(Program program);
  /// Run every thread until each waits or ends (at the Host's current time). A runtime error
  /// ends the program; takeError() returns it.
  void step();
  /// End the program (dashboard stop, a new program, a protective stop). Stops no motion.
  void stop();
  /// Pause: threads stand still, a move in progress is stopped and re-commanded on resume().
  void pause();
  void resume();

  bool running() const { return !threads_.empty(); }
  bool paused() const { return paused_ && running(); }
  /// The program's name (its def), empty when nothing runs.
  const std::string& name() const { return name_; }
  /// Earliest time a thread waiting for sync() or sleep wakes; std::nullopt when none does.
  std::optional<double> nextWakeS() const;
  /// The runtime error that ended the last program, once.
  std::optional<std::string> takeError();

 private:
  struct Frame {
    const Block* block = nullptr;
    std::size_t pc = 0;
    bool function = false;  ///< a user function's body: return pops to here
  };
  struct Thread {
    std::uint64_t id = 0;
    std::vector<Frame> stack;
    enum class Wait { None, Time, Move } wait = Wait::None;
    double wake_s = 0.0;
    std::optional<MoveCommand> move;  ///< the move it waits for (re-commanded on resume)
    bool done = false;
  };

  /// Run `t` until it waits or ends; false when the program must end (halt or error).
  bool runThread(Thread& t);
  bool execute(Thread& t, const Stmt& s);
  Value eval(const Expr& e);
  Value call(const Expr& e);
  MoveCommand moveCommand(const Expr& e);
  double number(const Expr& e, const char* what);
  [[noreturn]] void runtimeError(std::size_t line, const std::string& what) const;
  void collect(const Block& b);

  Host& host_;
  std::shared_ptr<const Program> program_;
  std::string name_;
  std::deque<Thread> threads_;  ///< a deque: `run` adds threads while one of them executes
  std::map<std::string, const Block*> functions_, thread_bodies_;
  std::map<std::string, Value> variables_;
  std::uint64_t next_thread_id_ = 1;
  bool paused_ = false;
  bool halt_ = false;
  std::optional<std::string> error_;
};

}  // namespace urscript
}  // namespace aecal::sim_servers
