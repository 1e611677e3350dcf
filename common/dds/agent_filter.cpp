#include "common/dds/agent_filter.hpp"

#include <fastdds/dds/topic/IContentFilter.hpp>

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

namespace {

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnon-virtual-dtor"
class AgentFilter final : public fdds::IContentFilter {
 public:
  AgentFilter(std::set<std::uint32_t> ids, std::shared_ptr<RefusedIds> refused)
      : ids_(std::move(ids)), refused_(std::move(refused)) {}

  bool evaluate(const SerializedPayload& payload, const FilterSampleInfo&, const GUID_t&) const override {
    const auto id = serializedAgentId(payload.data, payload.length);
    if (!id) return true;  // not plain CDR: the reader's type support drops it and counts it as malformed
    if (ids_.count(*id) > 0) return true;
    refused_->add(*id);
    return false;
  }

 private:
  std::set<std::uint32_t> ids_;
  std::shared_ptr<RefusedIds> refused_;
};
#pragma GCC diagnostic pop

// Every filter of our class is an AgentFilter (create_content_filter makes them all).
void destroy(fdds::IContentFilter* filter) { delete static_cast<AgentFilter*>(filter); }

}  // namespace

std::string AgentFilterFactory::expressionFor(const std::vector<std::uint32_t>& ids,
                                              std::shared_ptr<RefusedIds> refused) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::uint64_t reader = ++next_;
  refused_[reader] = std::move(refused);
  std::string expression = std::to_string(reader) + " 0";
  for (std::uint32_t id : ids) expression += " " + std::to_string(id);
  return expression;
}

fdds::IContentFilterFactory::ReturnCode_t AgentFilterFactory::create_content_filter(
    const char* filter_class_name, const char*, const fdds::TopicDataType*, const char* filter_expression,
    const ParameterSeq&, fdds::IContentFilter*& filter_instance) {
  if (filter_class_name == nullptr || std::strcmp(filter_class_name, kAgentFilterClass) != 0 ||
      filter_expression == nullptr) {
    return ReturnCode_t::RETCODE_BAD_PARAMETER;
  }
  std::istringstream in(filter_expression);
  std::uint64_t reader = 0;
  if (!(in >> reader)) return ReturnCode_t::RETCODE_BAD_PARAMETER;
  std::set<std::uint32_t> ids;
  for (std::uint32_t id = 0; in >> id;) ids.insert(id);
  if (!in.eof()) return ReturnCode_t::RETCODE_BAD_PARAMETER;
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = refused_.find(reader);
  if (it == refused_.end()) return ReturnCode_t::RETCODE_BAD_PARAMETER;  // not one of expressionFor()'s
  // A filter made again for the same reader (a new expression) replaces the old one; the counts go on.
  destroy(filter_instance);
  filter_instance = new AgentFilter(std::move(ids), it->second);
  return ReturnCode_t::RETCODE_OK;
}

fdds::IContentFilterFactory::ReturnCode_t AgentFilterFactory::delete_content_filter(const char*,
                                                                                   fdds::IContentFilter* filter_instance) {
  destroy(filter_instance);
  return ReturnCode_t::RETCODE_OK;
}

}  // namespace swarm::dds
