#include "agent/node/peer_samples.hpp"

namespace swarm::agent {

PeerSamples::PeerSamples(std::uint32_t id, int priority) : id_(id), priority_(priority) {}

std::string PeerSamples::missing(const ListedVersions& l) const {
  std::string out;
  auto check = [&](const char* topic, std::uint64_t have, std::uint64_t want) {
    if (have >= want) return;
    out += (out.empty() ? "" : ", ") + std::string(topic) + " " + std::to_string(have) + "/" + std::to_string(want);
  };
  check("pose", poses.received(), l.pose);
  check("path", paths.received(), l.path);
  check("trajectory", trajectories.received(), l.trajectory);
  check("priority", priorities.received(), l.priority);
  return out;
}

std::string PeerSamples::skipped(const ListedVersions& l) const {
  std::string out;
  auto check = [&](const char* topic, bool held, std::uint64_t want) {
    if (want == 0 || held) return;
    out += (out.empty() ? "" : ", ") + std::string(topic) + " " + std::to_string(want);
  };
  check("pose", poses.holds(l.pose), l.pose);
  check("path", paths.holds(l.path), l.path);
  check("trajectory", trajectories.holds(l.trajectory), l.trajectory);
  return out;
}

planning::PeerState PeerSamples::select(const ListedVersions& l, std::vector<planning::PriorityMessage>& messages) {
  planning::PeerState s;
  s.id = id_;
  s.live = l.live;
  if (const PoseSample* p = poses.at(l.pose)) {
    s.stamp = p->stamp;
    s.position = p->position;
    s.velocity = p->velocity;
    s.position_sigma = p->position_sigma;
    s.seq = poses.versionAt(l.pose);
  }
  if (const planning::SharedPath* p = paths.at(l.path)) {
    s.path = *p;
    const std::uint64_t v = paths.versionAt(l.path);
    if (v != path_selected_) priority_ = p->priority;  // a new path announces the priority it was planned at
    path_selected_ = v;
  }
  if (const planning::SharedTrajectory* t = trajectories.at(l.trajectory)) s.trajectory = *t;
  for (const planning::PriorityMessage* m : priorities.between(messages_handed_, l.priority)) {
    priority_ = m->level;
    messages.push_back(*m);
  }
  messages_handed_ = std::max(messages_handed_, l.priority);
  s.priority = priority_;
  poses.release(l.pose);
  paths.release(l.path);
  trajectories.release(l.trajectory);
  priorities.release(l.priority);
  return s;
}

planning::PeerState PeerSamples::selectNewest(bool live, std::vector<planning::PriorityMessage>& messages) {
  ListedVersions l;
  l.live = live;
  l.pose = poses.received();
  l.path = paths.received();
  l.trajectory = trajectories.received();
  l.priority = priorities.received();
  return select(l, messages);
}

}  // namespace swarm::agent
