#pragma once
// A child process for the transport tests: spawned with its stdout and stderr captured line by
// line (with the arrival time), signalled, and always reaped (killed on destruction).

#include <dirent.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace pamctl::test {

class ChildProcess {
 public:
  using Clock = std::chrono::steady_clock;
  struct Line {
    Clock::time_point time;
    std::string text;
  };

  explicit ChildProcess(std::vector<std::string> argv) {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      ::dup2(fds[1], STDOUT_FILENO);
      ::dup2(fds[1], STDERR_FILENO);
      std::vector<char*> args;
      for (auto& a : argv) args.push_back(a.data());
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
    ::close(fds[1]);
    fd_ = fds[0];
    reader_ = std::thread([this] { read_lines(); });
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ~ChildProcess() {
    if (running()) {
      signal(SIGKILL);
      wait_exit(std::chrono::seconds(5));
    }
    if (reader_.joinable()) reader_.join();
    if (fd_ >= 0) ::close(fd_);
  }

  pid_t pid() const { return pid_; }
  void signal(int sig) { ::kill(pid_, sig); }
  bool running() {
    if (exit_code_) return false;
    int status = 0;
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_) exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return r == 0;
  }

  // Waits for the exit; the exit code (128 + signal when killed), nullopt on timeout.
  std::optional<int> wait_exit(std::chrono::milliseconds timeout) {
    if (!running()) return exit_code_;
    const auto end = Clock::now() + timeout;
    while (Clock::now() < end) {
      if (!running()) return exit_code_;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return std::nullopt;
  }

  // Waits for a line containing `needle` that arrived at or after `since`.
  std::optional<Line> wait_line(const std::string& needle, std::chrono::milliseconds timeout,
                                Clock::time_point since = Clock::time_point{}) {
    std::unique_lock<std::mutex> lock(mutex_);
    std::optional<Line> found;
    cv_.wait_for(lock, timeout, [&] {
      for (const auto& l : lines_) {
        if (l.time >= since && l.text.find(needle) != std::string::npos) {
          found = l;
          return true;
        }
      }
      return eof_;
    });
    if (!found) {
      for (const auto& l : lines_)
        if (l.time >= since && l.text.find(needle) != std::string::npos) found = l;
    }
    return found;
  }

  // Waits until `n` lines containing `needle` have arrived; true if they did within `timeout`.
  bool wait_lines(const std::string& needle, std::size_t n, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    auto enough = [&] {
      std::size_t count = 0;
      for (const auto& l : lines_) count += l.text.find(needle) != std::string::npos;
      return count >= n;
    };
    cv_.wait_for(lock, timeout, [&] { return enough() || eof_; });
    return enough();
  }

  // Waits until the child's output is closed (it exited and every line was read); false on
  // timeout.
  bool wait_eof(std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return eof_; });
  }

  std::string output() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::string all;
    for (const auto& l : lines_) all += l.text + "\n";
    return all;
  }

 private:
  void read_lines() {
    std::string partial;
    char buf[4096];
    for (;;) {
      const ssize_t n = ::read(fd_, buf, sizeof buf);
      if (n <= 0) break;
      const auto now = Clock::now();
      partial.append(buf, static_cast<std::size_t>(n));
      std::size_t pos;
      while ((pos = partial.find('\n')) != std::string::npos) {
        {
          std::lock_guard<std::mutex> lock(mutex_);
          lines_.push_back({now, partial.substr(0, pos)});
        }
        cv_.notify_all();
        partial.erase(0, pos + 1);
      }
    }
    std::lock_guard<std::mutex> lock(mutex_);
    if (!partial.empty()) lines_.push_back({Clock::now(), partial});
    eof_ = true;
    cv_.notify_all();
  }

  pid_t pid_ = -1;
  int fd_ = -1;
  std::optional<int> exit_code_;
  std::thread reader_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<Line> lines_;
  bool eof_ = false;
};

// Fast DDS files in /dev/shm (shared-memory transport segments, ports, data-sharing pools).
// Runs `argv` to its end (killed after `timeout`): its exit code (-1 when it had to be killed)
// and its whole output.
inline std::pair<int, std::string> run_to_end(std::vector<std::string> argv,
                                              std::chrono::milliseconds timeout) {
  ChildProcess p(std::move(argv));
  const std::optional<int> code = p.wait_exit(timeout);
  if (!code) p.signal(SIGKILL);
  (void)p.wait_eof(std::chrono::seconds(10));
  return {code.value_or(-1), p.output()};
}

#ifdef PAMCTL_TOOL_PATH
// `pamctl node <kind> --domain D --rate-hz R --transport loopback`, the start of a node's
// command line, then `extra`; each `--rig NAME` of `rigs` after it.
inline std::vector<std::string> node_argv(const char* kind, int domain, const std::string& rate_hz,
                                          std::vector<std::string> extra,
                                          const std::vector<std::string>& rigs = {}) {
  std::vector<std::string> c = {
      PAMCTL_TOOL_PATH, "node",  kind,          "--domain", std::to_string(domain),
      "--rate-hz",      rate_hz, "--transport", "loopback"};
  c.insert(c.end(), extra.begin(), extra.end());
  for (const std::string& rig : rigs) {
    c.push_back("--rig");
    c.push_back(rig);
  }
  return c;
}
#endif

inline std::vector<std::string> fastdds_shm_files() {
  std::vector<std::string> out;
  if (auto* d = ::opendir("/dev/shm")) {
    while (auto* e = ::readdir(d)) {
      const std::string name = e->d_name;
      if (name.find("fastrtps") != std::string::npos ||
          name.find("fast_datasharing") != std::string::npos ||
          name.find("fastdds") != std::string::npos)
        out.push_back(name);
    }
    ::closedir(d);
  }
  return out;
}

}  // namespace pamctl::test
