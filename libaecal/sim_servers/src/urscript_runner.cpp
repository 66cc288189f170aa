#include "aecal/sim_servers/urscript_runner.hpp"

#include <algorithm>
#include <cmath>

#include "aecal/core/error.hpp"

namespace aecal::sim_servers::urscript {
namespace {

/// Statements a thread may run without waiting before it counts as an infinite loop.
constexpr int kStatementBudget = 100000;

/// Thrown inside the runner for a runtime error; caught in step().
struct RuntimeError {
  std::string what;
};

bool isBlockingCall(const Expr& e) {
  if (e.kind != Expr::Kind::Call) return false;
  return e.text == "movel" || e.text == "movej" || e.text == "movep" || e.text == "sleep" ||
         e.text == "sync" || e.text == "stopl" || e.text == "stopj";
}

Value numberValue(double x) {
  Value v;
  v.number = x;
  return v;
}

Value boolValue(bool b) {
  Value v;
  v.kind = Value::Kind::Bool;
  v.number = b ? 1.0 : 0.0;
  return v;
}

std::string kindName(Value::Kind k) {
  switch (k) {
    case Value::Kind::Number:
      return "a number";
    case Value::Kind::Bool:
      return "a boolean";
    case Value::Kind::String:
      return "a string";
    case Value::Kind::Pose:
      return "a pose";
    case Value::Kind::List:
      return "a list";
    case Value::Kind::Thread:
      return "a thread";
  }
  return "a value";
}

}  // namespace

void Runner::runtimeError(std::size_t line, const std::string& what) const {
  throw RuntimeError{"URScript runtime error in '" + name_ + "' at line " + std::to_string(line) +
                     ": " + what};
}

void Runner::collect(const Block& b) {
  for (const Stmt& s : b) {
    if (s.kind == Stmt::Kind::Def) functions_[s.name] = &s.body;
    if (s.kind == Stmt::Kind::Thread) thread_bodies_[s.name] = &s.body;
    if (s.kind == Stmt::Kind::Def || s.kind == Stmt::Kind::Thread) collect(s.body);
  }
}

void Runner::start(Program program) {
  stop();
  program_ = std::make_shared<const Program>(std::move(program));
  name_ = program_->name;
  collect(program_->body);
  Thread main;
  main.id = next_thread_id_++;
  main.stack.push_back({&program_->body, 0, false});
  threads_.push_back(std::move(main));
  error_.reset();
}

void Runner::stop() {
  threads_.clear();
  functions_.clear();
  thread_bodies_.clear();
  variables_.clear();
  paused_ = false;
  halt_ = false;
  name_.clear();
}

void Runner::pause() {
  if (!running() || paused_) return;
  paused_ = true;
  for (const Thread& t : threads_) {
    if (t.wait == Thread::Wait::Move && host_.moving()) {
      MoveCommand stop;
      stop.kind = MoveCommand::Kind::Stopl;
      host_.move(stop);
    }
  }
}

void Runner::resume() {
  if (!paused_) return;
  paused_ = false;
  for (Thread& t : threads_) {
    if (t.wait == Thread::Wait::Move && t.move) {
      try {
        host_.move(*t.move);
      } catch (const Error& e) {
        error_ = std::string("resume: ") + e.what();
        stop();
        return;
      }
    }
  }
}

std::optional<double> Runner::nextWakeS() const {
  std::optional<double> wake;
  if (paused_) return wake;
  for (const Thread& t : threads_) {
    if (t.wait == Thread::Wait::Time) wake = std::min(wake.value_or(t.wake_s), t.wake_s);
  }
  return wake;
}

std::optional<std::string> Runner::takeError() {
  auto e = std::move(error_);
  error_.reset();
  return e;
}

void Runner::step() {
  if (!running() || paused_) return;
  try {
    // The threads first, then the main program: a thread that copies RTDE registers into a
    // variable (UR's control-loop example) feeds the main program in the same cycle. Threads
    // the main program starts in this step run in it too (index loops: the deque may grow).
    const auto run = [&](std::size_t i) {
      if (!runThread(threads_[i])) {
        stop();
        return false;
      }
      return running() && !paused_;
    };
    for (std::size_t i = 1; i < threads_.size(); ++i) {
      if (!run(i)) return;
    }
    const std::size_t before_main = threads_.size();
    if (!run(0)) return;
    for (std::size_t i = before_main; i < threads_.size(); ++i) {
      if (!run(i)) return;
    }
  } catch (const RuntimeError& e) {
    error_ = e.what;
    stop();
    return;
  } catch (const Error& e) {  // a Host refusal outside a move (rtde_set_watchdog's variable)
    error_ = "URScript runtime error in '" + name_ + "': " + e.what();
    stop();
    return;
  }
  const bool main_done = !threads_.empty() && threads_.front().done;
  std::erase_if(threads_, [](const Thread& t) { return t.done; });
  if (main_done) stop();  // the program ends with its main thread; its threads end with it
}

bool Runner::runThread(Thread& t) {
  if (t.done) return true;
  const double now = host_.nowS();
  if (t.wait == Thread::Wait::Time && now + 1e-12 < t.wake_s) return true;
  if (t.wait == Thread::Wait::Move && host_.moving()) return true;
  t.wait = Thread::Wait::None;
  t.move.reset();
  for (int budget = 0; budget < kStatementBudget; ++budget) {
    if (t.stack.empty()) {
      t.done = true;
      return true;
    }
    Frame& f = t.stack.back();
    if (f.pc >= f.block->size()) {
      t.stack.pop_back();
      continue;
    }
    const Stmt& s = (*f.block)[f.pc];
    if (!execute(t, s)) return false;
    if (halt_) return false;
    if (t.wait != Thread::Wait::None || t.done) return true;
  }
  const Frame& at = t.stack.back();
  runtimeError(at.pc < at.block->size() ? (*at.block)[at.pc].line : 0,
               "the thread ran " + std::to_string(kStatementBudget) +
                   " statements without waiting (a loop without sync(), sleep or a move): the "
                   "controller stops such a program as an infinite loop");
}

bool Runner::execute(Thread& t, const Stmt& s) {
  Frame& f = t.stack.back();
  switch (s.kind) {
    case Stmt::Kind::Def:
    case Stmt::Kind::Thread:
      ++f.pc;  // declarations, collected at start
      return true;
    case Stmt::Kind::Halt:
      halt_ = true;
      return false;
    case Stmt::Kind::Return:
      while (!t.stack.empty()) {
        const bool fn = t.stack.back().function;
        t.stack.pop_back();
        if (fn) break;
      }
      if (t.stack.empty()) t.done = true;
      return true;
    case Stmt::Kind::Kill: {
      ++f.pc;
      const auto v = variables_.find(s.name);
      if (v == variables_.end() || v->second.kind != Value::Kind::Thread) {
        runtimeError(s.line, "kill " + s.name + ": not a thread started with run");
      }
      for (Thread& other : threads_) {
        if (other.id == static_cast<std::uint64_t>(v->second.number)) other.done = true;
      }
      return true;
    }
    case Stmt::Kind::Assign: {
      Value value = eval(*s.expr);
      ++f.pc;
      if (!s.index) {
        variables_[s.name] = std::move(value);
        return true;
      }
      const auto it = variables_.find(s.name);
      if (it == variables_.end()) runtimeError(s.line, "variable '" + s.name + "' is not set");
      Value& target = it->second;
      if (target.kind != Value::Kind::Pose && target.kind != Value::Kind::List) {
        runtimeError(s.line, s.name + " is " + kindName(target.kind) + ", not a pose or list");
      }
      const double i = number(*s.index, "index");
      if (i < 0 || i >= static_cast<double>(target.v.size()) || i != std::floor(i)) {
        runtimeError(s.line, "index " + std::to_string(i) + " out of range for " + s.name);
      }
      if (value.kind != Value::Kind::Number && value.kind != Value::Kind::Bool) {
        runtimeError(s.line, "an element of " + s.name + " must be a number");
      }
      target.v[static_cast<std::size_t>(i)] = value.number;
      return true;
    }
    case Stmt::Kind::If: {
      ++f.pc;
      for (const auto& [cond, body] : s.branches) {
        if (!cond || number(*cond, "condition") != 0.0) {
          t.stack.push_back({&body, 0, false});
          break;
        }
      }
      return true;
    }
    case Stmt::Kind::While:
      // pc stays on the while: when its body's frame ends, the condition is evaluated again.
      if (number(*s.expr, "condition") != 0.0) {
        t.stack.push_back({&s.body, 0, false});
      } else {
        ++f.pc;
      }
      return true;
    case Stmt::Kind::Expr: {
      const Expr& e = *s.expr;
      ++f.pc;
      if (const auto fn = functions_.find(e.text); fn != functions_.end()) {
        t.stack.push_back({fn->second, 0, true});
        return true;
      }
      if (!isBlockingCall(e)) {
        call(e);
        return true;
      }
      const double now = host_.nowS();
      if (e.text == "sync") {
        const double cycle = host_.cycleS();
        t.wait = Thread::Wait::Time;
        t.wake_s = (std::floor(now / cycle + 1e-9) + 1.0) * cycle;
      } else if (e.text == "sleep") {
        const double d = number(*e.args[0], "sleep time");
        if (!(d >= 0)) runtimeError(e.line, "sleep needs a time >= 0");
        t.wait = Thread::Wait::Time;
        t.wake_s = now + d;
      } else {
        const MoveCommand c = moveCommand(e);
        try {
          host_.move(c);
        } catch (const Error& err) {
          runtimeError(e.line, err.what());
        }
        if (c.kind == MoveCommand::Kind::Movel || c.kind == MoveCommand::Kind::Movej) {
          t.wait = Thread::Wait::Move;
          t.move = c;
        }
      }
      return true;
    }
  }
  return true;
}

double Runner::number(const Expr& e, const char* what) {
  const Value v = eval(e);
  if (v.kind != Value::Kind::Number && v.kind != Value::Kind::Bool) {
    runtimeError(e.line, std::string(what) + " is " + kindName(v.kind) + ", not a number");
  }
  return v.number;
}

MoveCommand Runner::moveCommand(const Expr& e) {
  MoveCommand c;
  if (e.text == "stopl" || e.text == "stopj") {
    c.kind = e.text == "stopl" ? MoveCommand::Kind::Stopl : MoveCommand::Kind::Stopj;
    c.a = number(*e.args[0], "deceleration");
    if (!(c.a > 0)) runtimeError(e.line, e.text + " needs a deceleration > 0");
    return c;
  }
  c.kind = e.text == "movej" ? MoveCommand::Kind::Movej : MoveCommand::Kind::Movel;
  const Value target = eval(*e.args[0]);
  if (target.kind == Value::Kind::Pose) {
    std::copy(target.v.begin(), target.v.end(), c.pose.begin());
  } else if (target.kind == Value::Kind::List && target.v.size() == 6) {
    std::array<double, 6> q{};
    std::copy(target.v.begin(), target.v.end(), q.begin());
    c.pose = host_.poseOfJoints(q);  // a joint target: where the arm's kinematics put the tool
  } else {
    runtimeError(
        e.line, e.text + " needs a pose p[...] or 6 joint positions, not " + kindName(target.kind));
  }
  static const char* kOrder[] = {"a", "v", "t", "r"};
  for (std::size_t i = 1; i < e.args.size(); ++i) {
    const std::string key =
        e.keywords[i].empty() ? kOrder[std::min<std::size_t>(i - 1, 3)] : e.keywords[i];
    const double value = number(*e.args[i], key.c_str());
    if (key == "a") {
      c.a = value;
    } else if (key == "v") {
      c.v = value;
    } else if (key == "t" || key == "r") {
      if (value != 0) {
        runtimeError(e.line, "argument " + key + " of " + e.text +
                                 " is not supported by the simulator (use 0)");
      }
    } else {
      runtimeError(e.line, "unknown argument '" + key + "' of " + e.text);
    }
  }
  if (c.a < 0 || c.v < 0) runtimeError(e.line, "a and v must be > 0");
  return c;
}

Value Runner::call(const Expr& e) {
  const auto arg = [&](std::size_t i, const char* what) { return number(*e.args[i], what); };
  const auto reg = [&](std::size_t i) {
    const double r = arg(i, "register number");
    if (r < 0 || r > 47 || r != std::floor(r)) {
      runtimeError(e.line, e.text + ": register " + std::to_string(r) + " is not in 0..47");
    }
    return static_cast<int>(r);
  };
  const auto pose = [](const std::array<double, 6>& p) {
    Value v;
    v.kind = Value::Kind::Pose;
    v.v.assign(p.begin(), p.end());
    return v;
  };
  const std::string& n = e.text;
  if (functions_.count(n)) runtimeError(e.line, "functions that return values are not supported");
  if (isBlockingCall(e)) runtimeError(e.line, n + " is a statement, not a value");
  if (n.starts_with("read_input_") || n.starts_with("read_output_")) {
    const char kind = n.find("integer") != std::string::npos ? 'i'
                      : n.find("float") != std::string::npos ? 'f'
                                                             : 'b';
    const int r = reg(0);
    const double value =
        n.starts_with("read_input_") ? host_.inputRegister(kind, r) : host_.outputRegister(kind, r);
    return kind == 'b' ? boolValue(value != 0) : numberValue(value);
  }
  if (n.starts_with("write_output_")) {
    const char kind = n.find("integer") != std::string::npos ? 'i'
                      : n.find("float") != std::string::npos ? 'f'
                                                             : 'b';
    const int r = reg(0);
    double value = arg(1, "register value");
    if (kind == 'i') {
      if (value != std::floor(value) || std::abs(value) > 2147483647.0) {
        runtimeError(e.line, n + ": " + std::to_string(value) + " is not a 32-bit integer");
      }
    }
    if (kind == 'b') value = value != 0 ? 1.0 : 0.0;
    host_.setOutputRegister(kind, r, value);
    return numberValue(0);
  }
  if (n == "rtde_set_watchdog") {
    const Value var = eval(*e.args[0]);
    if (var.kind != Value::Kind::String) runtimeError(e.line, "rtde_set_watchdog needs a name");
    const double hz = arg(1, "watchdog frequency");
    std::string action = "PAUSE";
    if (e.args.size() > 2) action = eval(*e.args[2]).text;
    if (action != "IGNORE" && action != "PAUSE" && action != "STOP") {
      runtimeError(e.line, "rtde_set_watchdog action must be \"IGNORE\", \"PAUSE\" or \"STOP\"");
    }
    if (!(hz > 0)) runtimeError(e.line, "rtde_set_watchdog needs a frequency > 0");
    host_.setWatchdog(var.text, hz, action);
    return numberValue(0);
  }
  if (n == "textmsg" || n == "popup") {
    std::string text;
    for (const auto& a : e.args) {
      const Value v = eval(*a);
      text += v.kind == Value::Kind::String ? v.text : std::to_string(v.number);
    }
    host_.textMessage(text);
    return numberValue(0);
  }
  if (n == "get_actual_tcp_pose") return pose(host_.actualTcpPose());
  if (n == "get_target_tcp_pose") return pose(host_.targetTcpPose());
  if (n == "get_actual_joint_positions") {
    Value v = pose(host_.actualQ());
    v.kind = Value::Kind::List;
    return v;
  }
  if (n == "is_steady") return boolValue(!host_.moving());
  if (n == "norm") {
    const Value v = eval(*e.args[0]);
    if (v.kind == Value::Kind::Number) return numberValue(std::abs(v.number));
    double s = 0;
    for (std::size_t i = 0; i < (v.kind == Value::Kind::Pose ? 3 : v.v.size()); ++i) {
      s += v.v[i] * v.v[i];
    }
    return numberValue(std::sqrt(s));
  }
  if (n == "to_num") return numberValue(arg(0, "to_num argument"));
  if (n == "floor") return numberValue(std::floor(arg(0, "floor argument")));
  if (n == "sqrt") {
    const double x = arg(0, "sqrt argument");
    if (x < 0) runtimeError(e.line, "sqrt of a negative number");
    return numberValue(std::sqrt(x));
  }
  runtimeError(e.line, "function '" + n + "' is not in the simulator's URScript subset");
}

Value Runner::eval(const Expr& e) {
  switch (e.kind) {
    case Expr::Kind::Number:
      return numberValue(e.number);
    case Expr::Kind::Bool:
      return boolValue(e.number != 0);
    case Expr::Kind::String: {
      Value v;
      v.kind = Value::Kind::String;
      v.text = e.text;
      return v;
    }
    case Expr::Kind::Var: {
      const auto it = variables_.find(e.text);
      if (it == variables_.end()) runtimeError(e.line, "variable '" + e.text + "' is not set");
      return it->second;
    }
    case Expr::Kind::Pose:
    case Expr::Kind::List: {
      Value v;
      v.kind = e.kind == Expr::Kind::Pose ? Value::Kind::Pose : Value::Kind::List;
      for (const auto& a : e.args) v.v.push_back(number(*a, "an element"));
      return v;
    }
    case Expr::Kind::Index: {
      const Value base = eval(*e.args[0]);
      if (base.kind != Value::Kind::Pose && base.kind != Value::Kind::List) {
        runtimeError(e.line, "cannot index " + kindName(base.kind));
      }
      const double i = number(*e.args[1], "index");
      if (i < 0 || i >= static_cast<double>(base.v.size()) || i != std::floor(i)) {
        runtimeError(e.line, "index " + std::to_string(i) + " out of range");
      }
      return numberValue(base.v[static_cast<std::size_t>(i)]);
    }
    case Expr::Kind::Call:
      return call(e);
    case Expr::Kind::Run: {
      const auto body = thread_bodies_.find(e.text);
      if (body == thread_bodies_.end()) runtimeError(e.line, "no thread named '" + e.text + "'");
      Thread t;
      t.id = next_thread_id_++;
      t.stack.push_back({body->second, 0, false});
      threads_.push_back(std::move(t));
      Value v;
      v.kind = Value::Kind::Thread;
      v.number = static_cast<double>(threads_.back().id);
      return v;
    }
    case Expr::Kind::Unary: {
      const double x = number(*e.args[0], "operand");
      return e.text == "not" ? boolValue(x == 0.0) : numberValue(-x);
    }
    case Expr::Kind::Binary: {
      const std::string& op = e.text;
      if (op == "and" || op == "or") {  // short-circuit, as URScript
        const bool l = number(*e.args[0], "operand") != 0.0;
        if (op == "and" && !l) return boolValue(false);
        if (op == "or" && l) return boolValue(true);
        return boolValue(number(*e.args[1], "operand") != 0.0);
      }
      const Value l = eval(*e.args[0]);
      const Value r = eval(*e.args[1]);
      if (op == "==" || op == "!=") {
        bool eq = false;
        if ((l.kind == Value::Kind::Pose || l.kind == Value::Kind::List) && l.kind == r.kind) {
          eq = l.v == r.v;
        } else if (l.kind == Value::Kind::String && r.kind == Value::Kind::String) {
          eq = l.text == r.text;
        } else if ((l.kind == Value::Kind::Number || l.kind == Value::Kind::Bool) &&
                   (r.kind == Value::Kind::Number || r.kind == Value::Kind::Bool)) {
          eq = l.number == r.number;
        } else {
          runtimeError(e.line, "cannot compare " + kindName(l.kind) + " with " + kindName(r.kind));
        }
        return boolValue(op == "==" ? eq : !eq);
      }
      const bool numbers = (l.kind == Value::Kind::Number || l.kind == Value::Kind::Bool) &&
                           (r.kind == Value::Kind::Number || r.kind == Value::Kind::Bool);
      if (!numbers) {
        runtimeError(e.line, "operator " + op + " needs numbers, not " + kindName(l.kind) +
                                 " and " + kindName(r.kind));
      }
      const double a = l.number, b = r.number;
      if (op == "<") return boolValue(a < b);
      if (op == "<=") return boolValue(a <= b);
      if (op == ">") return boolValue(a > b);
      if (op == ">=") return boolValue(a >= b);
      if (op == "+") return numberValue(a + b);
      if (op == "-") return numberValue(a - b);
      if (op == "*") return numberValue(a * b);
      if ((op == "/" || op == "%") && b == 0.0) runtimeError(e.line, "division by zero");
      if (op == "/") return numberValue(a / b);
      if (op == "%") return numberValue(std::fmod(a, b));
      runtimeError(e.line, "unknown operator " + op);
    }
  }
  runtimeError(e.line, "unknown expression");
}

}  // namespace aecal::sim_servers::urscript
