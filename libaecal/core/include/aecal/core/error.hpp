#pragma once
/// \file
/// The aecal::Error family. Every fault a user can meet is one of these, with a message that
/// says what happened and what to do ("AE board sent no line for 2.0 s on /dev/ttyUSB0").
/// A solver never throws for "did not converge": it says so in its Summary.

#include <cstddef>
#include <stdexcept>
#include <string>

namespace aecal {

/// Base of every exception libaecal throws.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A broken precondition: the message names the argument and the offending value.
class InvalidArgument : public Error {
 public:
  using Error::Error;
};

/// A device or file fault (open, read, write, parse, connection).
class IoError : public Error {
 public:
  using Error::Error;
};

/// A device did not answer within its deadline.
class TimeoutError : public IoError {
 public:
  using IoError::IoError;
};

/// A connection to a device was lost or refused.
class ConnectionError : public IoError {
 public:
  using IoError::IoError;
};

/// A calibration the quality gate calls not usable was asked to be used (exported) without
/// being forced (aecal/core/gate.hpp); the CLI leaves with exit 5.
class NotUsableError : public Error {
 public:
  using Error::Error;
};

/// The robot stopped on its own (protective stop, emergency stop, workspace refusal).
class RobotStopError : public Error {
 public:
  using Error::Error;
};

/// Malformed file content. Carries the location; line and column are 1-based, 0 = unknown.
class ParseError : public IoError {
 public:
  ParseError(std::string file, std::size_t line, std::size_t column, const std::string& what)
      : IoError(format(file, line, column, what)),
        file_(std::move(file)),
        line_(line),
        column_(column) {}

  const std::string& file() const noexcept { return file_; }
  std::size_t line() const noexcept { return line_; }
  std::size_t column() const noexcept { return column_; }

 private:
  static std::string format(const std::string& file, std::size_t line, std::size_t column,
                            const std::string& what) {
    // Built with append, not operator+ on temporaries: GCC 12 reports a false -Wrestrict for
    // the latter once inlined at -O2 (GCC bug 105329).
    std::string where = file;
    if (line > 0) where.append(":").append(std::to_string(line));
    if (column > 0) where.append(":").append(std::to_string(column));
    where.append(": ").append(what);
    return where;
  }
  std::string file_;
  std::size_t line_;
  std::size_t column_;
};

}  // namespace aecal
