#pragma once
// A folder of this process's own for the recordings the page uploads: made on first use, under the temp
// folder, as "PREFIX-<pid>-XXXXXX" (mkdtemp: nobody else can have made or linked it), and removed when the
// object goes. A process killed with SIGKILL cannot remove it, so removeStale() (at start) removes the folders
// of this user's earlier processes that no longer run.

#include <string>

namespace swarm::view {

class SpoolDir {
 public:
  explicit SpoolDir(std::string prefix) : prefix_(std::move(prefix)) {}
  ~SpoolDir();
  SpoolDir(const SpoolDir&) = delete;
  SpoolDir& operator=(const SpoolDir&) = delete;

  // The folder, made now if it is not yet. Throws std::runtime_error when it cannot be made.
  const std::string& path();

  // Removes PREFIX-<pid>-* folders in `parent` (default: the temp folder) that belong to this user and whose
  // process is gone. Returns how many it removed.
  static int removeStale(const std::string& prefix, const std::string& parent = "");

 private:
  std::string prefix_;
  std::string path_;
};

}  // namespace swarm::view
