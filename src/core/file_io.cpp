#include <pamctl/file_io.hpp>

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <stdexcept>

#include <pamctl/error.hpp>

// The rules are listed in include/pamctl/file_io.hpp and docs/errors.md ("Data safety"); keep
// the three in step.

namespace pamctl {
namespace {

[[noreturn]] void refuse(const std::string& path, const std::string& what) {
  throw IoError("cannot write '" + path + "': " + what);
}

std::string errno_text(int err) { return std::strerror(err); }

// The folder that holds `path` ("." for a bare name).
std::string folder_of(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

// A replaced or new file is written to a temporary file beside it: its folder must exist and
// take new files.
void check_folder(const std::string& path, const std::string& file) {
  const std::string dir = folder_of(file);
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0) {
    const int e = errno;
    if (e == ENOENT) refuse(path, "the folder '" + dir + "' does not exist (create it first)");
    refuse(path, "cannot use the folder '" + dir + "': " + errno_text(e));
  }
  if (!S_ISDIR(st.st_mode)) refuse(path, "'" + dir + "' is not a folder");
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    refuse(path, "the folder '" + dir + "' is not writable: " + errno_text(errno));
}

// What a path names once symlinks are followed, for resolve_output().
void classify(OutputTarget& t, const struct stat& st) {
  const std::string& path = t.path;
  const std::string target =
      t.via_symlink ? " (the target '" + t.resolved + "' of the symlink)" : "";
  if (S_ISDIR(st.st_mode)) refuse(path, "it is a folder" + target + "; name a file inside it");
  if (S_ISBLK(st.st_mode))
    refuse(path, "it is a block device" + target + "; pamctl writes files, not disks");
  if (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode) || S_ISSOCK(st.st_mode)) {
    t.kind = OutputKind::kStream;
    return;
  }
  if (!S_ISREG(st.st_mode)) refuse(path, "it is not a regular file" + target);
  if (st.st_nlink > 1)
    refuse(path, "the file" + target + " has " + std::to_string(st.st_nlink) +
                     " hard links; replacing it would leave the other names on the old content "
                     "(write to a new name, or remove the other links first)");
  if (::access(t.resolved.c_str(), W_OK) != 0)
    refuse(path, "the file" + target + " is read-only (make it writable, or write elsewhere)");
  check_folder(path, t.resolved);
  t.kind = OutputKind::kRegularFile;
}

// Holds back SIGINT, SIGTERM, SIGHUP and SIGQUIT on the calling thread while alive. A user who
// stops pamctl during a file write then gets the default action (or the program's handler)
// only once the new file is in place or the temporary file is removed, instead of a stray
// `<path>.tmp.*` file. Other threads keep their own masks: a multithreaded program that wants
// the same guarantee blocks these signals in its worker threads (std::thread inherits the mask
// of its creator, so blocking them in main before starting threads is enough).
class StopSignalsDeferred {
 public:
  StopSignalsDeferred() noexcept {
    sigset_t stop;
    sigemptyset(&stop);
    for (const int s : {SIGINT, SIGTERM, SIGHUP, SIGQUIT}) sigaddset(&stop, s);
    active_ = ::pthread_sigmask(SIG_BLOCK, &stop, &old_) == 0;
  }
  ~StopSignalsDeferred() {
    if (active_) ::pthread_sigmask(SIG_SETMASK, &old_, nullptr);
  }
  StopSignalsDeferred(const StopSignalsDeferred&) = delete;
  StopSignalsDeferred& operator=(const StopSignalsDeferred&) = delete;

 private:
  sigset_t old_{};
  bool active_ = false;
};

// Writes all of `contents` to `fd`; false with errno set on failure.
bool write_all(int fd, const std::string& contents) {
  const char* p = contents.data();
  std::size_t left = contents.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  return true;
}

// Opens a stream output for writing in place: `-` (standard output), a character device, a
// FIFO (blocks until a reader opens it, as a shell redirection does) or a Unix socket.
int open_stream(const OutputTarget& t) {
  if (t.resolved == "-") {
    std::fflush(stdout);  // what the program printed before goes first
    return STDOUT_FILENO;
  }
  struct stat st {};
  if (::stat(t.resolved.c_str(), &st) == 0 && S_ISSOCK(st.st_mode)) {
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    if (t.resolved.size() >= sizeof addr.sun_path)
      refuse(t.path, "the socket's path is too long to connect to");
    std::memcpy(addr.sun_path, t.resolved.c_str(), t.resolved.size() + 1);
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0) refuse(t.path, "cannot make a socket: " + errno_text(errno));
    if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
      const int e = errno;
      ::close(fd);
      refuse(t.path, "cannot connect to the socket: " + errno_text(e));
    }
    return fd;
  }
  int fd;
  do {
    fd = ::open(t.resolved.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC);
  } while (fd < 0 && errno == EINTR);
  if (fd < 0) refuse(t.path, "cannot open it for writing: " + errno_text(errno));
  return fd;
}

