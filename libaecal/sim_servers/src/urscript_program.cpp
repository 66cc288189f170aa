// GCC 12 reports a false -Wrestrict inside std::string concatenation (GCC bug 105329) when
// aecal::ParseError's message formatting is inlined here; the pragma must precede <string>.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wrestrict"
#endif
#include "aecal/sim_servers/urscript_program.hpp"

#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <optional>

#include "aecal/core/error.hpp"

namespace aecal::sim_servers::urscript {
namespace {

/// Out of line, so the message formatting is compiled once.
[[noreturn]] [[gnu::noinline]] void fail(std::size_t line, std::size_t column,
                                         const std::string& what) {
  throw ParseError("URScript", line, column, what);
}

constexpr std::array<BuiltinInfo, 27> kBuiltins{{
    {"movel", 1, 5},
    {"movej", 1, 5},
    {"movep", 1, 4},
    {"stopl", 1, 2},
    {"stopj", 1, 1},
    {"sleep", 1, 1},
    {"sync", 0, 0},
    {"textmsg", 1, 2},
    {"popup", 1, 4},
    {"read_input_integer_register", 1, 1},
    {"read_input_float_register", 1, 1},
    {"read_input_boolean_register", 1, 1},
    {"read_output_integer_register", 1, 1},
    {"read_output_float_register", 1, 1},
    {"read_output_boolean_register", 1, 1},
    {"write_output_integer_register", 2, 2},
    {"write_output_float_register", 2, 2},
    {"write_output_boolean_register", 2, 2},
    {"rtde_set_watchdog", 2, 3},
    {"get_actual_tcp_pose", 0, 0},
    {"get_target_tcp_pose", 0, 0},
    {"get_actual_joint_positions", 0, 0},
    {"is_steady", 0, 0},
    {"norm", 1, 1},
    {"to_num", 1, 1},
    {"floor", 1, 1},
    {"sqrt", 1, 1},
}};

struct Token {
  enum class Kind { Number, Ident, String, Op, End };
  Kind kind = Kind::End;
  std::string text;
  double number = 0.0;
  std::size_t column = 1;
};

std::vector<Token> tokenize(std::string_view s, std::size_t line) {
  std::vector<Token> out;
  std::size_t i = 0;
  while (i < s.size()) {
    const char c = s[i];
    if (c == ' ' || c == '\t' || c == '\r') {
      ++i;
      continue;
    }
    if (c == '#') break;
    Token t;
    t.column = i + 1;
    if (std::isdigit(static_cast<unsigned char>(c)) ||
        (c == '.' && i + 1 < s.size() && std::isdigit(static_cast<unsigned char>(s[i + 1])))) {
      std::size_t j = i;
      while (j < s.size() &&
             (std::isdigit(static_cast<unsigned char>(s[j])) || s[j] == '.' || s[j] == 'e' ||
              s[j] == 'E' ||
              ((s[j] == '-' || s[j] == '+') && j > i && (s[j - 1] == 'e' || s[j - 1] == 'E')))) {
        ++j;
      }
      const auto r = std::from_chars(s.data() + i, s.data() + j, t.number);
      if (r.ec != std::errc() || r.ptr != s.data() + j || !std::isfinite(t.number)) {
        fail(line, i + 1, "expected a number");
      }
      t.kind = Token::Kind::Number;
      i = j;
    } else if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      std::size_t j = i;
      while (j < s.size() && (std::isalnum(static_cast<unsigned char>(s[j])) || s[j] == '_')) ++j;
      t.kind = Token::Kind::Ident;
      t.text = std::string(s.substr(i, j - i));
      i = j;
    } else if (c == '"' || c == '\'') {
      const std::size_t j = s.find(c, i + 1);
      if (j == std::string_view::npos) fail(line, i + 1, "string without its closing quote");
      t.kind = Token::Kind::String;
      t.text = std::string(s.substr(i + 1, j - i - 1));
      i = j + 1;
    } else {
      static constexpr std::array<std::string_view, 6> kTwo{"==", "!=", "<=", ">=", "+=", "-="};
      t.kind = Token::Kind::Op;
      for (const auto two : kTwo) {
        if (s.substr(i, 2) == two) t.text = std::string(two);
      }
      if (t.text.empty()) {
        if (std::string_view("()[],=:+-*/%<>").find(c) == std::string_view::npos) {
          fail(line, i + 1, std::string("unexpected character '") + c + "'");
        }
        t.text = std::string(1, c);
      }
      i += t.text.size();
    }
    out.push_back(std::move(t));
  }
  Token end;
  end.column = s.size() + 1;
  out.push_back(end);
  return out;
}

/// Recursive descent over the tokens of one line.
class LineParser {
 public:
  LineParser(std::vector<Token> tokens, std::size_t line) : t_(std::move(tokens)), line_(line) {}

