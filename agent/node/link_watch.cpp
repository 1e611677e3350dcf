#include "agent/node/link_watch.hpp"

#include <algorithm>

namespace swarm::agent {
namespace {

long seconds(LinkWatch::Duration d) {
  return static_cast<long>(std::chrono::duration_cast<std::chrono::seconds>(d).count());
}

}  // namespace

LinkWatch::LinkWatch() : LinkWatch(Params{}) {}

LinkWatch::LinkWatch(Params params) : params_(params) {}

LinkWatch::Duration LinkWatch::windowFor(double lost_agent_timeout_s) {
  const auto twice = std::chrono::duration_cast<Duration>(std::chrono::duration<double>(2.0 * lost_agent_timeout_s));
  return std::max<Duration>(std::chrono::seconds(10), twice);
}

LinkWatch::Duration LinkWatch::window(int doublings) const { return params_.window * (1 << doublings); }

void LinkWatch::connected(Time now) {
  connected_at_ = now;
  last_clock_.reset();
}

void LinkWatch::clockArrived(Time now) {
  last_clock_ = now;
  world_doublings_ = 0;
}

LinkWatch::Verdict LinkWatch::check(Time now, const WorldView& world, const std::vector<PeerView>& peers) {
  Verdict v;
  if (world.discovered && world.clock_matched) {
    Time origin = std::max({connected_at_, *world.discovered, *world.clock_matched});
    if (last_clock_) origin = std::max(origin, *last_clock_);
    const Duration limit = window(world_doublings_);
    if (now - origin >= limit) {
      v.reconnect = true;
      v.why = "no clock for " + std::to_string(seconds(now - origin)) +
              " s although the clock reader is matched "
              "and the world is on the domain: the world does not hear this participant";
      world_doublings_ = std::min(world_doublings_ + 1, params_.max_doublings);
      return v;
    }
  }
  const bool world_hears_us = last_clock_ && now - *last_clock_ < params_.window;
  for (const PeerView& p : peers) {
    auto [it, first] = progress_.try_emplace(p.id, PeerProgress{p.received, now});
    PeerProgress& g = it->second;
    if (first || p.received != g.received || !p.behind) {
      g.received = p.received;
      g.since = now;
      if (p.id == last_peer_) peer_doublings_ = 0;
      continue;
    }
    if (!world_hears_us || !p.discovered) continue;
    const Time origin = std::max({g.since, connected_at_, *p.discovered});
    if (now - origin >= 2 * window(peer_doublings_)) {
      v.reconnect = true;
      v.why = "the world lists newer poses of agent " + std::to_string(p.id) + " than any that came here for " +
              std::to_string(seconds(now - origin)) + " s while it is on the domain: it does not hear this participant";
      last_peer_ = p.id;
      peer_doublings_ = std::min(peer_doublings_ + 1, params_.max_doublings);
      return v;
    }
  }
  return v;
}

}  // namespace swarm::agent
