#include "view/spool_dir.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <system_error>

namespace swarm::view {
namespace fs = std::filesystem;

SpoolDir::~SpoolDir() {
  if (path_.empty()) return;
  std::error_code ec;
  fs::remove_all(path_, ec);
}

const std::string& SpoolDir::path() {
  if (!path_.empty()) return path_;
  std::string p = (fs::temp_directory_path() / (prefix_ + "-" + std::to_string(::getpid()) + "-XXXXXX")).string();
  if (::mkdtemp(p.data()) == nullptr) throw std::runtime_error("cannot make a folder for uploads in " + p);
  path_ = p;
  return path_;
}

int SpoolDir::removeStale(const std::string& prefix, const std::string& parent) {
  std::error_code ec;
  const fs::path dir = parent.empty() ? fs::temp_directory_path(ec) : fs::path(parent);
  int removed = 0;
  const std::string head = prefix + "-";
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(head, 0) != 0) continue;
    const std::size_t dash = name.find('-', head.size());
    if (dash == std::string::npos || dash == head.size()) continue;
    const std::string digits = name.substr(head.size(), dash - head.size());
    if (digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 9) continue;
    struct stat st {};
    if (::lstat(e.path().c_str(), &st) != 0 || !S_ISDIR(st.st_mode) || st.st_uid != ::geteuid()) continue;
    const auto pid = static_cast<pid_t>(std::stol(digits));
    if (pid == ::getpid() || ::kill(pid, 0) == 0 || errno != ESRCH) continue;  // its process still runs
    std::error_code rm;
    if (fs::remove_all(e.path(), rm) > 0 && !rm) ++removed;
  }
  return removed;
}

}  // namespace swarm::view