  const Token& peek(std::size_t ahead = 0) const {
    return t_[std::min(pos_ + ahead, t_.size() - 1)];
  }
  bool isOp(std::string_view op, std::size_t ahead = 0) const {
    return peek(ahead).kind == Token::Kind::Op && peek(ahead).text == op;
  }
  bool isWord(std::string_view w, std::size_t ahead = 0) const {
    return peek(ahead).kind == Token::Kind::Ident && peek(ahead).text == w;
  }
  bool atEnd() const { return peek().kind == Token::Kind::End; }
  Token next() { return t_[std::min(pos_++, t_.size() - 1)]; }
  [[noreturn]] void failHere(const std::string& what) const { fail(line_, peek().column, what); }
  void expectOp(std::string_view op) {
    if (!isOp(op)) failHere("expected '" + std::string(op) + "'");
    ++pos_;
  }
  std::string identifier(const char* what) {
    if (peek().kind != Token::Kind::Ident) failHere(std::string("expected ") + what);
    return next().text;
  }
  void expectEnd() {
    if (!atEnd()) failHere("unexpected text after the statement");
  }

  ExprPtr expression() { return orExpr(); }

 private:
  std::shared_ptr<Expr> node(Expr::Kind k, const Token& at) const {
    auto e = std::make_shared<Expr>();
    e->kind = k;
    e->line = line_;
    e->column = at.column;
    return e;
  }
  ExprPtr binary(ExprPtr l, const Token& op, ExprPtr r) const {
    auto e = node(Expr::Kind::Binary, op);
    e->text = op.text;
    e->args = {std::move(l), std::move(r)};
    return e;
  }
  ExprPtr orExpr() {
    ExprPtr l = andExpr();
    while (isWord("or")) {
      const Token op = next();
      l = binary(l, op, andExpr());
    }
    return l;
  }
  ExprPtr andExpr() {
    ExprPtr l = notExpr();
    while (isWord("and")) {
      const Token op = next();
      l = binary(l, op, notExpr());
    }
    return l;
  }
  ExprPtr notExpr() {
    if (isWord("not")) {
      const Token op = next();
      auto e = node(Expr::Kind::Unary, op);
      e->text = "not";
      e->args = {notExpr()};
      return e;
    }
    return comparison();
  }
  ExprPtr comparison() {
    ExprPtr l = additive();
    while (isOp("==") || isOp("!=") || isOp("<") || isOp("<=") || isOp(">") || isOp(">=")) {
      const Token op = next();
      l = binary(l, op, additive());
    }
    return l;
  }
  ExprPtr additive() {
    ExprPtr l = multiplicative();
    while (isOp("+") || isOp("-")) {
      const Token op = next();
      l = binary(l, op, multiplicative());
    }
    return l;
  }
  ExprPtr multiplicative() {
    ExprPtr l = unary();
    while (isOp("*") || isOp("/") || isOp("%")) {
      const Token op = next();
      l = binary(l, op, unary());
    }
    return l;
  }
  ExprPtr unary() {
    if (isOp("-") || isOp("+")) {
      const Token op = next();
      ExprPtr operand = unary();
      if (op.text == "+") return operand;
      if (operand->kind == Expr::Kind::Number) {  // fold -1 into a literal
        auto e = std::make_shared<Expr>(*operand);
        e->number = -e->number;
        e->column = op.column;
        return e;
      }
      auto e = node(Expr::Kind::Unary, op);
      e->text = "-";
      e->args = {operand};
      return e;
    }
    return postfix();
  }
  ExprPtr postfix() {
    ExprPtr e = primary();
    while (isOp("[")) {
      const Token at = next();
      auto ix = node(Expr::Kind::Index, at);
      ix->args = {e, expression()};
      expectOp("]");
      e = ix;
    }
    return e;
  }
  std::vector<ExprPtr> elements(std::string_view close) {
    std::vector<ExprPtr> v;
    if (isOp(close)) {
      ++pos_;
      return v;
    }
    for (;;) {
      v.push_back(expression());
      if (isOp(close)) {
        ++pos_;
        return v;
      }
      expectOp(",");
    }
  }
  ExprPtr call(const Token& name) {
    auto e = node(Expr::Kind::Call, name);
    e->text = name.text;
    expectOp("(");
    if (isOp(")")) {
      ++pos_;
    } else {
      for (;;) {
        std::string keyword;
        if (peek().kind == Token::Kind::Ident && isOp("=", 1)) {
          keyword = next().text;
          ++pos_;
        } else if (!e->keywords.empty() && !e->keywords.back().empty()) {
          failHere("positional argument after a keyword argument");
        }
        e->args.push_back(expression());
        e->keywords.push_back(keyword);
        if (isOp(")")) {
          ++pos_;
          break;
        }
        expectOp(",");
      }
    }
    return e;
  }
  ExprPtr primary() {
    const Token t = peek();
    switch (t.kind) {
      case Token::Kind::Number: {
        ++pos_;
        auto e = node(Expr::Kind::Number, t);
        e->number = t.number;
        return e;
      }
      case Token::Kind::String: {
        ++pos_;
        auto e = node(Expr::Kind::String, t);
        e->text = t.text;
        return e;
      }
      case Token::Kind::Ident: {
        ++pos_;
        if (t.text == "True" || t.text == "False") {
          auto e = node(Expr::Kind::Bool, t);
          e->number = t.text == "True" ? 1.0 : 0.0;
          return e;
        }
        if (t.text == "p" && isOp("[")) {
          ++pos_;
          auto e = node(Expr::Kind::Pose, t);
          e->args = elements("]");
          if (e->args.size() != 6) {
            fail(line_, t.column,
                 "a pose p[x, y, z, rx, ry, rz] has 6 elements, this one " +
                     std::to_string(e->args.size()));
          }
          return e;
        }
        if (t.text == "run") {
          const Token name = next();
          if (name.kind != Token::Kind::Ident) failHere("expected a thread name after 'run'");
          auto e = node(Expr::Kind::Run, name);
          e->text = name.text;
          expectOp("(");
          expectOp(")");
          return e;
        }
        if (isOp("(")) return call(t);
        auto e = node(Expr::Kind::Var, t);
        e->text = t.text;
        return e;
      }
      case Token::Kind::Op:
        if (t.text == "(") {
          ++pos_;
          ExprPtr e = expression();
          expectOp(")");
          return e;
        }
        if (t.text == "[") {
          ++pos_;
          auto e = node(Expr::Kind::List, t);
          e->args = elements("]");
          return e;
        }
        break;
      case Token::Kind::End:
        break;
    }
    failHere("expected an expression");
  }

