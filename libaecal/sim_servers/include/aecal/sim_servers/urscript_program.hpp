#pragma once
/// \file
/// The URScript the simulated controller parses: a syntax tree for the part of the language a
/// control loop over RTDE registers needs, and its parser. The supported statements, functions
/// and operators are listed in docs/hardware.md ("URScript the simulator runs"); anything else
/// is a ParseError naming the line and column, as the controller's compiler refuses a program
/// before it runs. urscript_runner.hpp executes the tree.
///
/// Statements: one `def name(): ... end` program (or bare statement lines), nested zero-argument
/// `def`s and `thread name(): ... end`, `[global|local] x = expr`, `x[i] = expr`,
/// `if / elif / else / end`, `while ...: ... end`, `t = run name()`, `kill t`, `return`, `halt`,
/// function calls. Expressions: numbers, True / False, "strings", p[...] poses, [...] lists,
/// variables, x[i], calls with positional and keyword (a=, v=) arguments, unary - and not,
/// * / %, + -, comparisons, and, or, parentheses.

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace aecal::sim_servers::urscript {

struct Expr;
using ExprPtr = std::shared_ptr<const Expr>;

struct Expr {
  enum class Kind { Number, Bool, String, Var, Pose, List, Index, Call, Unary, Binary, Run };
  Kind kind = Kind::Number;
  double number = 0.0;  ///< Number; Bool (0 / 1)
  /// Var / Call / Run: the name; String: the text; Unary / Binary: the operator ("-", "not",
  /// "+", "==", "and", ...).
  std::string text;
  /// Pose / List: the elements; Index: {base, index}; Call: the arguments; Unary: {operand};
  /// Binary: {lhs, rhs}.
  std::vector<ExprPtr> args;
  /// Call: per argument its keyword ("" = positional).
  std::vector<std::string> keywords;
  std::size_t line = 0, column = 0;  ///< 1-based position in the program text
};

struct Stmt;
using Block = std::vector<Stmt>;

struct Stmt {
  enum class Kind { Expr, Assign, If, While, Def, Thread, Kill, Return, Halt };
  Kind kind = Kind::Expr;
  /// Assign: the variable; Def / Thread: the name; Kill: the thread variable.
  std::string name;
  ExprPtr index;  ///< Assign to x[index] (null: the whole variable)
  ExprPtr expr;   ///< Expr: the call; Assign: the value; While: the condition
  /// If: one (condition, body) per if / elif; a null condition is the else branch.
  std::vector<std::pair<ExprPtr, Block>> branches;
  Block body;  ///< While / Def / Thread
  std::size_t line = 0;
};

struct Program {
  std::string name;  ///< the def's name; "<unnamed>" for bare statement lines
  Block body;
};

/// Parse a program text. Throws aecal::ParseError (file "URScript", 1-based line and column)
/// for a syntax error, a statement or function outside the simulator's subset, or a call with
/// the wrong number of arguments.
Program parseProgram(std::string_view text);

/// Built-in functions the runner knows, with their positional-argument range.
struct BuiltinInfo {
  std::string_view name;
  std::size_t min_args, max_args;
};
/// The built-in named `name`, or nullptr.
const BuiltinInfo* findBuiltin(std::string_view name);

}  // namespace aecal::sim_servers::urscript
