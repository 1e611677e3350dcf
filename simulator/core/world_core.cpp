#include "simulator/core/world_core.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>
#include <utility>

#include "common/dds/convert.hpp"
#include "simulator/core/command_check.hpp"

namespace swarm::sim {
namespace {

// A status sample's timing statistics, checked: finite, non-negative, and a histogram that adds up.
bool timing(const StageTiming& in, TimingStats& out) {
  if (!std::isfinite(in.total_ms()) || !std::isfinite(in.max_ms()) || in.total_ms() < 0 || in.max_ms() < 0) {
    return false;
  }
  std::uint64_t sum = 0;
  std::array<std::uint32_t, TimingStats::kBins> bins{};
  for (std::size_t i = 0; i < bins.size(); ++i) {
    bins[i] = in.histogram()[i];
    sum += bins[i];
  }
  if (sum != in.count()) return false;
  out = TimingStats::fromParts(in.count(), in.total_ms(), in.max_ms(), bins);
  return true;
}

// What is wrong with the list of peers `field` in agent `self`'s status ("" when nothing): each a known agent
// of the scenario but the sender, ascending, none twice.
std::string peersProblem(const char* field, const std::vector<std::uint32_t>& ids, std::uint32_t self,
                         const Scenario& sc) {
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const bool known = std::any_of(sc.agents.begin(), sc.agents.end(), [&](const auto& a) { return a.id == ids[i]; });
    if (!known || ids[i] == self) return std::string(field) + " names agent " + std::to_string(ids[i]) + ", not a peer";
    if (i > 0 && ids[i] <= ids[i - 1]) return std::string(field) + " is not ascending";
  }
  return "";
}

// Whether a status's detail is printable ASCII (as every agent writes it), so that it can go into JSON as it is.
bool printable(const std::string& text) {
  return std::all_of(text.begin(), text.end(), [](char c) { return c >= 0x20 && c < 0x7f; });
}

const char* kindName(ContactEpisode::Kind k) {
  switch (k) {
    case ContactEpisode::Kind::kVehicle:
      return "inter_agent";
    case ContactEpisode::Kind::kGround:
      return "ground";
    case ContactEpisode::Kind::kObstacle:
      return "obstacle";
  }
  return "obstacle";
}

VehicleCommand vehicleCommand(const ControlCommand& c) {
  VehicleCommand v;
  v.rotor_speed = c.rotor_speed();
  v.armed = c.armed();
  if (c.kind() == COMMAND_SETPOINT) {
    const Setpoint& p = c.setpoint();
    control::Reference r;
    r.position = dds::toEigen(p.position());
    r.velocity = dds::toEigen(p.velocity());
    r.acceleration = dds::toEigen(p.acceleration());
    r.jerk = dds::toEigen(p.jerk());
    r.yaw = p.yaw();
    r.yaw_rate = p.yaw_rate();
    v.setpoint = VehicleCommand::Setpoint{p.time(), r};
  }
  return v;
}

}  // namespace

WorldCore::WorldCore(const Scenario& sc, const WorldCoreOptions& options, WorldObserver* observer,
                     const ResumePoint* resume)
    : sc_(sc),
      options_(options),
      observer_(observer),
      timeout_s_(options.timeout_s > 0 ? options.timeout_s : sc.mission.timeout_s),
      sim_(sc),
      recorder_(sc),
      slots_(sc.agents.size()),
      scans_(sc.agents.size()) {
  if (resume != nullptr) {
    if (resume->log.ticks.empty()) throw std::invalid_argument("a resume point needs at least one complete tick");
    for (const LoggedTick& t : resume->log.ticks) recorder_.record(t.t, t.states);
    for (const nlohmann::json& j : resume->events) {
      const std::string kind = j.value("kind", "");
      if (kind == "obstacle" || kind == "ground" || kind == "inter_agent") {
        ContactEpisode e;
        e.kind = kind == "inter_agent"
                     ? ContactEpisode::Kind::kVehicle
                     : (kind == "ground" ? ContactEpisode::Kind::kGround : ContactEpisode::Kind::kObstacle);
        e.vehicle = j.value("agent", 0u);
        e.other_vehicle = j.value("other_agent", 0u);
        recorder_.collision(e);
      }
      if (kind == "restarted") restarted_.push_back(j.value("agent", 0u));
      events_.push_back(j);
    }
    const LoggedTick& last = resume->log.ticks.back();
    sim_.resumeAt(last.tick, last.states);
    start_tick_ = last.tick;
    for (std::size_t i = 0; i < slots_.size(); ++i) slots_[i].lost = last.states[i].mode == VehicleMode::kLost;
    spdlog::warn("resuming mission '{}' at t={:.2f} s (tick {})", sc_.name, last.t, last.tick);
    event({{"t", sim_.time()}, {"kind", "world_resumed"}});
  }
  castScansIfDue();
}