  std::vector<Token> t_;
  std::size_t line_;
  std::size_t pos_ = 0;
};

/// Calls to unknown functions and wrong argument counts are compile errors, as on a controller.
void checkCalls(const Expr& e, const std::vector<std::string>& user_functions) {
  for (const auto& a : e.args) checkCalls(*a, user_functions);
  if (e.kind != Expr::Kind::Call) return;
  if (const BuiltinInfo* b = findBuiltin(e.text)) {
    if (e.args.size() < b->min_args || e.args.size() > b->max_args) {
      fail(e.line, e.column,
           e.text + " takes " + std::to_string(b->min_args) +
               (b->max_args != b->min_args ? " to " + std::to_string(b->max_args) : "") +
               " arguments, not " + std::to_string(e.args.size()));
    }
    return;
  }
  for (const auto& f : user_functions) {
    if (f == e.text) {
      if (!e.args.empty()) fail(e.line, e.column, "'" + e.text + "' takes no arguments");
      return;
    }
  }
  fail(e.line, e.column,
       "function '" + e.text +
           "' is not in the simulator's URScript subset (docs/hardware.md lists what it runs)");
}

struct Line {
  std::string_view text;
  std::size_t number;
};

class BlockParser {
 public:
  explicit BlockParser(std::vector<Line> lines) : lines_(std::move(lines)) {}

