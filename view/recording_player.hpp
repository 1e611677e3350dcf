#pragma once
// A recording (swarm-launch --record, swarm-spy record: MCAP) shown in the live view at any moment of its
// mission: the page opens the file (or swarm-view --recording FILE), and its timeline asks for the scene at a
// sim time. No DDS: the file's samples go through the same SceneModel the live swarm's do, so a recorded moment
// looks as it looked live.
//
// The player holds the samples the scene needs, ordered by their sim time (header.stamp): the world
// description, the clock, swarm/fleet (or each vehicle's ground truth, in a recording without the fleet),
// paths, trajectories, statuses, collisions, and one scan per vehicle per half second. Seeking forward feeds
// what lies between; seeking back starts the model over.

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "view/foxglove_server.hpp"
#include "view/spool_dir.hpp"
#include "view/scene_model.hpp"

namespace swarm::view {

class RecordingPlayer {
 public:
  // Reads `path` (throws std::runtime_error naming it and why when it is not a readable recording, or holds
  // no world description). `name`: how the page calls it.
  RecordingPlayer(const std::string& path, std::string name);
  ~RecordingPlayer();

  double start() const { return start_; }  // the timeline's start: the mission's (sim time 0) [s]
  double end() const { return end_; }      // and of the last [s]
  const std::string& name() const { return name_; }
  // {"open", "name", "start", "end", "time", "scenario"} for the page's timeline.
  nlohmann::json info() const;

  // The scene at sim time `t` (clamped to the recording), on the server's channels: the world, the vehicles,
  // the plans, every vehicle's transform, the status panel, the events up to t (after a seek back: from the
  // start), and each vehicle's newest scan within the last second.
  void seek(double t, FoxgloveServer& server);
  double time() const { return time_; }

 private:
  struct Entry;
  void feed(const Entry& e);

  std::string name_;
  std::vector<Entry> entries_;  // by sim time, then file order
  double start_ = 0.0, end_ = 0.0;
  std::string scenario_;
  std::unique_ptr<SceneModel> model_;
  std::size_t next_ = 0;  // entries_[next_] is the first one not fed
  double time_ = -1.0;
  bool fleet_ = false;  // the file has swarm/fleet (else ground truth moves the vehicles)
};

// The recording the page opened, shared by the server's HTTP handler and the live loop (which pauses while
// one is open). The API, under /api/recording on the page's port:
//   GET  /api/recording            the timeline: {"open": false} or the player's info()
//   POST /api/recording?name=N     the body is an MCAP file: opened (400 with why when it is not a recording)
//   GET  /api/recording/seek?t=T   the scene at sim time T; answers the timeline
//   POST /api/recording/close      back to the live swarm
class RecordingService {
 public:
  // Uploads are written to a folder of this process's own, made at the first one (spool_dir.hpp).
  explicit RecordingService(FoxgloveServer& server) : server_(server), spool_("swarm-view") {}
  // Opens `path` (throws like RecordingPlayer) and shows its start.
  void open(const std::string& path, const std::string& name);
  bool active() const;
  HttpReply handle(const HttpRequest& request);

 private:
  FoxgloveServer& server_;
  SpoolDir spool_;  // where uploads are written
  mutable std::mutex mutex_;
  std::unique_ptr<RecordingPlayer> player_;
  std::atomic<bool> active_{false};  // a recording is open (or opening): the live link is quiet
};

}  // namespace swarm::view