void write_stream(const OutputTarget& t, const std::string& contents) {
  const int fd = open_stream(t);
  const bool ok = write_all(fd, contents);
  const int e = errno;
  if (fd != STDOUT_FILENO) ::close(fd);
  if (!ok) refuse(t.path, "writing failed: " + errno_text(e));
}

// Creates a new temporary file beside `file` (so that rename() is atomic: the same file system)
// and returns its descriptor; its name is put in `tmp`. `path`: the name errors give.
int create_temporary(const std::string& file, const std::string& path, std::string& tmp) {
  static std::atomic<unsigned> counter{0};
  int fd = -1;
  for (int attempt = 0; fd < 0; ++attempt) {
    tmp = file + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
    fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0 && (errno != EEXIST || attempt > 100))
      refuse(path, "cannot create a temporary file in its folder: " + errno_text(errno));
  }
  return fd;
}

// Makes a rename into the folder of `file` durable; the data is already safe, so a failure
// here is not fatal.
void sync_folder_of(const std::string& file) {
  const int dfd = ::open(folder_of(file).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    (void)::fsync(dfd);
    ::close(dfd);
  }
}

void write_file(const OutputTarget& t, const std::string& contents) {
  // Declared first, so that it is destroyed last: after the temporary file is renamed or removed.
  const StopSignalsDeferred defer_stop_signals;
  const std::string& path = t.path;
  const std::string& file = t.resolved;
  auto fail = [&](const std::string& what, int err) {
    refuse(path, what + ": " + errno_text(err));
  };
  struct stat old {};
  const bool exists = t.kind == OutputKind::kRegularFile && ::stat(file.c_str(), &old) == 0;

  std::string tmp;
  const int fd = create_temporary(file, path, tmp);
  auto abandon = [&](const std::string& what, int err) {
    ::close(fd);
    ::unlink(tmp.c_str());
    fail(what, err);
  };
  if (exists) {
    if (::fchmod(fd, old.st_mode & 07777) != 0)
      abandon("cannot keep the permissions of the existing file", errno);
    // Keep the owner where we may (root writing a user's file); otherwise it is ours anyway.
    if (old.st_uid != ::geteuid() || old.st_gid != ::getegid())
      (void)::fchown(fd, old.st_uid, old.st_gid);
  }
  if (!write_all(fd, contents)) abandon("writing failed (nothing was changed)", errno);
  if (::fsync(fd) != 0) abandon("flushing to disk failed (nothing was changed)", errno);
  if (::close(fd) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    fail("closing failed (nothing was changed)", e);
  }
  if (::rename(tmp.c_str(), file.c_str()) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    fail("renaming the temporary file into place failed (nothing was changed)", e);
  }
  sync_folder_of(file);
}

// "dir/name.ext" -> "dir/name<tag>.ext"; a leading dot of a hidden file is not an extension.
std::string beside(const std::string& path, const char* tag) {
  const std::size_t slash = path.rfind('/');
  const std::size_t base = slash == std::string::npos ? 0 : slash + 1;
  const std::size_t dot = path.rfind('.');
  if (dot == std::string::npos || dot <= base) return path + tag;
  return path.substr(0, dot) + tag + path.substr(dot);
}

struct Identity {
  bool exists = false;
  dev_t dev = 0;
  ino_t ino = 0;
  std::string canonical;  // realpath, or the folder's realpath + name for a new file
};

Identity identify(const std::string& path) {
  Identity id;
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    id.exists = true;
    id.dev = st.st_dev;
    id.ino = st.st_ino;
  }
  char buf[PATH_MAX];
  if (::realpath(path.c_str(), buf) != nullptr) {
    id.canonical = buf;
  } else {
    const std::size_t slash = path.rfind('/');
    const std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
    if (::realpath(folder_of(path).c_str(), buf) != nullptr)
      id.canonical = std::string(buf) + "/" + name;
  }
  return id;
}

bool same_file(const Identity& a, const Identity& b) {
  if (a.exists && b.exists) return a.dev == b.dev && a.ino == b.ino;
  return !a.canonical.empty() && a.canonical == b.canonical;
}

}  // namespace

