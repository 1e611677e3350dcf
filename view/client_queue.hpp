#pragma once
// One viewer's outgoing frames: a bounded queue that drops the oldest frame when it is full, and counts what it
// dropped. A slow client (a browser tab in the background, a far link) then loses old samples instead of
// holding the bridge's memory or its loop; the swarm never waits for a viewer in any case (the bridge reads
// best effort).

#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>
#include <utility>

namespace swarm::view {

struct Frame {
  std::string bytes;
  bool binary = true;  // false: a JSON text frame (the protocol's control messages)
};

class ClientQueue {
 public:
  explicit ClientQueue(std::size_t capacity) : capacity_(capacity < 1 ? 1 : capacity) {}

  void push(Frame frame) {
    if (frames_.size() >= capacity_) {
      frames_.pop_front();
      ++dropped_;
    }
    frames_.push_back(std::move(frame));
  }
  bool empty() const { return frames_.empty(); }
  std::size_t size() const { return frames_.size(); }
  Frame pop() {
    Frame f = std::move(frames_.front());
    frames_.pop_front();
    ++sent_;
    return f;
  }
  std::uint64_t dropped() const { return dropped_; }
  std::uint64_t sent() const { return sent_; }

 private:
  std::size_t capacity_;
  std::deque<Frame> frames_;
  std::uint64_t dropped_ = 0, sent_ = 0;
};

}  // namespace swarm::view