void WorldCore::event(nlohmann::json j) {
  if (observer_ != nullptr) observer_->event(j);
  events_.push_back(std::move(j));
}

void WorldCore::refuse(std::uint32_t id, const std::string& reason) {
  recorder_.rejectedCommand(sim_.indexOf(id) >= 0 ? id : 0, reason);
  const std::uint64_t n = recorder_.rejectedTotal();
  if (n <= 10 || n % 1000 == 0) spdlog::warn("rejected swarm/control sample #{} from agent {}: {}", n, id, reason);
}

void WorldCore::declareLost(std::size_t i) {
  slots_[i].lost = true;
  sim_.declareLost(i);
}

void WorldCore::command(const CommandIn& in) {
  const ControlCommand& c = in.sample;
  const int index = sim_.indexOf(c.agent_id());
  if (index < 0) {
    refuse(c.agent_id(), "unknown agent id");
    return;
  }
  const auto i = static_cast<std::size_t>(index);
  Slot& s = slots_[i];
  if (in.owners > s.owner) {
    s.speaker = in.writer;
    if (s.owner > 0) takenOver(i);
    s.owner = in.owners;
  }
  // A non-finite rotor speed or setpoint from the agent that owns the id (it joined and its writer holds the
  // id, so no other process's sample gets here) is the agent's fault, not a sample to skip: its vehicle flies
  // the failsafe at once and leaves the mission.
  if (s.joined && !s.lost && !in.writer_gone && c.header().seq() > s.last_seq && !finiteCommand(c)) {
    const char* what = c.kind() == COMMAND_SETPOINT ? "setpoint" : "rotor speed";
    spdlog::error("agent {} commanded a non-finite {} at tick {}: a fault, its vehicle goes to failsafe", c.agent_id(),
                  what, sim_.tick());
    refuse(c.agent_id(), std::string("non-finite ") + what + " (a fault: the vehicle went to failsafe)");
    declareLost(i);
    return;
  }
  std::string why = commandProblem(c, sc_.vehicle.rotor_speed_max);
  if (why.empty() && c.header().seq() <= s.last_seq) why = "sequence number not newer than the last one";
  if (why.empty() && c.tick() > sim_.tick()) why = "answers a tick that has not happened";
  if (!why.empty()) {
    refuse(c.agent_id(), why);
    return;
  }
  s.last_seq = c.header().seq();
  s.listed.path_version = c.path_version();
  s.listed.trajectory_version = c.trajectory_version();
  s.listed.priority_version = c.priority_version();
  s.listed.status_version = c.status_version();
  s.listed.pose_seq = c.pose_seq();
  if (c.tick() == start_tick_) s.joined = true;
  applyStatuses();
  if (options_.lockstep && c.tick() != sim_.tick()) return;  // a stale answer to an earlier tick
  s.has_command = true;
  s.command_stamp = c.header().stamp();
  s.command = vehicleCommand(c);
}