  /// Statements up to a line starting with one of `closers` (returned in `closer`), or to the
  /// end of the text when `closers` is empty.
  Block block(std::initializer_list<std::string_view> closers, std::string* closer,
              std::size_t opened_at) {
    Block out;
    while (i_ < lines_.size()) {
      const Line& l = lines_[i_];
      LineParser p(tokenize(l.text, l.number), l.number);
      for (const auto c : closers) {
        if (p.isWord(c)) {
          *closer = std::string(c);
          return out;
        }
      }
      ++i_;
      out.push_back(statement(p, l.number));
    }
    if (opened_at > 0) fail(opened_at, 1, "the block starting here has no 'end'");  // 0: top level
    return out;
  }

  std::vector<std::string> functions;  ///< user-defined function names
  /// Line number of the line the parser stands on.
  std::size_t lineNumber() const { return i_ < lines_.size() ? lines_[i_].number : 0; }

 private:
  Block body(std::size_t opened_at) {
    std::string closer;
    Block b = block({"end"}, &closer, opened_at);
    endLine();
    return b;
  }
  void endLine() {
    LineParser p(tokenize(lines_[i_].text, lines_[i_].number), lines_[i_].number);
    p.next();
    p.expectEnd();
    ++i_;
  }

  Stmt statement(LineParser& p, std::size_t line) {
    Stmt s;
    s.line = line;
    if (p.isWord("def") || p.isWord("thread")) {
      const bool thread = p.isWord("thread");
      p.next();
      s.kind = thread ? Stmt::Kind::Thread : Stmt::Kind::Def;
      s.name = p.identifier(thread ? "a thread name" : "a function name");
      p.expectOp("(");
      if (!p.isOp(")")) p.failHere("the simulator runs functions without parameters only");
      p.expectOp(")");
      p.expectOp(":");
      p.expectEnd();
      if (!thread) functions.push_back(s.name);
      s.body = body(line);
      return s;
    }
    if (p.isWord("if")) {
      p.next();
      ExprPtr cond = p.expression();
      p.expectOp(":");
      p.expectEnd();
      for (;;) {
        std::string closer;
        Block b = block({"elif", "else", "end"}, &closer, line);
        s.branches.emplace_back(cond, std::move(b));
        LineParser q(tokenize(lines_[i_].text, lines_[i_].number), lines_[i_].number);
        q.next();
        ++i_;
        if (closer == "end") {
          q.expectEnd();
          break;
        }
        if (closer == "else") {
          q.expectOp(":");
          q.expectEnd();
          s.branches.emplace_back(nullptr, body(line));
          break;
        }
        cond = q.expression();
        q.expectOp(":");
        q.expectEnd();
      }
      s.kind = Stmt::Kind::If;
      return s;
    }
    if (p.isWord("while")) {
      p.next();
      s.kind = Stmt::Kind::While;
      s.expr = p.expression();
      p.expectOp(":");
      p.expectEnd();
      s.body = body(line);
      return s;
    }
    if (p.isWord("kill")) {
      p.next();
      s.kind = Stmt::Kind::Kill;
      s.name = p.identifier("a thread variable");
      p.expectEnd();
      return s;
    }
    if (p.isWord("return") || p.isWord("halt")) {
      s.kind = p.isWord("halt") ? Stmt::Kind::Halt : Stmt::Kind::Return;
      p.next();
      p.expectEnd();
      return s;
    }
    if (p.isWord("global") || p.isWord("local")) p.next();
    if (p.peek().kind == Token::Kind::Ident && !p.isOp("(", 1)) {
      s.kind = Stmt::Kind::Assign;
      s.name = p.identifier("a variable");
      if (p.isOp("[")) {
        p.next();
        s.index = p.expression();
        p.expectOp("]");
      }
      if (p.isOp("+=") || p.isOp("-=")) {
        const std::string op = p.next().text.substr(0, 1);
        auto var = std::make_shared<Expr>();
        var->kind = Expr::Kind::Var;
        var->text = s.name;
        var->line = line;
        if (s.index) {
          auto ix = std::make_shared<Expr>();
          ix->kind = Expr::Kind::Index;
          ix->args = {var, s.index};
          ix->line = line;
          var = ix;
        }
        auto sum = std::make_shared<Expr>();
        sum->kind = Expr::Kind::Binary;
        sum->text = op;
        sum->line = line;
        sum->args = {var, p.expression()};
        s.expr = sum;
      } else {
        p.expectOp("=");
        s.expr = p.expression();
      }
      p.expectEnd();
      return s;
    }
    if (p.peek().kind != Token::Kind::Ident) p.failHere("expected a statement");
    s.kind = Stmt::Kind::Expr;
    s.expr = p.expression();
    if (s.expr->kind != Expr::Kind::Call) p.failHere("expected a statement");
    p.expectEnd();
    return s;
  }

