// The output policy of every aecal writer and the output-is-not-input check (aecal/io/output.hpp,
// docs/cli.md "Output files").
#include "aecal/io/output.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <optional>
#include <system_error>
#include <utility>

#include <fmt/format.h>

#include "aecal/core/error.hpp"

namespace aecal::io {
namespace fs = std::filesystem;

namespace {

std::string errnoText(int err) { return std::strerror(err); }

/// The open descriptor a name means: /dev/stdout, /dev/stderr, /dev/fd/N, /proc/self/fd/N.
/// Written through the descriptor the process already holds, so `-o /dev/stdout` appends to
/// what the shell redirected stdout to instead of replacing it or rewinding it.
std::optional<int> descriptorName(const fs::path& path) {
  const std::string s = path.lexically_normal().string();
  if (s == "/dev/stdout") return STDOUT_FILENO;
  if (s == "/dev/stderr") return STDERR_FILENO;
  for (const std::string_view prefix : {"/dev/fd/", "/proc/self/fd/"}) {
    if (s.size() > prefix.size() && s.compare(0, prefix.size(), prefix) == 0) {
      const std::string digits = s.substr(prefix.size());
      if (digits.find_first_not_of("0123456789") == std::string::npos && digits.size() < 9)
        return std::stoi(digits);
    }
  }
  return std::nullopt;
}

/// What writing to a name means.
struct Target {
  enum Kind { Stdout, Descriptor, Special, Regular } kind = Regular;
  int fd = -1;                 ///< Stdout / Descriptor
  fs::path file;               ///< Special: the name; Regular: the file to replace or create
  std::optional<mode_t> mode;  ///< Regular: the mode of the file being replaced
};

[[noreturn]] void refuse(const fs::path& path, const std::string& why) {
  throw IoError(fmt::format("cannot write '{}': {}", path.string(), why));
}

Target classify(const fs::path& path) {
  Target t;
  if (isStandardOutput(path)) {
    t.kind = Target::Stdout;
    t.fd = STDOUT_FILENO;
    return t;
  }
  if (const std::optional<int> fd = descriptorName(path)) {
    if (::fcntl(*fd, F_GETFL) < 0)
      refuse(path, fmt::format("descriptor {} is not open in this process", *fd));
    t.kind = Target::Descriptor;
    t.fd = *fd;
    return t;
  }
  struct stat lst {};
  if (::lstat(path.c_str(), &lst) != 0) {
    const int err = errno;
    if (err != ENOENT) refuse(path, errnoText(err));
    t.file = path;  // a new file
    return t;
  }
  struct stat st = lst;
  if (S_ISLNK(lst.st_mode)) {
    std::error_code ec;
    const fs::path to = fs::read_symlink(path, ec);
    if (::stat(path.c_str(), &st) != 0)
      refuse(path, fmt::format("it is a symbolic link to '{}', which does not exist; remove the "
                               "link or give another name",
                               to.string()));
  }
  if (S_ISDIR(st.st_mode)) refuse(path, "it is a directory; give a file name");
  if (S_ISSOCK(st.st_mode)) refuse(path, "it is a socket; give a file name");
  if (!S_ISREG(st.st_mode)) {  // a character or block device, a FIFO
    t.kind = Target::Special;
    t.file = path;
    return t;
  }
  std::error_code ec;
  t.file = S_ISLNK(lst.st_mode) ? fs::canonical(path, ec) : path;
  if (ec) refuse(path, "cannot resolve the symbolic link: " + ec.message());
  t.mode = st.st_mode & 07777;
  return t;
}

void writeAll(int fd, std::string_view text, const fs::path& path) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      refuse(path, errnoText(err) + (err == ENOSPC ? " (the disk is full)" : ""));
    }
    done += static_cast<std::size_t>(n);
  }
}

mode_t newFileMode() {
  // The mode open(..., 0666) would give; umask() is the only portable way to read the mask.
  const mode_t mask = ::umask(0);
  ::umask(mask);
  return 0666 & ~mask;
}

fs::path directoryOf(const fs::path& file) {
  return file.has_parent_path() ? file.parent_path() : fs::path(".");
}

/// A new temporary file next to `file` (mkstemp: O_CREAT | O_EXCL, never an existing name or
/// a planted link); its descriptor and name. IoError naming the directory.
std::pair<int, fs::path> makeTemporary(const fs::path& file, const fs::path& shown) {
  std::string name = (directoryOf(file) / (file.filename().string() + ".tmp-XXXXXX")).string();
  const int fd = ::mkstemp(name.data());
  if (fd < 0) {
    const int err = errno;
    std::string hint = " (is the directory writable?)";
    if (err == ENOENT || err == ENOTDIR) hint = " (does the directory exist?)";
    refuse(shown, fmt::format("cannot create a file in directory '{}': {}{}",
                              directoryOf(file).string(), errnoText(err), hint));
  }
  ::fcntl(fd, F_SETFD, FD_CLOEXEC);
  return {fd, fs::path(name)};
}

void syncDirectory(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;  // best effort: the rename itself is atomic either way
  (void)::fsync(fd);
  ::close(fd);
}

}  // namespace