// A new process speaks for agent i (its previous one is gone: it left, or its lease expired): a restart. Its
// numbering starts again, and its vehicle is handed back to it once the failsafe has landed it.
void WorldCore::takenOver(std::size_t i) {
  Slot& s = slots_[i];
  const std::uint32_t id = sc_.agents[i].id;
  spdlog::warn(
      "agent {}: a new participant (a restarted process, or a reconnected one) took over the id at t={:.2f} s "
      "(the previous one is gone); {}",
      id, sim_.time(),
      sim_.inMission(i) ? "it flies the vehicle from here"
                        : "its vehicle is handed back to it once the failsafe has landed it");
  s.last_seq = 0;
  s.status_seen = 0;
  s.listed.status_version = 0;
  // The new participant's statuses count from here on (they may have come before its first command: a
  // reconnected one writes its last status again at once); the old one's never will.
  s.pending_status.erase(std::remove_if(s.pending_status.begin(), s.pending_status.end(),
                                        [&](const PendingStatus& p) { return p.writer != *s.speaker; }),
                         s.pending_status.end());
  s.done = false;
  s.rejoining = true;
  event({{"t", sim_.time()}, {"kind", "restarted"}, {"agent", id}});
  if (std::find(restarted_.begin(), restarted_.end(), id) == restarted_.end()) restarted_.push_back(id);
}

void WorldCore::status(const StatusIn& in) {
  constexpr std::size_t kMaxPending = 256;
  const int index = sim_.indexOf(in.sample.agent_id());
  if (index < 0) {
    spdlog::warn("swarm/status from unknown agent {} ignored", in.sample.agent_id());
    return;
  }
  auto& pending = slots_[static_cast<std::size_t>(index)].pending_status;
  pending.push_back({in.writer, in.sample});
  if (pending.size() > kMaxPending) pending.erase(pending.begin());
  applyStatuses();
}

// Status samples take effect in lockstep only up to the version the agent's last accepted command announced,
// so that the mission's end never depends on when a later sample happens to arrive. Only the statuses of the
// participant whose commands the world takes count: another one's wait (a new participant of the agent before
// its first command), or never count (an old or a foreign one; at most kMaxPending).
void WorldCore::applyStatuses() {
  for (Slot& slot : slots_) {
    auto& pending = slot.pending_status;
    if (pending.empty()) continue;
    std::stable_sort(pending.begin(), pending.end(), [](const PendingStatus& a, const PendingStatus& b) {
      return a.status.version() < b.status.version();
    });
    std::vector<PendingStatus> waiting;
    for (PendingStatus& p : pending) {
      const Status& st = p.status;
      if (!slot.speaker || p.writer != *slot.speaker ||
          (options_.lockstep && st.version() > slot.listed.status_version)) {
        waiting.push_back(std::move(p));
        continue;
      }
      if (st.version() <= slot.status_seen) continue;  // an older sample arriving late
      AgentPlanning planning;
      if (!timing(st.mapping(), planning.mapping) || !timing(st.frontend(), planning.frontend) ||
          !timing(st.backend(), planning.backend)) {
        spdlog::warn("swarm/status of agent {} has inconsistent timing statistics; ignored", st.agent_id());
        continue;
      }
      std::string why = peersProblem("peers_down", st.peers_down(), st.agent_id(), sc_);
      if (why.empty()) why = peersProblem("peers_off_trajectory", st.peers_off_trajectory(), st.agent_id(), sc_);
      if (why.empty() && dds::agentStateName(st.state()) == nullptr) {
        why = "state " + std::to_string(static_cast<int>(st.state())) + " is not an AgentState";
      }
      if (why.empty() && !printable(st.detail().to_string())) why = "detail is not printable ASCII";
      if (!why.empty()) {
        spdlog::warn("swarm/status of agent {}: {}; ignored", st.agent_id(), why);
        continue;
      }
      peersSeen(slot, st);
      if (st.state() != slot.state) {  // (not every change of detail: a planner's reasons change often)
        slot.state = st.state();
        event({{"t", sim_.time()},
               {"kind", "agent_state"},
               {"agent", st.agent_id()},
               {"state", dds::agentStateName(st.state())},
               {"detail", st.detail().to_string()}});
      }
      slot.status_seen = st.version();
      recorder_.planning(st.agent_id(), planning);
      recorder_.agentDrops(st.agent_id(),
                           {st.rejected_samples(), st.overflowed_samples(), st.refused_writes(), st.reconnects()});
      slot.done = st.goal_reached() && (st.state() == AGENT_GOAL_REACHED || st.state() == AGENT_LANDED);
    }
    pending = std::move(waiting);
  }
}

