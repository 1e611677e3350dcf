#include "common/core/paths.hpp"

#include <filesystem>
#include <system_error>

namespace swarm {

namespace fs = std::filesystem;

std::string executableDir() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string(".") : self.parent_path().string();
}

std::string shareDir() { return (fs::path(executableDir()).parent_path() / "share" / "skyswarm").string(); }

std::string resolveScenario(const std::string& argument) {
  std::error_code ec;
  if (argument.empty() || fs::is_regular_file(argument, ec) || argument.find('/') != std::string::npos) {
    return argument;
  }
  const fs::path shipped = fs::path(shareDir()) / "scenarios";
  for (const fs::path& candidate : {shipped / argument, shipped / (argument + ".yaml")}) {
    if (fs::is_regular_file(candidate, ec)) return candidate.string();
  }
  return argument;
}

}  // namespace swarm
