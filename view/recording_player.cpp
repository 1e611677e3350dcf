#include "view/recording_player.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>

#include "common/dds/topics.hpp"
#include "common/record/mcap.hpp"
#include "view/view_link.hpp"

namespace swarm::view {
namespace {

using nlohmann::json;

enum class Kind { kWorld, kClock, kFleet, kGroundTruth, kPath, kTrajectory, kStatus, kCollision, kScan };

std::optional<Kind> kindOf(const std::string& topic) {
  static const std::map<std::string, Kind> kinds = {
      {"swarm/world", Kind::kWorld},   {"swarm/clock", Kind::kClock},
      {"swarm/fleet", Kind::kFleet},   {"swarm/ground_truth", Kind::kGroundTruth},
      {"swarm/path", Kind::kPath},     {"swarm/trajectory", Kind::kTrajectory},
      {"swarm/status", Kind::kStatus}, {"swarm/collision", Kind::kCollision},
      {"swarm/lidar", Kind::kScan}};
  const auto it = kinds.find(topic);
  return it == kinds.end() ? std::nullopt : std::optional<Kind>(it->second);
}

// The sim time a sample is about (its header's stamp; the world description's is 0).
template <class T>
std::optional<double> stampOf(const record::Bytes& cdr) {
  T sample;
  if (!dds::fromCdr(cdr, sample) || !std::isfinite(sample.header().stamp())) return std::nullopt;
  return sample.header().stamp();
}

std::optional<double> stampOf(Kind kind, const record::Bytes& cdr) {
  switch (kind) {
    case Kind::kWorld:
      return 0.0;
    case Kind::kClock:
      return stampOf<Clock>(cdr);
    case Kind::kFleet:
      return stampOf<FleetTruth>(cdr);
    case Kind::kGroundTruth:
      return stampOf<GroundTruth>(cdr);
    case Kind::kPath:
      return stampOf<Path>(cdr);
    case Kind::kTrajectory:
      return stampOf<Trajectory>(cdr);
    case Kind::kStatus:
      return stampOf<Status>(cdr);
    case Kind::kCollision:
      return stampOf<CollisionEvent>(cdr);
    case Kind::kScan:
      return stampOf<LidarScan>(cdr);
  }
  return std::nullopt;
}

std::optional<double> queryNumber(const std::string& query, const std::string& key) {
  std::size_t at = 0;
  while (at <= query.size()) {
    const std::size_t amp = std::min(query.find('&', at), query.size());
    const std::string kv = query.substr(at, amp - at);
    if (kv.rfind(key + "=", 0) == 0) {
      char* end = nullptr;
      const std::string v = kv.substr(key.size() + 1);
      const double x = std::strtod(v.c_str(), &end);
      if (end != v.c_str() && *end == '\0' && std::isfinite(x)) return x;
      return std::nullopt;
    }
    at = amp + 1;
  }
  return std::nullopt;
}

// The value of `key` in a query string, percent-decoded, with only letters, digits, ' ', '-', '_' and '.' kept
// (it names a file in messages), at most 80 characters; "" when absent.
std::string queryText(const std::string& query, const std::string& key) {
  std::size_t at = 0;
  while (at <= query.size()) {
    const std::size_t amp = std::min(query.find('&', at), query.size());
    if (query.compare(at, key.size() + 1, key + "=") == 0) {
      std::string out;
      for (std::size_t i = at + key.size() + 1; i < amp && out.size() < 80; ++i) {
        char c = query[i];
        if (c == '%' && i + 2 < amp && std::isxdigit(static_cast<unsigned char>(query[i + 1])) &&
            std::isxdigit(static_cast<unsigned char>(query[i + 2]))) {
          c = static_cast<char>(std::stoi(query.substr(i + 1, 2), nullptr, 16));
          i += 2;
        } else if (c == '+') {
          c = ' ';
        }
        if (std::isalnum(static_cast<unsigned char>(c)) || c == ' ' || c == '-' || c == '_' || c == '.') out += c;
      }
      return out;
    }
    at = amp + 1;
  }
  return "";
}

HttpReply reply(int status, const json& body) { return {status, "application/json", body.dump() + "\n"}; }

}  // namespace

struct RecordingPlayer::Entry {
  double stamp;
  Kind kind;
  std::uint32_t agent;
  double log_s;  // when the recorder received it (for the real-time factor) [s]
  record::Bytes cdr;
};

RecordingPlayer::RecordingPlayer(const std::string& path, std::string name) : name_(std::move(name)) {
  const record::McapReader reader(path);  // throws, naming the file
  const record::McapSummary& summary = reader.summary();
  if (!summary.complete) spdlog::warn("{}: {}; showing what is there", path, summary.problem);
  for (const record::McapAttachment& a : summary.attachments) {
    if (a.name == "scenario.yaml") scenario_.assign(a.data.begin(), a.data.end());
  }
  std::map<std::uint16_t, std::pair<Kind, std::uint32_t>> channels;
  for (const auto& [id, c] : summary.channels) {
    const auto kind = kindOf(c.topic);
    if (!kind) continue;
    std::uint32_t agent = 0;
    if (auto it = c.metadata.find("agent_id"); it != c.metadata.end())
      agent = static_cast<std::uint32_t>(std::atoll(it->second.c_str()));
    channels[id] = {*kind, agent};
    fleet_ = fleet_ || *kind == Kind::kFleet;
  }
  std::map<std::uint32_t, double> last_scan;  // sim time, by agent
  std::size_t undecodable = 0;
  reader.forEachMessage([&](const record::McapMessage& m) {
    const auto c = channels.find(m.channel_id);
    if (c == channels.end()) return;
    const auto [kind, agent] = c->second;
    if (kind == Kind::kGroundTruth && fleet_) return;  // the fleet moves the vehicles
    const auto stamp = stampOf(kind, m.data);
    if (!stamp) {
      ++undecodable;
      return;
    }
    if (kind == Kind::kScan) {  // one per vehicle per half second is what the page shows
      auto [it, fresh] = last_scan.emplace(agent, *stamp);
      if (!fresh && *stamp - it->second < 0.5 - 1e-9 && *stamp >= it->second) return;
      it->second = *stamp;
    }
    entries_.push_back({*stamp, kind, agent, 1e-9 * static_cast<double>(m.log_time), m.data});
  });
  if (undecodable > 0) spdlog::warn("{}: {} samples that do not decode were left out", path, undecodable);
  std::stable_sort(entries_.begin(), entries_.end(), [](const Entry& a, const Entry& b) { return a.stamp < b.stamp; });
  const bool has_world =
      std::any_of(entries_.begin(), entries_.end(), [](const Entry& e) { return e.kind == Kind::kWorld; });
  if (!has_world) throw std::runtime_error(path + ": no swarm/world sample: not a recording of a mission");
  for (const Entry& e : entries_) {
    if (e.kind == Kind::kClock || e.kind == Kind::kFleet || e.kind == Kind::kGroundTruth)
      end_ = std::max(end_, e.stamp);
  }
  start_ = 0.0;
}

RecordingPlayer::~RecordingPlayer() = default;

json RecordingPlayer::info() const {
  json j = {{"open", true}, {"name", name_}, {"start", start_}, {"end", end_}, {"time", std::max(time_, start_)}};
  return j;
}

void RecordingPlayer::feed(const Entry& e) {
  SceneModel& m = *model_;
  switch (e.kind) {
    case Kind::kWorld: {
      WorldDescription w;
      if (dds::fromCdr(e.cdr, w)) m.world(w);
      break;
    }
    case Kind::kClock: {
      Clock c;
      if (dds::fromCdr(e.cdr, c)) m.clock(c, e.log_s);
      break;
    }
    case Kind::kFleet: {
      FleetTruth f;
      if (dds::fromCdr(e.cdr, f)) m.fleet(f);
      break;
    }
    case Kind::kGroundTruth: {
      GroundTruth g;
      if (dds::fromCdr(e.cdr, g)) m.groundTruth(g);
      break;
    }
    case Kind::kPath: {
      Path p;
      if (dds::fromCdr(e.cdr, p)) m.path(p);
      break;
    }
    case Kind::kTrajectory: {
      Trajectory t;
      if (dds::fromCdr(e.cdr, t)) m.trajectory(t);
      break;
    }
    case Kind::kStatus: {
      Status s;
      if (dds::fromCdr(e.cdr, s)) m.status(s);
      break;
    }
    case Kind::kCollision: {
      CollisionEvent c;
      if (dds::fromCdr(e.cdr, c)) m.collision(c);
      break;
    }
    case Kind::kScan:
      break;  // drawn by seek()
  }
}

void RecordingPlayer::seek(double t, FoxgloveServer& server) {
  t = std::clamp(std::isfinite(t) ? t : start_, start_, end_);
  const bool back = !model_ || t < time_;
  if (back) {
    model_ = std::make_unique<SceneModel>();
    next_ = 0;
  }
  while (next_ < entries_.size() && entries_[next_].stamp <= t + 1e-9) feed(entries_[next_++]);
  time_ = t;
  SceneModel& m = *model_;
  const std::uint64_t ns = nanoseconds(t);
  if (back) server.publish(kWorldScene, 0, m.worldScene().dump(), true);
  server.publish(kVehicleScene, ns, m.vehicleScene().dump(), true);
  server.publish(kPlanScene, ns, m.planScene().dump(), true);
  server.publish(kTransforms, ns, m.transforms(m.agentIds()).dump());
  server.publish(kSummary, ns, m.summary().dump(-1, ' ', false, json::error_handler_t::replace), true);
  for (const json& entry : m.takeLogs())
    server.publish(kEvents, ns, entry.dump(-1, ' ', false, json::error_handler_t::replace));
  if (server.subscribed(kScans)) {
    std::map<std::uint32_t, const Entry*> newest;  // each vehicle's newest scan within the last second
    for (std::size_t i = next_; i-- > 0;) {
      const Entry& e = entries_[i];
      if (e.stamp < t - 1.0) break;
      if (e.kind == Kind::kScan && newest.count(e.agent) == 0) newest[e.agent] = &e;
    }
    for (const auto& [agent, e] : newest) {
      LidarScan s;
      if (!dds::fromCdr(e->cdr, s)) continue;
      if (auto cloud = m.pointCloud(s)) server.publish(kScans, nanoseconds(e->stamp), cloud->dump());
    }
  }
  server.broadcastTime(ns);
  server.flush();
}

void RecordingService::open(const std::string& path, const std::string& name) {
  auto player = std::make_unique<RecordingPlayer>(path, name);
  active_ = true;  // before anything of it goes out
  std::lock_guard<std::mutex> lock(mutex_);
  player_ = std::move(player);
  player_->seek(player_->start(), server_);
  spdlog::info("recording {} open: {:.2f} to {:.2f} s of sim time", name, player_->start(), player_->end());
}

bool RecordingService::active() const { return active_; }

HttpReply RecordingService::handle(const HttpRequest& r) {
  if (r.path == "/api/recording" && r.method == "GET") {
    std::lock_guard<std::mutex> lock(mutex_);
    return reply(200, player_ ? player_->info() : json{{"open", false}});
  }
  if (r.path == "/api/recording" && r.method == "POST") {
    if (r.body.empty()) return reply(400, {{"error", "the request's body must be the MCAP file"}});
    std::string name = queryText(r.query, "name");
    if (name.empty()) name = "recording.mcap";
    std::string path;
    try {
      path = spool_.path() + "/opened.mcap";
    } catch (const std::runtime_error& e) {
      return reply(500, {{"error", e.what()}});
    }
    {
      std::ofstream out(path, std::ios::binary | std::ios::trunc);
      out.write(r.body.data(), static_cast<std::streamsize>(r.body.size()));
      if (!out) return reply(500, {{"error", "could not write " + path}});
    }
    try {
      open(path, name);
    } catch (const std::exception& e) {
      std::string why = e.what();
      if (const auto at = why.find(path); at != std::string::npos) why.replace(at, path.size(), name);
      return reply(400, {{"error", why}});
    }
    std::lock_guard<std::mutex> lock(mutex_);
    return reply(200, player_->info());
  }
  if (r.path == "/api/recording/seek" && r.method == "GET") {
    const auto t = queryNumber(r.query, "t");
    if (!t) return reply(400, {{"error", "seek needs t=SECONDS (a finite number)"}});
    std::lock_guard<std::mutex> lock(mutex_);
    if (!player_) return reply(409, {{"error", "no recording is open"}});
    player_->seek(*t, server_);
    return reply(200, player_->info());
  }
  if (r.path == "/api/recording/close" && r.method == "POST") {
    std::lock_guard<std::mutex> lock(mutex_);
    player_.reset();
    active_ = false;
    return reply(200, {{"open", false}});
  }
  return reply(404, {{"error", "no such request: " + r.method + " " + r.path}});
}

}  // namespace swarm::view