// Every peer an agent newly counts out, or newly finds off its trajectory, is an event (KIND_seen): when the
// world learnt that this agent keeps clear of it; and so is every peer it no longer does (KIND_cleared): when it
// takes that peer's samples as they come again.
void WorldCore::peersSeen(Slot& slot, const Status& st) {
  const auto changed = [&](const std::vector<std::uint32_t>& now, std::vector<std::uint32_t>& before,
                           const std::string& kind) {
    const auto note = [&](const std::vector<std::uint32_t>& in, const std::vector<std::uint32_t>& absent_from,
                          const char* what) {
      for (const std::uint32_t peer : in) {
        if (!std::binary_search(absent_from.begin(), absent_from.end(), peer)) {
          event({{"t", sim_.time()}, {"kind", kind + what}, {"agent", st.agent_id()}, {"peer", peer}});
        }
      }
    };
    note(now, before, "_seen");
    note(before, now, "_cleared");
    before = now;
  };
  changed(st.peers_down(), slot.peers_down, "peer_down");
  changed(st.peers_off_trajectory(), slot.peers_off, "peer_off_trajectory");
}

bool WorldCore::participantGone(std::uint32_t id) {
  const int index = sim_.indexOf(id);
  if (index < 0 || !slots_[static_cast<std::size_t>(index)].joined) return false;
  spdlog::warn("agent {} answered, but its participant is gone: waiting for it to answer again", id);
  slots_[static_cast<std::size_t>(index)].joined = false;
  return true;
}

bool WorldCore::allJoined() const { return notJoined().empty(); }

std::vector<std::uint32_t> WorldCore::notJoined() const {
  std::vector<std::uint32_t> ids;
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    if (!slots_[i].joined && waitingOn(i)) ids.push_back(sc_.agents[i].id);
  }
  return ids;
}

WorldCore::Missing WorldCore::missing() const {
  Missing m;
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    if (!waitingOn(i)) continue;
    m.commands += !slots_[i].has_command;
    m.statuses += slots_[i].has_command && slots_[i].status_seen < slots_[i].listed.status_version;
  }
  return m;
}

std::vector<std::uint32_t> WorldCore::answersOverdue() {
  std::vector<std::uint32_t> lost;
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    const Slot& s = slots_[i];
    if (waitingOn(i) && (!s.has_command || s.status_seen < s.listed.status_version)) {
      spdlog::warn("agent {} silent for {} s at tick {}: declared lost, its vehicle goes to failsafe", sc_.agents[i].id,
                   sc_.world.lost_agent_timeout_s, sim_.tick());
      declareLost(i);
      lost.push_back(sc_.agents[i].id);
    }
  }
  return lost;
}

// At the start of a tick (a deterministic point): vehicles of restarted agents that the failsafe has landed
// rejoin the mission.
void WorldCore::handBackRestarted() {
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    Slot& s = slots_[i];
    if (!s.rejoining) continue;
    if (sim_.state(i).mode == VehicleMode::kCrashed || sim_.inMission(i)) {
      s.rejoining = false;  // nothing to hand back: crashed for good, or still in the agent's hands
      continue;
    }
    if (!sim_.handBack(i)) continue;  // the failsafe is still flying it
    s.rejoining = false;
    s.lost = false;
    spdlog::warn("agent {}: its vehicle is handed back at t={:.2f} s and rejoins the mission", sc_.agents[i].id,
                 sim_.time());
    event({{"t", sim_.time()}, {"kind", "handed_back"}, {"agent", sc_.agents[i].id}});
  }
}

WorldCore::StepResult WorldCore::step() {
  handBackRestarted();
  // Each command is applied once; the world holds the vehicle's last rotor command until the next one.
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    if (slots_[i].has_command) {
      sim_.command(i, slots_[i].command);
      slots_[i].applied_stamp = slots_[i].command_stamp;
    }
    slots_[i].has_command = false;
  }
  StepResult result;
  result.collisions = sim_.advance();
  for (const ContactEpisode& e : result.collisions) collision(e);
  std::vector<VehicleState> states;
  states.reserve(sim_.vehicleCount());
  for (std::size_t i = 0; i < sim_.vehicleCount(); ++i) states.push_back(sim_.state(i));
  recorder_.record(sim_.time(), states);
  if (observer_ != nullptr) observer_->tickRecorded(sim_.time(), states);
  result.end = ended();
  if (!result.end) castScansIfDue();
  return result;
}

