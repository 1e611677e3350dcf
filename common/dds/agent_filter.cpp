#include "common/dds/agent_filter.hpp"

#include <fastdds/dds/topic/IContentFilter.hpp>

#include <cmath>
#include <cstring>
#include <set>
#include <sstream>

namespace swarm::dds {

namespace fdds = eprosima::fastdds::dds;

void RefusedIds::add(std::uint32_t id) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++counts_[id];
}

std::map<std::uint32_t, std::uint64_t> RefusedIds::counts() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counts_;
}

std::optional<std::uint32_t> serializedAgentId(const unsigned char* data, std::size_t length) {
  // Encapsulation: 0x00 0x00 big-endian CDR, 0x00 0x01 little-endian CDR; two option bytes; then the data.
  if (data == nullptr || length < 8 || data[0] != 0x00 || data[1] > 0x01) return std::nullopt;
  const unsigned char* b = data + 4;
  if (data[1] == 0x01) return std::uint32_t{b[0]} | std::uint32_t{b[1]} << 8 | std::uint32_t{b[2]} << 16 | std::uint32_t{b[3]} << 24;
  return std::uint32_t{b[3]} | std::uint32_t{b[2]} << 8 | std::uint32_t{b[1]} << 16 | std::uint32_t{b[0]} << 24;
}

std::optional<double> serializedStamp(const unsigned char* data, std::size_t length) {
  // After the agent id (4 bytes) and padding, the stamp: a double, 8-aligned from the start of the data.
  if (data == nullptr || length < 4 + 16 || data[0] != 0x00 || data[1] > 0x01) return std::nullopt;
  const unsigned char* b = data + 4 + 8;
  std::uint64_t bits = 0;
  for (int i = 0; i < 8; ++i) bits |= std::uint64_t{b[data[1] == 0x01 ? i : 7 - i]} << (8 * i);
  double stamp = 0.0;
  std::memcpy(&stamp, &bits, sizeof stamp);
  return stamp;
}

namespace {

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnon-virtual-dtor"
class AgentFilter final : public fdds::IContentFilter {
 public:
  AgentFilter(std::set<std::uint32_t> ids, std::shared_ptr<RefusedIds> refused, double min_interval)
      : ids_(std::move(ids)), refused_(std::move(refused)), min_interval_(min_interval) {}

  bool evaluate(const SerializedPayload& payload, const FilterSampleInfo&, const GUID_t&) const override {
    const auto id = serializedAgentId(payload.data, payload.length);
    if (!id) return true;  // not plain CDR: the reader's type support drops it and counts it as malformed
    if (!ids_.empty() && ids_.count(*id) == 0) {
      refused_->add(*id);
      return false;
    }
    return min_interval_ <= 0.0 || due(*id, serializedStamp(payload.data, payload.length));
  }

 private:
  // Whether a sample of `id` stamped `stamp` comes an interval after the last one passed (or before it: a new
  // mission on the domain). Fast DDS may evaluate on several receive threads.
  bool due(std::uint32_t id, std::optional<double> stamp) const {
    if (!stamp || !std::isfinite(*stamp)) return true;  // the reader's own checks refuse it
    std::lock_guard<std::mutex> lock(mutex_);
    const auto [it, first] = last_.try_emplace(id, *stamp);
    if (first) return true;
    if (*stamp - it->second < min_interval_ - 1e-9 && *stamp >= it->second) return false;
    it->second = *stamp;
    return true;
  }

  std::set<std::uint32_t> ids_;  // empty: every id
  std::shared_ptr<RefusedIds> refused_;
  double min_interval_;
  mutable std::mutex mutex_;
  mutable std::map<std::uint32_t, double> last_;  // stamp of the last sample passed, by agent id
};
#pragma GCC diagnostic pop

// Every filter of our class is an AgentFilter (create_content_filter makes them all).
void destroy(fdds::IContentFilter* filter) { delete static_cast<AgentFilter*>(filter); }

}  // namespace

std::string AgentFilterFactory::expressionFor(const std::vector<std::uint32_t>& ids,
                                              std::shared_ptr<RefusedIds> refused, double min_interval_s) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::uint64_t reader = ++next_;
  refused_[reader] = std::move(refused);
  std::ostringstream expression;
  expression.precision(17);
  expression << std::hex << nonce_ << std::dec << '-' << reader << ' ' << min_interval_s;
  if (!ids.empty()) expression << " 0";
  for (std::uint32_t id : ids) expression << ' ' << id;
  return expression.str();
}

fdds::IContentFilterFactory::ReturnCode_t AgentFilterFactory::create_content_filter(
    const char* filter_class_name, const char*, const fdds::TopicDataType*, const char* filter_expression,
    const ParameterSeq&, fdds::IContentFilter*& filter_instance) {
  if (filter_class_name == nullptr || std::strcmp(filter_class_name, kAgentFilterClass) != 0 ||
      filter_expression == nullptr) {
    return ReturnCode_t::RETCODE_BAD_PARAMETER;
  }
  std::istringstream in(filter_expression);
  std::uint64_t nonce = 0, reader = 0;
  char dash = 0;
  double min_interval = 0.0;
  if (!(in >> std::hex >> nonce >> std::dec >> dash >> reader >> min_interval) || dash != '-' ||
      !std::isfinite(min_interval)) {
    return ReturnCode_t::RETCODE_BAD_PARAMETER;
  }
  // Another participant's reader: a writer asked to filter for it on the writer's side (Fast DDS asks the
  // writer's participant when it registered the same class) declines, so that every filter runs in its reader.
  if (nonce != nonce_) return ReturnCode_t::RETCODE_BAD_PARAMETER;
  std::set<std::uint32_t> ids;
  for (std::uint32_t id = 0; in >> id;) ids.insert(id);
  if (!in.eof()) return ReturnCode_t::RETCODE_BAD_PARAMETER;
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = refused_.find(reader);
  if (it == refused_.end()) return ReturnCode_t::RETCODE_BAD_PARAMETER;  // not one of expressionFor()'s
  // A filter made again for the same reader (a new expression) replaces the old one; the counts go on.
  destroy(filter_instance);
  filter_instance = new AgentFilter(std::move(ids), it->second, min_interval);
  return ReturnCode_t::RETCODE_OK;
}

fdds::IContentFilterFactory::ReturnCode_t AgentFilterFactory::delete_content_filter(const char*,
                                                                                   fdds::IContentFilter* filter_instance) {
  destroy(filter_instance);
  return ReturnCode_t::RETCODE_OK;
}

}  // namespace swarm::dds
