// swarm-view's upload folder: made only when a recording is uploaded, removed with its owner, and the folders
// of earlier processes killed before they could remove them (SIGKILL) removed at the next start.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "view/spool_dir.hpp"

namespace swarm::view {
namespace {
namespace fs = std::filesystem;

TEST(SpoolDir, IsMadeOnFirstUseAndRemovedWithItsOwner) {
  std::string path;
  {
    SpoolDir spool("skyswarm-test-spool");
    path = spool.path();
    EXPECT_EQ(spool.path(), path);
    EXPECT_TRUE(fs::is_directory(path));
    EXPECT_NE(fs::path(path).filename().string().find("-" + std::to_string(::getpid()) + "-"), std::string::npos);
    std::ofstream(path + "/opened.mcap") << "x";
  }
  EXPECT_FALSE(fs::exists(path));
}

TEST(SpoolDir, TheFoldersOfProcessesThatNoLongerRunAreRemovedAndNoOthers) {
  const fs::path parent = fs::path(::testing::TempDir()) / "spool_parent";
  fs::remove_all(parent);
  fs::create_directories(parent);
  // A process that ran and is gone (reaped: its pid names no process now).
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ASSERT_GT(child, 0);
  ::waitpid(child, nullptr, 0);
  const fs::path dead = parent / ("swarm-view-" + std::to_string(child) + "-abc123");
  const fs::path alive = parent / ("swarm-view-" + std::to_string(::getppid()) + "-def456");
  const fs::path mine = parent / ("swarm-view-" + std::to_string(::getpid()) + "-ghi789");
  const fs::path other = parent / "swarm-view-notapid";
  for (const fs::path& p : {dead, alive, mine, other}) fs::create_directories(p);
  std::ofstream(dead / "opened.mcap") << "x";
  EXPECT_EQ(SpoolDir::removeStale("swarm-view", parent.string()), 1);
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(alive));
  EXPECT_TRUE(fs::exists(mine));
  EXPECT_TRUE(fs::exists(other));
  fs::remove_all(parent);
}

}  // namespace
}  // namespace swarm::view
