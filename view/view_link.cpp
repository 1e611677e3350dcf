#include "view/view_link.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <thread>
#include <type_traits>

#include "common/core/wakeup.hpp"
#include "common/dds/participant.hpp"
#include "common/dds/reader.hpp"
#include "common/dds/security.hpp"
#include "spy/idl_json.hpp"
#include "spy/spy_node.hpp"
#include "view/channel_schemas.hpp"

namespace swarm::view {
namespace {

using Steady = std::chrono::steady_clock;
using nlohmann::json;

std::string schemaText(const std::string& name) { return schemaOf(name).dump(); }

std::uint32_t rawChannel(const std::string& topic) {
  const auto& topics = spy::swarmTopics();
  for (std::size_t i = 0; i < topics.size(); ++i) {
    if (topics[i] == topic) return kRawChannels + static_cast<std::uint32_t>(i);
  }
  throw std::logic_error("no raw channel for " + topic);
}

// A reader of one swarm topic with its raw channel. Only the topics a viewer should see at once ring the loop's
// wakeup (the vehicles' positions, the world); the others wait for the next turn of the loop (at most 50 ms:
// the scenes that show them go out at 5 Hz and 1 Hz).
template <class T>
struct Feed {
  using Traits = dds::TopicTraits<T>;
  static constexpr bool kRings = std::is_same_v<T, FleetTruth> || std::is_same_v<T, WorldDescription>;
  // `min_interval_s` > 0: one sample per agent per that much sim time, dropped before it is decoded.
  Feed(dds::Participant& participant, Wakeup& wakeup, double min_interval_s = 0.0)
      : channel(rawChannel(Traits::kTopic)),
        reader(std::make_unique<dds::Reader<T>>(participant, options(wakeup, min_interval_s))) {}
  static dds::ReaderOptions options(Wakeup& wakeup, double min_interval_s) {
    dds::ReaderOptions o;
    o.min_interval_s = min_interval_s;
    o.queue_capacity = 1 << 14;
    o.wakeup = kRings ? &wakeup : nullptr;
    o.profile = spy::latched(Traits::kTopic) ? "spy-latched" : "spy";
    return o;
  }
  std::uint32_t channel;
  std::unique_ptr<dds::Reader<T>> reader;
};

// A feed that exists only while `wanted` (a client subscribes to a channel that needs it), decimated to one
// sample per agent per `min_interval_s` of sim time when that is all its subscribers need.
template <class T>
struct OnDemand {
  std::unique_ptr<Feed<T>> feed;
  double min_interval_s = 0.0;
  void want(bool wanted, dds::Participant& participant, Wakeup& wakeup, double interval_s = 0.0) {
    if (feed && (!wanted || interval_s != min_interval_s)) feed.reset();
    if (wanted && !feed) feed = std::make_unique<Feed<T>>(participant, wakeup, interval_s);
    min_interval_s = interval_s;
  }
};

}  // namespace

std::vector<Channel> viewChannels() {
  std::vector<Channel> out = {
      {kWorldScene, "/world", "foxglove.SceneUpdate", schemaText("foxglove.SceneUpdate"), true},
      {kVehicleScene, "/vehicles", "foxglove.SceneUpdate", schemaText("foxglove.SceneUpdate"), true},
      {kPlanScene, "/plans", "foxglove.SceneUpdate", schemaText("foxglove.SceneUpdate"), true},
      {kTransforms, "/tf", "foxglove.FrameTransforms", schemaText("foxglove.FrameTransforms"), false},
      {kScans, "/scans", "foxglove.PointCloud", schemaText("foxglove.PointCloud"), false},
      {kEvents, "/events", "foxglove.Log", schemaText("foxglove.Log"), false},
      {kSummary, "/summary", "skyswarm.ViewSummary", schemaText("skyswarm.ViewSummary"), true},
      {kClient, "/view/client", "skyswarm.ViewClient", schemaText("skyswarm.ViewClient"), false},
  };
  // Every raw topic as its own channel, named like the topic, with the IDL type's name as its schema's.
  const std::map<std::string, std::string> types = {
      {"swarm/clock", "swarm::Clock"},         {"swarm/ground_truth", "swarm::GroundTruth"},
      {"swarm/lidar", "swarm::LidarScan"},     {"swarm/control", "swarm::ControlCommand"},
      {"swarm/collision", "swarm::CollisionEvent"}, {"swarm/pose", "swarm::Pose"},
      {"swarm/path", "swarm::Path"},           {"swarm/priority", "swarm::Priority"},
      {"swarm/trajectory", "swarm::Trajectory"}, {"swarm/status", "swarm::Status"},
      {"swarm/world", "swarm::WorldDescription"}, {"swarm/fleet", "swarm::FleetTruth"}};
  for (const std::string& topic : spy::swarmTopics()) {
    const std::string& type = types.at(topic);
    out.push_back({rawChannel(topic), topic, type, schemaText(type), spy::latched(topic)});
  }
  return out;
}

struct ViewLink::Impl {
  Impl(const dds::DdsOptions& dds_options, FoxgloveServer& s, ViewOptions o)
      : server(s),
        options(o),
        participant(dds_options.as(dds::kSpyIdentity), "swarm-view"),
        world(participant, wakeup),
        clock(participant, wakeup),
        fleet(participant, wakeup),
        path(participant, wakeup),
        trajectory(participant, wakeup),
        status(participant, wakeup),
        collision(participant, wakeup) {}

