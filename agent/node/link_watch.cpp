#include "agent/node/link_watch.hpp"

#include <algorithm>

namespace swarm::agent {
namespace {

long seconds(LinkWatch::Duration d) {
  return static_cast<long>(std::chrono::duration_cast<std::chrono::seconds>(d).count());
}

}  // namespace

LinkWatch::LinkWatch() : LinkWatch(Params{}) {}

LinkWatch::LinkWatch(Params params) : params_(params) {
  params_.max_doublings = std::clamp(params_.max_doublings, 0, 6);
}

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
  ever_clocked_ = true;
  world_doublings_ = 0;
}

LinkWatch::Verdict LinkWatch::check(Time now, const WorldView& world, const std::vector<PeerView>& peers) {
  Verdict v;
  const auto fired = [&](std::string why) {
    v.reconnect = true;
    v.why = std::move(why);
    world_doublings_ = std::min(world_doublings_ + 1, params_.max_doublings);
    return v;
  };
  if (world.discovered && world.clock_matched) {
    Time origin = std::max({connected_at_, *world.discovered, *world.clock_matched});
    if (last_clock_) origin = std::max(origin, *last_clock_);
    // Before the process's first clock ever, twice as long: a whole swarm may be authenticating at once.
    const int doublings = ever_clocked_ ? world_doublings_ : std::max(world_doublings_, 1);
    if (now - origin >= window(doublings)) {
      return fired("no clock for " + std::to_string(seconds(now - origin)) +
                   " s although the clock reader is matched and the world is on the domain: the world does not "
                   "hear this participant");
    }
  } else if (world.discovered) {
    const Time origin = std::max(connected_at_, *world.discovered);
    if (now - origin >= 3 * window(world_doublings_)) {
      return fired("the world is on the domain for " + std::to_string(seconds(now - origin)) +
                   " s and its clock writer never matched: its discovery of this participant does not complete");
    }
  }
  const bool world_hears_us = last_clock_ && now - *last_clock_ < params_.window;
  for (const PeerView& p : peers) {
    auto [it, first] = progress_.try_emplace(p.id, PeerProgress{p.received, now, 0});
    PeerProgress& g = it->second;
    const bool heard = p.received != g.received;
    // Not armed (nothing missing, or the world link down, whose rule comes first): the silence counts from later.
    if (first || heard || !p.behind || !world_hears_us) {
      g.received = p.received;
      g.since = now;
      if (heard || !p.behind) g.doublings = 0;
      continue;
    }
    if (!p.discovered) continue;
    const Time origin = std::max({g.since, connected_at_, *p.discovered});
    if (now - origin >= 2 * window(g.doublings)) {
      v.reconnect = true;
      v.why = "the world lists newer poses of agent " + std::to_string(p.id) + " than any that came here for " +
              std::to_string(seconds(now - origin)) + " s while it is on the domain: it does not hear this participant";
      g.doublings = std::min(g.doublings + 1, params_.max_doublings);
      return v;
    }
  }
  return v;
}

}  // namespace swarm::agent
