#include "tests/support/test_domain.hpp"

#include "common/dds/options.hpp"

namespace swarm::test {

int claimDomain() {
  static const int claimed = dds::claimFreeDomain(100, 199);
  return claimed;
}

std::string dataPath(const std::string& relative) { return std::string(SKYSWARM_TEST_DATA_DIR) + "/" + relative; }

std::string binPath(const std::string& name) { return std::string(SKYSWARM_BIN_DIR) + "/" + name; }

}  // namespace swarm::test
