#pragma once
// Child processes owned by pid: start with arguments and environment, optionally read their stdout, and stop
// them (SIGTERM, then SIGKILL after a grace period). Used by the launcher and by process-level tests; never
// signals anything it did not start.

#include <sys/types.h>

#include <chrono>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace swarm {

class ChildProcess {
 public:
  struct Options {
    std::map<std::string, std::string> env;   // added to (or replacing in) the parent's environment
    bool capture_stdout = false;              // read it with readLine()
    std::string stdout_file;                  // else: redirect stdout and stderr here (append) if non-empty
    bool new_process_group = true;            // so a terminal's Ctrl-C reaches only the parent
  };

  // Starts `argv[0]` (searched in PATH if it has no slash). Throws std::runtime_error if it cannot start.
  ChildProcess(const std::vector<std::string>& argv, const Options& options);
  ~ChildProcess();  // stops the child if it still runs
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  pid_t pid() const { return pid_; }
  const std::string& name() const { return name_; }

  // Non-blocking: the exit status if the child has ended (128 + signal for a signal), else nullopt.
  std::optional<int> poll();
  // Blocks up to `timeout`; the exit status if it ended.
  std::optional<int> wait(std::chrono::milliseconds timeout);
  // SIGTERM, wait up to `grace`, then SIGKILL; returns the exit status.
  int stop(std::chrono::milliseconds grace = std::chrono::milliseconds(3000));
  void signal(int sig);

  // Next line of the child's stdout (capture_stdout), waiting up to `timeout`; nullopt at EOF or timeout.
  std::optional<std::string> readLine(std::chrono::milliseconds timeout);

 private:
  pid_t pid_ = -1;
  std::string name_;
  int stdout_fd_ = -1;
  std::string buffer_;
  std::optional<int> status_;
};

// For processes started by swarm-launch (which sets SWARM_LAUNCHER_PID): ask the kernel for SIGTERM when
// the launcher dies, however it dies, so that no process is orphaned. A no-op otherwise.
void terminateWithLauncher();

}  // namespace swarm