  std::vector<Line> lines_;
  std::size_t i_ = 0;
};

void checkBlock(const Block& b, const std::vector<std::string>& fns) {
  for (const Stmt& s : b) {
    if (s.expr) checkCalls(*s.expr, fns);
    if (s.index) checkCalls(*s.index, fns);
    for (const auto& [cond, body] : s.branches) {
      if (cond) checkCalls(*cond, fns);
      checkBlock(body, fns);
    }
    checkBlock(s.body, fns);
  }
}

}  // namespace

const BuiltinInfo* findBuiltin(std::string_view name) {
  for (const auto& b : kBuiltins) {
    if (b.name == name) return &b;
  }
  return nullptr;
}

Program parseProgram(std::string_view text) {
  std::vector<Line> lines;
  std::size_t number = 0;
  for (std::size_t start = 0; start <= text.size();) {
    std::size_t nl = text.find('\n', start);
    if (nl == std::string_view::npos) nl = text.size();
    ++number;
    const std::string_view raw = text.substr(start, nl - start);
    start = nl + 1;
    bool blank = true;
    for (const char c : raw) {
      if (c == '#') break;
      if (!std::isspace(static_cast<unsigned char>(c))) {
        blank = false;
        break;
      }
    }
    if (!blank) lines.push_back({raw, number});
  }
  BlockParser bp(lines);
  std::string closer;
  Block top = bp.block({"end"}, &closer, 0);
  if (!closer.empty()) fail(bp.lineNumber(), 1, "'end' without 'def'");
  checkBlock(top, bp.functions);
  Program p;
  p.name = "<unnamed>";
  const bool one_def = top.size() == 1 && top[0].kind == Stmt::Kind::Def;
  if (one_def) {
    p.name = top[0].name;
    p.body = top[0].body;
  } else {
    for (const Stmt& s : top) {
      if (s.kind == Stmt::Kind::Def && top.size() > 1) {
        fail(s.line, 1,
             "a program is one def ... end or bare statements; this text has a def among "
             "other statements");
      }
    }
    p.body = std::move(top);
  }
  return p;
}

}  // namespace aecal::sim_servers::urscript
