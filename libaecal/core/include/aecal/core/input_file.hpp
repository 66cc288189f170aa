#pragma once
/// \file
/// How every aecal reader opens a file: the one input policy (docs/cli.md "Input files").
///
/// - An input is a regular file, or a symbolic link to one. A directory, a FIFO (named pipe),
///   a character or block device (/dev/zero, a tty) or a socket is refused before a byte is
///   read, with an error that says what the name really is. The name is checked with stat()
///   first, so a device is never opened, then opened with O_NONBLOCK (a FIFO swapped in
///   between cannot block the open) and checked again with fstat() on the open descriptor.
/// - At most kMaxInputFileBytes (2 GiB) are read: a larger file is refused with its size, and
///   a file that grows past the cap while it is read is refused too.
/// - Standard input is not an input of any command (no command documents `-` as an input).
///
/// Header-only (POSIX only), so that io and collect (the journal) share it without a new
/// library dependency.

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>

#include "aecal/core/error.hpp"

namespace aecal {

/// The largest input aecal reads: 2 GiB, far above any data set (10^6 observations in CSV are
/// about 250 MB) and below what a 32-bit size or a laptop's memory makes awkward.
inline constexpr std::uint64_t kMaxInputFileBytes = std::uint64_t{2} << 30;

namespace detail {

inline std::string fileTypeName(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

/// "'p'" or "'p' (a symbolic link to 't')".
inline std::string inputName(const std::filesystem::path& path) {
  std::string s = "'" + path.string() + "'";
  std::error_code ec;
  if (std::filesystem::is_symlink(path, ec)) {
    const std::filesystem::path to = std::filesystem::read_symlink(path, ec);
    if (!ec) s += " (a symbolic link to '" + to.string() + "')";
  }
  return s;
}

[[noreturn]] inline void refuseInput(const std::filesystem::path& path, std::string_view what,
                                     const std::string& why) {
  throw IoError("cannot read " + std::string(what) + " " + inputName(path) + ": " + why);
}

inline std::string notRegularAdvice(mode_t mode) {
  return "it is " + fileTypeName(mode) +
         ", not a regular file; aecal reads its inputs only from regular files (docs/cli.md "
         "\"Input files\")" +
         (S_ISDIR(mode) ? ": give the path of a file inside it"
                        : ": copy the data to a file first");
}

}  // namespace detail

/// An input opened by the policy above; closes its descriptor.
class InputFile {
 public:
  /// Opens `path` for reading; `what` names it in messages ("data set", "journal").
  /// IoError naming the path, what it really is and what to do.
  InputFile(const std::filesystem::path& path, std::string_view what) : path_(path), what_(what) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) {
      const int err = errno;
      detail::refuseInput(
          path, what, std::string(std::strerror(err)) + (err == ENOENT ? "; check the path" : ""));
    }
    if (!S_ISREG(st.st_mode)) detail::refuseInput(path, what, detail::notRegularAdvice(st.st_mode));
    fd_ = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
    if (fd_ < 0) {
      const int err = errno;
      detail::refuseInput(path, what, std::strerror(err));
    }
    if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
      const mode_t mode = st.st_mode;
      ::close(fd_);
      fd_ = -1;
      detail::refuseInput(path, what, detail::notRegularAdvice(mode));
    }
    size_ = static_cast<std::uint64_t>(st.st_size);
    checkSize(size_);
  }
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;
  ~InputFile() {
    if (fd_ >= 0) ::close(fd_);
  }

  /// The size fstat() gave when the file was opened.
  std::uint64_t size() const { return size_; }

  /// Reads up to `n` bytes into `buf`; 0 at the end. Refuses a file grown past the cap.
  std::size_t read(char* buf, std::size_t n) {
    while (true) {
      const ssize_t got = ::read(fd_, buf, n);
      if (got < 0 && errno == EINTR) continue;
      if (got < 0) {
        const int err = errno;
        detail::refuseInput(path_, what_, std::strerror(err));
      }
      done_ += static_cast<std::uint64_t>(got);
      checkSize(done_);
      return static_cast<std::size_t>(got);
    }
  }

  /// The whole file.
  std::string readAll() {
    std::string text;
    text.reserve(static_cast<std::size_t>(size_));
    char chunk[1 << 16];
    while (const std::size_t n = read(chunk, sizeof chunk)) text.append(chunk, n);
    return text;
  }

 private:
  void checkSize(std::uint64_t bytes) const {
    if (bytes > kMaxInputFileBytes) {
      detail::refuseInput(path_, what_,
                          "it holds more than " + std::to_string(kMaxInputFileBytes) +
                              " bytes (2 GiB), the most aecal reads from one input "
                              "(docs/cli.md \"Input files\"); split the data set");
    }
  }
  std::filesystem::path path_;
  std::string what_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
  std::uint64_t done_ = 0;
};

/// The whole of the input `path` by the policy above.
inline std::string readInputFile(const std::filesystem::path& path, std::string_view what) {
  return InputFile(path, what).readAll();
}

}  // namespace aecal
