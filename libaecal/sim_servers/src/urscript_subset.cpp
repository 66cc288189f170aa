// GCC 12 reports a false -Wrestrict inside std::string concatenation (GCC bug 105329) when
// aecal::ParseError's message formatting is inlined here; the pragma must precede <string>.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wrestrict"
#endif
#include "aecal/sim_servers/urscript_subset.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <optional>

#include "aecal/core/error.hpp"

namespace aecal::sim_servers {
namespace {

/// Out of line, so the message formatting is compiled once.
[[noreturn]] [[gnu::noinline]] void throwParse(std::size_t line, std::size_t column,
                                               const std::string& what) {
  throw ParseError("URScript", line, column, what);
}

/// Cursor over one statement line.
class Line {
 public:
  Line(std::string_view text, std::size_t line_no) : s_(text), line_(line_no) {}

  [[noreturn]] void fail(const std::string& what) const { throwParse(line_, pos_ + 1, what); }
  void skipSpace() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t' || s_[pos_] == '\r')) ++pos_;
  }
  bool atEnd() {
    skipSpace();
    return pos_ >= s_.size();
  }
  bool accept(char c) {
    skipSpace();
    if (pos_ < s_.size() && s_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }
  void expect(char c) {
    if (!accept(c)) fail(std::string("expected '") + c + "'");
  }
  std::string identifier() {
    skipSpace();
    const std::size_t start = pos_;
    if (pos_ >= s_.size() ||
        !(std::isalpha(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_')) {
      return {};
    }
    while (pos_ < s_.size() &&
           (std::isalnum(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_')) {
      ++pos_;
    }
    return std::string(s_.substr(start, pos_ - start));
  }
  double number() {
    skipSpace();
    std::size_t start = pos_;
    if (pos_ < s_.size() && (s_[pos_] == '-' || s_[pos_] == '+')) ++pos_;
    while (pos_ < s_.size() && (std::isdigit(static_cast<unsigned char>(s_[pos_])) ||
                                s_[pos_] == '.' || s_[pos_] == 'e' || s_[pos_] == 'E' ||
                                ((s_[pos_] == '-' || s_[pos_] == '+') && pos_ > start &&
                                 (s_[pos_ - 1] == 'e' || s_[pos_ - 1] == 'E')))) {
      ++pos_;
    }
    std::string_view tok = s_.substr(start, pos_ - start);
    if (!tok.empty() && tok[0] == '+') tok.remove_prefix(1);
    double v = 0;
    const auto res = std::from_chars(tok.data(), tok.data() + tok.size(), v);
    if (tok.empty() || res.ec != std::errc() || res.ptr != tok.data() + tok.size() ||
        !std::isfinite(v)) {
      pos_ = start;
      fail("expected a number");
    }
    return v;
  }
  std::array<double, 6> pose() {
    skipSpace();
    if (!(accept('p'))) fail("expected a pose p[x, y, z, rx, ry, rz]");
    expect('[');
    std::array<double, 6> p{};
    for (std::size_t i = 0; i < 6; ++i) {
      if (i > 0) expect(',');
      p[i] = number();
    }
    expect(']');
    return p;
  }
  std::size_t pos() const { return pos_; }

 private:
  std::string_view s_;
  std::size_t line_;
  std::size_t pos_ = 0;
};

/// movel/movej arguments after the pose: positional a, v, t, r or keywords a=, v=, t=, r=.
void moveArgs(Line& l, ScriptCommand& c) {
  int positional = 0;
  while (l.accept(',')) {
    l.skipSpace();
    const std::size_t save = l.pos();
    std::string key = l.identifier();
    double value = 0;
    if (!key.empty() && l.accept('=')) {
      value = l.number();
    } else {
      if (!key.empty()) l.fail("unexpected '" + key + "'");
      (void)save;
      value = l.number();
      static const char* kOrder[] = {"a", "v", "t", "r"};
      if (positional >= 4) l.fail("too many arguments");
      key = kOrder[positional++];
    }
    if (key == "a") {
      c.a = value;
    } else if (key == "v") {
      c.v = value;
    } else if (key == "t" || key == "r") {
      if (value != 0) l.fail("argument " + key + " is not supported by the simulator (use 0)");
    } else {
      l.fail("unknown argument '" + key + "'");
    }
  }
  if ((c.a != 0 && !(c.a > 0)) || (c.v != 0 && !(c.v > 0)) || c.a < 0 || c.v < 0) {
    l.fail("a and v must be > 0");
  }
}

std::optional<ScriptCommand> statement(std::string_view text, std::size_t line_no) {
  Line l(text, line_no);
  if (l.atEnd()) return std::nullopt;
  const std::string name = l.identifier();
  if (name.empty()) l.fail("expected a statement");
  ScriptCommand c;
  if (name == "movel" || name == "movej") {
    c.kind = name == "movel" ? ScriptCommand::Kind::Movel : ScriptCommand::Kind::Movej;
    l.expect('(');
    c.pose = l.pose();
    moveArgs(l, c);
    l.expect(')');
  } else if (name == "stopl" || name == "stopj") {
    c.kind = name == "stopl" ? ScriptCommand::Kind::Stopl : ScriptCommand::Kind::Stopj;
    l.expect('(');
    c.a = l.number();
    if (!(c.a > 0)) l.fail(name + " needs a deceleration > 0");
    l.expect(')');
  } else if (name == "sleep") {
    c.kind = ScriptCommand::Kind::Sleep;
    l.expect('(');
    c.t = l.number();
    if (!(c.t >= 0)) l.fail("sleep needs a duration >= 0");
    l.expect(')');
  } else if (name == "textmsg") {
    return std::nullopt;  // logging only
  } else {
    l.fail("statement '" + name +
           "' is not in the simulator's URScript subset (movel, movej, stopl, stopj, sleep)");
  }
  if (!l.atEnd()) l.fail("unexpected text after the statement");
  return c;
}

std::string_view stripComment(std::string_view line) {
  const std::size_t hash = line.find('#');
  bool in_string = false;
  for (std::size_t i = 0; i < line.size() && hash != std::string_view::npos; ++i) {
    if (line[i] == '"') in_string = !in_string;
    if (line[i] == '#' && !in_string) return line.substr(0, i);
  }
  return line;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

}  // namespace

std::vector<ScriptCommand> parseUrScript(std::string_view text) {
  std::vector<ScriptCommand> out;
  bool in_def = false, had_def = false;
  std::size_t def_line = 0;
  std::size_t line_no = 0;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t nl = text.find('\n', start);
    if (nl == std::string_view::npos) nl = text.size();
    ++line_no;
    const std::string_view raw = text.substr(start, nl - start);
    start = nl + 1;
    const std::string_view line = trim(stripComment(raw));
    if (line.empty()) continue;
    if (line.starts_with("def ")) {
      if (in_def || had_def) {
        throwParse(line_no, 1, "only one def ... end program is supported");
      }
      if (!line.ends_with("():")) {
        throwParse(line_no, 1, "expected 'def name():'");
      }
      in_def = had_def = true;
      def_line = line_no;
      continue;
    }
    if (line == "end") {
      if (!in_def) throwParse(line_no, 1, "'end' without 'def'");
      in_def = false;
      continue;
    }
    if (had_def && !in_def) {
      throwParse(line_no, 1, "statement after the program's 'end'");
    }
    if (auto c = statement(line, line_no)) out.push_back(*c);
  }
  if (in_def) throwParse(def_line, 1, "program starting here has no 'end'");
  return out;
}

}  // namespace aecal::sim_servers