std::optional<WorldCore::End> WorldCore::ended() const {
  bool any_in_mission = false;
  bool all_done = true;
  std::size_t left = 0;  // vehicles out of the mission (failsafe, lost)
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    if (!sim_.inMission(i)) {
      ++left;
      continue;
    }
    any_in_mission = true;
    all_done = all_done && recorder_.reached(sc_.agents[i].id) && slots_[i].done;
  }
  if (all_done) {
    if (!any_in_mission) return End{"no vehicle is left in the mission", false};
    if (left == 0) return End{"every vehicle reached its goal", false};
    return End{"every vehicle still in the mission reached its goal; " + std::to_string(left) + " left it", false};
  }
  if (sim_.time() >= timeout_s_ - 1e-9) return End{"timeout", true};
  return std::nullopt;
}

void WorldCore::collision(const ContactEpisode& e) {
  recorder_.collision(e);
  const char* kind = kindName(e.kind);
  nlohmann::json j = {{"t", sim_.time()},
                      {"kind", kind},
                      {"agent", e.vehicle},
                      {"position", {e.position.x(), e.position.y(), e.position.z()}},
                      {"relative_speed_mps", e.relative_speed}};
  if (e.kind == ContactEpisode::Kind::kVehicle) j["other_agent"] = e.other_vehicle;
  if (e.kind == ContactEpisode::Kind::kObstacle) j["obstacle"] = sc_.obstacles[e.obstacle_index].describe();
  if (e.kind == ContactEpisode::Kind::kObstacle) j["obstacle_index"] = e.obstacle_index;
  event(j);
  spdlog::warn("collision at t={:.2f} s: agent {} {} ({:.2f} m/s)", sim_.time(), e.vehicle, kind, e.relative_speed);
}

void WorldCore::castScansIfDue() {
  if (!sim_.scanDue()) return;
  for (std::size_t i = 0; i < sim_.vehicleCount(); ++i) {
    if (sim_.state(i).mode == VehicleMode::kCrashed) continue;
    sim_.scan(i, scans_[i]);
    fresh_scans_.push_back(i);
  }
}

std::vector<std::size_t> WorldCore::takeFreshScans() { return std::exchange(fresh_scans_, {}); }

std::vector<AgentListing> WorldCore::listing() const {
  std::vector<AgentListing> out;
  out.reserve(slots_.size());
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    AgentListing a = slots_[i].listed;
    a.id = sc_.agents[i].id;
    a.live = waitingOn(i);
    a.scan_seq = scans_[i].seq;
    out.push_back(a);
  }
  return out;
}

nlohmann::json WorldCore::report(MissionRecorder::Context ctx) const {
  ctx.lost_agents.clear();
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    if (slots_[i].lost) ctx.lost_agents.push_back(sc_.agents[i].id);
  }
  ctx.restarted_agents = restarted_;
  nlohmann::json report = recorder_.report(ctx);
  report["events"] = events_;
  return report;
}

ResumePoint readResumePoint(const std::string& gt_path, const std::string& events_path, const Scenario& sc) {
  ResumePoint point;
  point.log = readGroundTruthLog(gt_path, sc);
  if (point.log.ticks.empty()) {
    throw std::invalid_argument(gt_path + ": no complete tick to resume from (start the mission afresh)");
  }
  std::ifstream events(events_path);
  std::string line;
  for (int number = 1; std::getline(events, line); ++number) {
    if (line.empty()) continue;
    nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.is_object() || !j.contains("kind") || !j["kind"].is_string()) {
      throw std::invalid_argument(events_path + ":" + std::to_string(number) + ": not an event");
    }
    // Every event but a resume names its agent (a world resumed twice reads its own "world_resumed").
    if (j["kind"] != "world_resumed" && !(j.contains("agent") && j["agent"].is_number_unsigned())) {
      throw std::invalid_argument(events_path + ":" + std::to_string(number) + ": a " + j["kind"].get<std::string>() +
                                  " event without its agent");
    }
    point.events.push_back(std::move(j));
  }
  return point;
}

}  // namespace swarm::sim
