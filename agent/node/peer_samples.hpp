#pragma once
// What one peer has shared, kept by version so that a lockstep tick can use exactly the samples its clock
// lists (no DDS here; agent_link converts and validates the samples and feeds them in).
//
// Why exact: at tick k the world's clock lists, for every agent, the versions of its pose, path, trajectory
// and priority samples that its command for tick k-1 announced. A faster peer may already have answered tick
// k and published newer samples before this agent gets to tick k; using the newest sample held would make
// the run depend on which process the scheduler ran first. So each tick selects, per peer and topic, the
// sample with the listed version (or, when that one failed validation, the newest valid one before it), and
// hands over priority messages up to the listed version, in version order.

#include <Eigen/Core>

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "agent/planning/shared_data.hpp"

namespace swarm::agent {

// The samples of one peer on one topic, by version. A writer's samples arrive in order; one that is not
// newer than what arrived before (a transient-local replay, a duplicate) is ignored.
template <class T>
class VersionHistory {
 public:
  // At most this many samples are kept (in lockstep a peer is at most one tick ahead: a few per topic).
  static constexpr std::size_t kCapacity = 64;
  // A rejected sample counts as received only this close above the newest accepted version: a peer's own bad
  // sample must not stall the barrier, but a stranger's sample with a huge version must not open it early.
  static constexpr std::uint64_t kNear = 16;

  // A sample with `version` arrived; `value` is empty when it failed validation. False when ignored.
  bool add(std::uint64_t version, std::optional<T> value) {
    if (version == 0 || version <= received_) return false;
    if (!value && version > accepted_ + kNear) return false;
    if (value) accepted_ = version;
    received_ = std::max(received_, version);
    entries_.push_back({version, std::move(value)});
    while (entries_.size() > kCapacity) entries_.pop_front();
    return true;
  }

  // The newest version that arrived (accepted, or rejected near the accepted ones); 0 when none.
  std::uint64_t received() const { return received_; }

  // The sample a tick listing `version` uses: the newest accepted sample at or below it; null when none.
  const T* at(std::uint64_t version) const {
    for (auto it = entries_.rbegin(); it != entries_.rend(); ++it) {
      if (it->version <= version && it->value) return &*it->value;
    }
    return nullptr;
  }
  std::uint64_t versionAt(std::uint64_t version) const {
    for (auto it = entries_.rbegin(); it != entries_.rend(); ++it) {
      if (it->version <= version && it->value) return it->version;
    }
    return 0;
  }
  // Whether the sample with exactly `version` arrived (accepted or rejected).
  bool holds(std::uint64_t version) const {
    for (const Entry& e : entries_) {
      if (e.version == version) return true;
    }
    return false;
  }
  // The accepted samples with versions in (after, upto], oldest first.
  std::vector<const T*> between(std::uint64_t after, std::uint64_t upto) const {
    std::vector<const T*> out;
    for (const Entry& e : entries_) {
      if (e.version > after && e.version <= upto && e.value) out.push_back(&*e.value);
    }
    return out;
  }

  // No tick will list a version below `version` again: keep only what at(version) and later ticks need.
  void release(std::uint64_t version) {
    const std::uint64_t keep = versionAt(version);
    while (!entries_.empty() && entries_.front().version < keep) entries_.pop_front();
    while (!entries_.empty() && !entries_.front().value && entries_.front().version <= version) entries_.pop_front();
  }

  std::size_t size() const { return entries_.size(); }

 private:
  struct Entry {
    std::uint64_t version;
    std::optional<T> value;
  };
  std::deque<Entry> entries_;  // ascending versions
  std::uint64_t received_ = 0;
  std::uint64_t accepted_ = 0;
};

// swarm/pose as the planner needs it.
struct PoseSample {
  double stamp = 0.0;                                  // sim time [s]
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // [m]
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // [m/s]
  double position_sigma = 0.0;                         // [m]
};

// The versions a tick's clock lists for one peer.
struct ListedVersions {
  bool live = true;
  std::uint64_t pose = 0, path = 0, trajectory = 0, priority = 0;
};

// Everything one peer shared, and the selection of what a tick sees of it.
class PeerSamples {
 public:
  PeerSamples(std::uint32_t id, int priority);

  std::uint32_t id() const { return id_; }
  VersionHistory<PoseSample> poses;
  VersionHistory<planning::SharedPath> paths;
  VersionHistory<planning::SharedTrajectory> trajectories;
  VersionHistory<planning::PriorityMessage> priorities;

  // What has not arrived yet of what `listed` names, for the log ("" when everything has).
  std::string missing(const ListedVersions& listed) const;
  // The topics whose listed sample was never delivered although later ones were (the middleware dropped it:
  // the tick can only use an older one, and a replay may differ); "" when every listed sample is held.
  std::string skipped(const ListedVersions& listed) const;
  // The peer as a tick listing `listed` sees it. Appends the priority messages not handed over before, up to
  // the listed version, to `messages`, and forgets what no later tick can ask for.
  planning::PeerState select(const ListedVersions& listed, std::vector<planning::PriorityMessage>& messages);
  // Realtime: the newest of everything that arrived (as on hardware, arrival decides).
  planning::PeerState selectNewest(bool live, std::vector<planning::PriorityMessage>& messages);

 private:
  std::uint32_t id_;
  int priority_;                       // its latest announced priority (the scenario's until it says)
  std::uint64_t path_selected_ = 0;    // the path version the last tick used
  std::uint64_t messages_handed_ = 0;  // priority messages up to this version were handed over
};

}  // namespace swarm::agent
