#include "common/dds/agent_filter.hpp"

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace swarm::dds {
namespace {

namespace fdds = eprosima::fastdds::dds;

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnon-virtual-dtor"
class AgentIdFilter final : public fdds::IContentFilter {
 public:
  explicit AgentIdFilter(unsigned id) : id_(id) {}
  bool evaluate(const SerializedPayload& payload, const FilterSampleInfo&, const GUID_t&) const override {
    unsigned id = 0;
    // An encapsulation we cannot read passes: the receiving side checks the id again.
    if (!AgentIdFilterFactory::agentIdOf(payload.data, payload.length, id)) return true;
    return id == id_;
  }
  void setId(unsigned id) { id_ = id; }

 private:
  unsigned id_;
};
#pragma GCC diagnostic pop

bool parseId(const char* text, unsigned& id) {
  if (text == nullptr || *text == '\0') return false;
  errno = 0;
  char* end = nullptr;
  const unsigned long v = std::strtoul(text, &end, 10);
  if (*end != '\0' || errno != 0 || v > 0xffffffffUL) return false;
  id = static_cast<unsigned>(v);
  return true;
}

}  // namespace

bool AgentIdFilterFactory::agentIdOf(const unsigned char* data, unsigned length, unsigned& id) {
  if (data == nullptr || length < 8) return false;
  const unsigned encapsulation = (static_cast<unsigned>(data[0]) << 8) | data[1];
  unsigned offset = 0;
  switch (encapsulation) {
    case 0x0000: case 0x0001:  // CDR (XCDR1), big / little endian: no header (final and appendable types)
    case 0x0006: case 0x0007:  // PLAIN_CDR2
      offset = 4;
      break;
    case 0x0008: case 0x0009:  // DELIMITED_CDR2: a 4-byte DHEADER first
      offset = 8;
      break;
    default:
      return false;
  }
  if (length < offset + 4) return false;
  const bool little = (encapsulation & 1u) != 0;
  const unsigned char* p = data + offset;
  id = little ? (p[0] | (p[1] << 8) | (p[2] << 16) | (static_cast<unsigned>(p[3]) << 24))
              : ((static_cast<unsigned>(p[0]) << 24) | (p[1] << 16) | (p[2] << 8) | p[3]);
  return true;
}

AgentIdFilterFactory::ReturnCode_t AgentIdFilterFactory::create_content_filter(
    const char* filter_class_name, const char*, const fdds::TopicDataType*, const char* filter_expression,
    const ParameterSeq& filter_parameters, fdds::IContentFilter*& filter_instance) {
  if (filter_class_name == nullptr || std::strcmp(filter_class_name, kAgentFilterClass) != 0) {
    return ReturnCode_t::RETCODE_BAD_PARAMETER;
  }
  unsigned id = 0;
  if (filter_parameters.length() != 1 || !parseId(filter_parameters[0], id)) {
    return ReturnCode_t::RETCODE_BAD_PARAMETER;
  }
  if (filter_instance != nullptr && filter_expression == nullptr) {  // parameters changed on an existing filter
    static_cast<AgentIdFilter*>(filter_instance)->setId(id);
    return ReturnCode_t::RETCODE_OK;
  }
  if (filter_instance != nullptr) delete static_cast<AgentIdFilter*>(filter_instance);
  filter_instance = new AgentIdFilter(id);
  return ReturnCode_t::RETCODE_OK;
}

AgentIdFilterFactory::ReturnCode_t AgentIdFilterFactory::delete_content_filter(const char*,
                                                                               fdds::IContentFilter* filter_instance) {
  delete static_cast<AgentIdFilter*>(filter_instance);
  return ReturnCode_t::RETCODE_OK;
}

}  // namespace swarm::dds
