#pragma once
// The remote processes (participants, by GUID prefix) that one reader or writer is matched with right now, kept
// from its matched callbacks: Fast DDS 2.9 answers get_matched_publications / get_matched_subscriptions with
// RETCODE_UNSUPPORTED. Fed on the middleware's threads, read on the caller's.

#include <fastdds/rtps/common/Guid.h>
#include <fastdds/rtps/common/InstanceHandle.h>

#include <map>
#include <mutex>

namespace swarm::dds {

class MatchedProcesses {
 public:
  // A matched callback: `change` is the status's current_count_change (+1 a match, -1 an unmatch) of the
  // endpoint `handle` (its last_publication_handle / last_subscription_handle).
  void changed(const eprosima::fastrtps::rtps::InstanceHandle_t& handle, int change) {
    if (change == 0) return;
    const auto process = eprosima::fastrtps::rtps::iHandle2GUID(handle).guidPrefix;
    std::lock_guard<std::mutex> lock(mutex_);
    int& n = endpoints_[process];
    n += change;
    if (n <= 0) endpoints_.erase(process);
  }
  // Whether an endpoint of that process is matched.
  bool has(const eprosima::fastrtps::rtps::GuidPrefix_t& process) const {
    std::lock_guard<std::mutex> lock(mutex_);
    return endpoints_.count(process) > 0;
  }

 private:
  mutable std::mutex mutex_;
  std::map<eprosima::fastrtps::rtps::GuidPrefix_t, int> endpoints_;  // matched endpoints by process
};

}  // namespace swarm::dds
