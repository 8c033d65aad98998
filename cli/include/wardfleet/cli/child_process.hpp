#pragma once
// A child process running the wardfleet binary with some arguments (fork and exec), its standard
// output and error into a log file; used by `wardfleet demo` and the end-to-end tests. It gets
// SIGTERM if this process dies first, and SIGKILL when the object goes while it still runs.

#include <sys/types.h>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace wardfleet::cli {

class ChildProcess {
 public:
  /// Runs `binary ARGS...` (e.g. "/proc/self/exe"). Throws std::runtime_error if fork fails.
  ChildProcess(const std::string& binary, const std::vector<std::string>& args,
               const std::filesystem::path& log);
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  pid_t pid() const { return pid_; }
  bool running();
  void Signal(int sig);
  /// The raw wait status, or std::nullopt when it has not ended within `timeout` seconds.
  std::optional<int> Wait(double timeout);
  /// "exit 0", "signal 9", "still running".
  std::string Describe();
  /// Ended with exit status 0.
  bool ok();

 private:
  pid_t pid_ = -1;
  std::optional<int> status_;
};

/// The whole of a text file ("" when it cannot be read): for watching a child's log.
std::string ReadText(const std::filesystem::path& path);
/// How often `what` occurs in `text` (overlapping occurrences counted).
long CountOccurrences(const std::string& text, const std::string& what);

}  // namespace wardfleet::cli