  FoxgloveServer& server;
  ViewOptions options;
  SceneModel model;
  Wakeup wakeup;
  dds::Participant participant;
  Feed<WorldDescription> world;
  Feed<Clock> clock;
  Feed<FleetTruth> fleet;
  Feed<Path> path;
  Feed<Trajectory> trajectory;
  Feed<Status> status;
  Feed<CollisionEvent> collision;
  OnDemand<GroundTruth> ground_truth;  // the vehicles come from swarm/fleet; this is only the raw channel
  OnDemand<LidarScan> lidar;
  OnDemand<Pose> pose;
  OnDemand<Priority> priority;
  OnDemand<ControlCommand> control;
  std::map<std::uint32_t, bool> subscribed;  // by channel, refreshed every loop
  double last_tf = -1.0;                      // arrival (steady seconds) of the last /tf's fleet sample
  std::map<std::uint32_t, double> last_scan;  // sim time, by agent id
  bool vehicles_changed = false, plans_changed = false;
  double last_time_sent = -1.0;  // steady seconds of the last time message

  // A recording is shown instead: nothing goes out. Asked right before each publish, so that a recording
  // opened in the middle of a turn is not overwritten by what the turn still had to send.
  std::function<bool()> paused_fn;
  bool was_paused = false;
  bool paused() const { return paused_fn && paused_fn(); }

  bool wanted(std::uint32_t channel) const {
    if (paused()) return false;
    const auto it = subscribed.find(channel);
    return it != subscribed.end() && it->second;
  }

  // A sample on its raw channel, when a client subscribes to it; the latched topics' newest sample per agent is
  // kept for later subscribers in any case (they are rare: plans, statuses, collisions, the world).
  template <class T>
  void raw(const Feed<T>& feed, const T& sample) {
    const bool latch = spy::latched(dds::TopicTraits<T>::kTopic);
    if (paused() || (!latch && !wanted(feed.channel))) return;
    server.publish(feed.channel, nanoseconds(sample.header().stamp()),
                   spy::toJson(sample).dump(-1, ' ', false, json::error_handler_t::replace), latch, sample.agent_id());
  }

  template <class T, class F>
  void drain(Feed<T>& feed, F handle) {
    for (auto& r : feed.reader->takeReceived()) {
      handle(r.sample, r.arrival);
      raw(feed, r.sample);
    }
  }

  template <class T>
  void drainRaw(OnDemand<T>& on_demand) {
    if (on_demand.feed) drain(*on_demand.feed, [](const T&, double) {});
  }

  void refreshSubscriptions() {
    for (const Channel& c : channels) {
      const bool now = server.subscribed(c.id);
      // A scene channel nobody watched is not kept up to date (its JSON is most of the bridge's work): a new
      // subscriber gets the kept one at once and a fresh one with the next update.
      if (now && !wanted(c.id)) vehicles_changed = plans_changed = true;
      subscribed[c.id] = now;
    }
    // The page's scans are decimated by the reader's filter; the raw channel has every scan.
    const bool raw_lidar = wanted(rawChannel("swarm/lidar"));
    lidar.want(wanted(kScans) || raw_lidar, participant, wakeup, raw_lidar ? 0.0 : options.scan_period_s);
    ground_truth.want(wanted(rawChannel("swarm/ground_truth")), participant, wakeup);
    pose.want(wanted(rawChannel("swarm/pose")), participant, wakeup);
    priority.want(wanted(rawChannel("swarm/priority")), participant, wakeup);
    control.want(wanted(rawChannel("swarm/control")), participant, wakeup);
  }

