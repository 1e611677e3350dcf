// Another vendor sees our endpoints: Cyclone DDS 0.10 discovers a Fast DDS writer of swarm/pose with its type
// name (docs/dependencies.md: when Fast DDS announces type information, Cyclone drops every endpoint as "invalid
// qos/parameters"; the participant turns the announcement off and keeps the type objects). Payloads of our
// @appendable types do not cross between these two versions, and the test pins down why: Fast DDS 2.9
// (fastddsgen 2.3) encodes them in XCDR1, Cyclone 0.10 reads appendable types in XCDR2 only and refuses
// an XCDR1 reader ("bad parameter"), so its reader reports the data-representation policy as incompatible.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "common/core/process.hpp"
#include "common/dds/writer.hpp"
#include "tests/support/test_domain.hpp"

namespace swarm {
namespace {

using namespace std::chrono_literals;

TEST(Interop, CycloneDdsDiscoversFastDdsEndpointsWithTheirTypes) {
  const int domain = test::claimDomain();
  dds::DdsOptions options;
  options.resolve(domain, "localhost", "");
  dds::Participant participant(options, "test_interop");
  dds::Writer<Pose> writer(participant);

  ChildProcess::Options o;
  o.capture_stdout = true;
  o.env["CYCLONEDDS_URI"] =
      "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface address=\"127.0.0.1\"/></Interfaces>"
      "<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
      "<MaxAutoParticipantIndex>40</MaxAutoParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers>"
      "</Discovery></Domain></CycloneDDS>";
  ChildProcess probe({test::binPath("cyclone_probe"), std::to_string(domain)}, o);
  ASSERT_EQ(probe.readLine(20s).value_or(""), "READY");
  std::vector<std::string> lines;
  while (auto line = probe.readLine(25s)) lines.push_back(*line);
  const auto status = probe.wait(5s);
  ASSERT_TRUE(status.has_value());
  ASSERT_EQ(*status, 0) << "Cyclone DDS never discovered the Fast DDS writer";
  ASSERT_GE(lines.size(), 1u);
  EXPECT_EQ(lines[0], "DISCOVERED swarm/pose swarm::Pose");
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[1], "INCOMPATIBLE_QOS data_representation")
      << "if the readers now match, the encodings agree: turn this into a sample exchange";
}

}  // namespace
}  // namespace swarm