void writeOutputFile(const fs::path& path, std::string_view text) {
  const Target t = classify(path);
  if (t.kind == Target::Stdout || t.kind == Target::Descriptor) {
    std::fflush(stdout);  // whatever was printed before comes first
    std::fflush(stderr);
    writeAll(t.fd, text, path);
    return;
  }
  if (t.kind == Target::Special) {
    const int fd = ::open(t.file.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC);
    if (fd < 0) refuse(path, errnoText(errno));
    try {
      writeAll(fd, text, path);
    } catch (...) {
      ::close(fd);
      throw;
    }
    ::close(fd);
    return;
  }
  auto [fd, tmp] = makeTemporary(t.file, path);
  try {
    (void)::fchmod(fd, t.mode ? *t.mode : newFileMode());
    writeAll(fd, text, path);
    if (::fsync(fd) != 0) refuse(path, "fsync: " + errnoText(errno));
    if (::close(fd) != 0) {
      fd = -1;
      refuse(path, "close: " + errnoText(errno));
    }
    fd = -1;
    if (::rename(tmp.c_str(), t.file.c_str()) != 0)
      refuse(path, fmt::format("cannot rename '{}' to it: {}", tmp.string(), errnoText(errno)));
  } catch (...) {
    if (fd >= 0) ::close(fd);
    ::unlink(tmp.c_str());
    throw;
  }
  syncDirectory(directoryOf(t.file));
}

void checkOutputWritable(const fs::path& path, std::string_view what) {
  try {
    const Target t = classify(path);
    if (t.kind == Target::Descriptor) {
      if ((::fcntl(t.fd, F_GETFL) & O_ACCMODE) == O_RDONLY)
        refuse(path, fmt::format("descriptor {} is open for reading only", t.fd));
    } else if (t.kind == Target::Special) {
      if (::access(t.file.c_str(), W_OK) != 0) refuse(path, errnoText(errno));
    } else if (t.kind == Target::Regular) {
      const auto [fd, tmp] = makeTemporary(t.file, path);
      ::close(fd);
      ::unlink(tmp.c_str());
    }
  } catch (const IoError& e) {
    throw IoError(fmt::format("{} {}; nothing was done, fix the output first", what, e.what()));
  }
}

std::vector<fs::path> datasetFiles(const fs::path& path) {
  const std::string ext = path.extension().string();
  if (ext == ".csv" || ext == ".CSV") {
    fs::path side = path;
    side.replace_extension(".meta.json");
    return {path, side};
  }
  if (ext == ".json" || ext == ".JSON") return {path};
  throw InvalidArgument(fmt::format(
      "data set '{}': unknown extension '{}'; use .csv (CSV + .meta.json sidecar) or .json",
      path.string(), ext));
}

// ---- CommandFiles ----------------------------------------------------------------------------

namespace {

struct Identity {
  fs::path resolved;
  std::optional<std::pair<dev_t, ino_t>> inode;
  bool special = false;  ///< standard output, a descriptor, a device or a FIFO
};

Identity identify(const fs::path& path) {
  Identity id;
  if (isStandardOutput(path) || descriptorName(path)) {
    id.special = true;
    return id;
  }
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    if (!S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode)) id.special = true;
    id.inode = std::make_pair(st.st_dev, st.st_ino);
  }
  std::error_code ec;
  id.resolved = fs::weakly_canonical(fs::absolute(path, ec), ec);
  if (ec) id.resolved = fs::absolute(path).lexically_normal();
  return id;
}

bool sameFile(const Identity& a, const Identity& b) {
  if (a.special || b.special) return false;
  if (a.inode && b.inode) return *a.inode == *b.inode;
  return a.resolved == b.resolved;
}

}  // namespace

void CommandFiles::input(const fs::path& path, std::string role) {
  if (!path.empty()) entries_.push_back({path, std::move(role), Kind::Input});
}
void CommandFiles::output(const fs::path& path, std::string role) {
  if (!path.empty()) entries_.push_back({path, std::move(role), Kind::Output});
}
void CommandFiles::journal(const fs::path& path, std::string role) {
  if (!path.empty()) entries_.push_back({path, std::move(role), Kind::Journal});
}

void CommandFiles::datasetInput(const fs::path& path, const std::string& role) {
  if (path.empty()) return;
  const std::vector<fs::path> files = datasetFiles(path);
  input(files[0], role);
  if (files.size() > 1) input(files[1], role + "'s sidecar");
}

void CommandFiles::datasetOutput(const fs::path& path, const std::string& role) {
  if (path.empty()) return;
  const std::vector<fs::path> files = datasetFiles(path);
  output(files[0], role);
  if (files.size() > 1) output(files[1], role + "'s sidecar");
}

void CommandFiles::check() const {
  std::vector<Identity> ids;
  ids.reserve(entries_.size());
  for (const Entry& e : entries_) ids.push_back(identify(e.path));
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    for (std::size_t j = i + 1; j < entries_.size(); ++j) {
      const Entry* writer = &entries_[i];
      const Entry* victim = &entries_[j];
      if (writer->kind == Kind::Input && victim->kind == Kind::Input) continue;
      if (!sameFile(ids[i], ids[j])) continue;
      // The one written is an output; the one destroyed an input, the journal or an output.
      if (writer->kind != Kind::Output && victim->kind == Kind::Output) std::swap(writer, victim);
      const char* what = victim->kind == Kind::Input ? ", which this command reads," : "";
      throw InvalidArgument(fmt::format(
          "{} and {}{} are the same file '{}': writing {} would destroy it. Nothing was written; "
          "give them different names",
          writer->role, victim->role, what, writer->path.string(), writer->role));
    }
  }
}

}  // namespace aecal::io