OutputTarget resolve_output(const std::string& path) {
  OutputTarget t;
  t.path = path;
  t.resolved = path;
  if (path.empty()) throw IoError("cannot write '': the path is empty");
  if (path == "-") {
    t.kind = OutputKind::kStream;
    return t;
  }
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    const int e = errno;
    if (e != ENOENT) refuse(path, errno_text(e));
    check_folder(path, path);
    t.kind = OutputKind::kNewFile;
    return t;
  }
  if (S_ISLNK(st.st_mode)) {
    t.via_symlink = true;
    char buf[PATH_MAX];
    if (::realpath(path.c_str(), buf) == nullptr) {
      const int e = errno;
      if (e == ELOOP) refuse(path, "it is a symlink loop");
      char link[PATH_MAX];
      const ssize_t n = ::readlink(path.c_str(), link, sizeof link - 1);
      const std::string to = n >= 0 ? std::string(link, static_cast<std::size_t>(n)) : "?";
      if (e == ENOENT)
        refuse(path, "it is a symlink to '" + to +
                         "', which does not exist (pamctl does not write through a dangling "
                         "symlink: create the target first, or write elsewhere)");
      refuse(path, "cannot follow the symlink to '" + to + "': " + errno_text(e));
    }
    t.resolved = buf;
    if (::stat(t.resolved.c_str(), &st) != 0) refuse(path, errno_text(errno));
  }
  classify(t, st);
  return t;
}

void check_outputs(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs) {
  std::vector<std::pair<const NamedPath*, Identity>> seen;
  for (const NamedPath& out : outputs) {
    if (out.path.empty()) throw IoError(out.option + ": the path is empty; expected a file name");
    const Identity oid = out.path == "-" ? Identity{} : identify(out.path);
    for (const NamedPath& in : inputs) {
      if (in.path.empty() || in.path == "-") continue;
      const Identity iid = identify(in.path);
      if (!iid.exists) continue;
      if (same_file(oid, iid))
        throw IoError(out.option + " '" + out.path + "' is the same file as the input " +
                      in.option + " '" + in.path +
                      "': pamctl never writes over its inputs; choose another " + out.option);
    }
    for (const auto& [other, id] : seen) {
      const bool both_stdout = out.path == "-" && other->path == "-";
      if (both_stdout || (out.path != "-" && other->path != "-" && same_file(oid, id)))
        throw IoError(out.option + " '" + out.path + "' is the same as " + other->option + " '" +
                      other->path + "': each output needs its own file");
    }
    // After the comparisons: an input named again as output is said as such, whatever else
    // would refuse it (a hard-linked input has two links).
    try {
      (void)resolve_output(out.path);
    } catch (const IoError& e) {
      throw IoError(out.option + ": " + e.what());
    }
    seen.emplace_back(&out, oid);
  }
}

void write_output(const std::string& path, const std::string& contents) {
  const OutputTarget t = resolve_output(path);
  if (t.kind == OutputKind::kStream)
    write_stream(t, contents);
  else
    write_file(t, contents);
}

void write_file_atomically(const std::string& path, const std::string& contents) {
  write_output(path, contents);
}

bool holds_result(const std::string& path) {
  if (path.empty() || path == "-") return false;
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

std::string interrupted_path(const std::string& path) { return beside(path, ".interrupted"); }

std::string partial_path(const std::string& path) { return beside(path, ".partial"); }

void finish_growing_output(const std::string& partial, const std::string& path) {
  const OutputTarget t = resolve_output(path);
  if (t.kind == OutputKind::kStream)
    throw std::logic_error("finish_growing_output: '" + path + "' is a stream, written directly");
  const StopSignalsDeferred defer_stop_signals;
  struct stat old {};
  if (t.kind == OutputKind::kRegularFile && ::stat(t.resolved.c_str(), &old) == 0)
    (void)::chmod(partial.c_str(), old.st_mode & 07777);
  if (::rename(partial.c_str(), t.resolved.c_str()) == 0) return;
  const int e = errno;
  if (e == EXDEV) {  // a symlink into another file system: copy, then remove the partial file
    std::FILE* in = std::fopen(partial.c_str(), "rb");
    if (in != nullptr) {
      std::string text;
      char buf[1 << 16];
      std::size_t n;
      while ((n = std::fread(buf, 1, sizeof buf, in)) > 0) text.append(buf, n);
      const bool read_ok = std::ferror(in) == 0;
      std::fclose(in);
      if (read_ok) {
        write_file(t, text);
        ::unlink(partial.c_str());
        return;
      }
    }
  }
  throw IoError("cannot move '" + partial + "' into place as '" + path + "': " + errno_text(e) +
                " (the finished log stays in '" + partial + "')");
}

}  // namespace pamctl