  void take() {
    drain(world, [&](const WorldDescription& w, double) {
      if (!model.world(w)) return;
      spdlog::info("world of '{}': {} agents, {} obstacles", w.scenario(), w.agents().size(), w.obstacles().size());
      if (!paused()) server.publish(kWorldScene, 0, model.worldScene().dump(), true);
      last_tf = -1.0;
      last_scan.clear();
      vehicles_changed = plans_changed = true;
    });
    drain(clock, [&](const Clock& c, double arrival) {
      // The protocol's time at most every 50 ms of wall time: a frame per tick would be a send per tick per client.
      if (model.clock(c, arrival) && !paused() && arrival - last_time_sent >= 0.05) {
        last_time_sent = arrival;
        server.broadcastTime(nanoseconds(c.header().stamp()));
      }
    });
    // Every vehicle at one tick, in one sample (swarm/fleet, 20 Hz of sim time): one foxglove.FrameTransforms
    // per tf period, with every vehicle the model took.
    // per tf period of wall time, with every vehicle the model took (a lockstep run faster than real time sends
    // no more than a realtime one).
    drain(fleet, [&](const FleetTruth& f, double arrival) {
      const std::vector<std::uint32_t> took = model.fleet(f);
      if (took.empty()) return;
      vehicles_changed = true;
      // (a little early counts: the fleet's own period is the tf period in realtime, and arrivals jitter)
      if (last_tf >= 0 && arrival - last_tf < 0.8 * options.tf_period_s) return;
      last_tf = arrival;
      if (wanted(kTransforms)) {
        server.publish(kTransforms, nanoseconds(f.header().stamp()), model.transforms(took).dump());
      }
    });
    drain(path, [&](const Path& p, double) { plans_changed = model.path(p) || plans_changed; });
    drain(trajectory, [&](const Trajectory& t, double) { plans_changed = model.trajectory(t) || plans_changed; });
    drain(status, [&](const Status& s, double) { vehicles_changed = model.status(s) || vehicles_changed; });
    drain(collision, [&](const CollisionEvent& c, double) { vehicles_changed = model.collision(c) || vehicles_changed; });
    if (lidar.feed) {
      drain(*lidar.feed, [&](const LidarScan& s, double) {
        if (!wanted(kScans)) return;
        const double t = s.header().stamp();
        const auto last = last_scan.find(s.agent_id());
        if (last != last_scan.end() && t - last->second < options.scan_period_s - 1e-9 && t >= last->second) return;
        if (auto cloud = model.pointCloud(s)) {
          last_scan[s.agent_id()] = t;
          server.publish(kScans, nanoseconds(t), cloud->dump());
        }
      });
    }
    drainRaw(ground_truth);
    drainRaw(pose);
    drainRaw(priority);
    drainRaw(control);
  }

  void publishScenes(bool plans) {
    const std::uint64_t now = nanoseconds(model.simTime());
    if (vehicles_changed && (wanted(kVehicleScene) || wanted(kSummary))) {
      if (wanted(kVehicleScene)) server.publish(kVehicleScene, now, model.vehicleScene().dump(), true);
      if (wanted(kSummary)) {
        server.publish(kSummary, now, model.summary().dump(-1, ' ', false, json::error_handler_t::replace), true);
      }
      vehicles_changed = false;
    }
    if (paused()) {
      model.takeLogs();  // what happened live meanwhile is not the recording's
      return;
    }
    for (const json& entry : model.takeLogs()) {
      server.publish(kEvents, now, entry.dump(-1, ' ', false, json::error_handler_t::replace));
    }
    if (plans && plans_changed && wanted(kPlanScene)) {
      server.publish(kPlanScene, now, model.planScene().dump(), true);
      plans_changed = false;
    }
    if (plans) {
      server.publishPerClient(kClient, now, [](const ClientStats& s) {
        return json{{"dropped", s.dropped}, {"queued", s.queued}, {"sent", s.sent}}.dump();
      });
    }
  }

  std::vector<Channel> channels = viewChannels();
};

ViewLink::ViewLink(const dds::DdsOptions& dds, FoxgloveServer& server, ViewOptions options)
    : impl_(std::make_unique<Impl>(dds, server, options)) {}

ViewLink::~ViewLink() = default;

void ViewLink::run(const std::atomic<bool>& stop, const std::function<bool()>& paused) {
  Impl& s = *impl_;
  s.paused_fn = paused;
  // Samples are taken in batches at most every kBatch: a ring per sample would cost more in wake-ups than in
  // work, and 10 ms is well inside the latency a viewer notices. Only swarm/fleet (20 Hz) and swarm/world ring.
  constexpr auto kBatch = std::chrono::milliseconds(10);
  auto next_scene = Steady::now();
  auto next_plan = Steady::now();
  auto next_subscriptions = Steady::now();
  while (!stop) {
    const auto started = Steady::now();
    if (started >= next_subscriptions) {
      s.refreshSubscriptions();
      next_subscriptions = started + std::chrono::milliseconds(50);
    }
    const bool now_paused = s.paused();
    if (s.was_paused && !now_paused) {  // back from a recording: the live scene again, whole
      if (s.model.hasWorld()) s.server.publish(kWorldScene, 0, s.model.worldScene().dump(), true);
      s.vehicles_changed = s.plans_changed = true;
      s.last_tf = -1.0;
    }
    s.was_paused = now_paused;
    const std::uint64_t rings = s.wakeup.rings();
    s.take();
    const auto now = Steady::now();
    if (now >= next_scene) {
      const bool plans = now >= next_plan;
      s.publishScenes(plans);
      next_scene = now + std::chrono::duration_cast<Steady::duration>(std::chrono::duration<double>(s.options.scene_period_s));
      if (plans) {
        next_plan = now + std::chrono::duration_cast<Steady::duration>(std::chrono::duration<double>(s.options.plan_period_s));
      }
    }
    s.server.flush();
    std::this_thread::sleep_until(started + kBatch);
    // Then at once if anything came since the take, else on the next arrival (or the next scene update).
    s.wakeup.waitFor([&] { return s.wakeup.rings() != rings; },
                     std::min(next_scene - Steady::now(), Steady::duration(std::chrono::milliseconds(50))));
  }
}

}  // namespace swarm::view
