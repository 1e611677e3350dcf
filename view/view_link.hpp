#pragma once
// swarm-view's DDS side: one read-only participant (the spy's identity under DDS Security: it may read every
// topic and write none) whose readers are best effort where the spy's are, so that no writer ever waits for it
// and a lockstep run replays byte for byte with viewers attached. Samples go into the SceneModel; what it makes
// goes out on the server's channels. Readers of the busy topics only the raw channels or the scans need (lidar,
// pose, priority, control) exist only while a client subscribes to them.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>

#include "common/dds/options.hpp"
#include "view/foxglove_server.hpp"
#include "view/scene_model.hpp"

namespace swarm::view {

struct ViewOptions {
  double tf_period_s = 0.05;     // /tf at most this often, in wall time (swarm/fleet comes at 20 Hz of sim time)
  double scan_period_s = 0.5;    // a vehicle's scan on /scans at most this often, in sim time
  double scene_period_s = 0.2;   // /vehicles and /summary, in wall time (the vehicles move with /tf between)
  double plan_period_s = 1.0;    // /plans and /view/client, in wall time
};

// The scene channels' ids; the raw topics follow from kRawChannels on, in spy::swarmTopics() order.
enum ViewChannel : std::uint32_t {
  kWorldScene = 1,
  kVehicleScene,
  kPlanScene,
  kTransforms,
  kScans,
  kEvents,
  kSummary,
  kClient,
  kRawChannels = 16
};

// The channels swarm-view serves, with their schemas (ids are stable: the page and tests look them up by topic).
std::vector<Channel> viewChannels();

class ViewLink {
 public:
  ViewLink(const dds::DdsOptions& dds, FoxgloveServer& server, ViewOptions options = {});
  ~ViewLink();
  ViewLink(const ViewLink&) = delete;
  ViewLink& operator=(const ViewLink&) = delete;
  // Until `stop`. While `paused()` says so (a recording is open in the page), nothing is published; the samples
  // are still taken, and the live scene goes out again once it is over.
  void run(const std::atomic<bool>& stop, const std::function<bool()>& paused = {});

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace swarm::view
