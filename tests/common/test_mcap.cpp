// The project's MCAP writer and reader (common/record/mcap.hpp), against each other and against the bytes the
// specification gives: a round trip through chunks, the summary and its indexes, a seek by log time, a file cut
// short at every point of its tail, and corrupt files refused with the file and the offset named.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "common/record/mcap.hpp"

namespace swarm::record {
namespace {

std::string tempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("skyswarm-test-mcap-" + std::to_string(getpid()) + "-" + name))
      .string();
}

Bytes readAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void writeAll(const std::string& path, const Bytes& b, std::size_t n) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(n));
}

McapMessage message(std::uint16_t channel, std::uint64_t t, std::size_t size) {
  McapMessage m;
  m.channel_id = channel;
  m.sequence = static_cast<std::uint32_t>(t / 1000);
  m.log_time = t;
  m.publish_time = t - 7;
  m.data.resize(size);
  for (std::size_t i = 0; i < size; ++i) m.data[i] = static_cast<std::uint8_t>((t + i * 31) & 0xFF);
  return m;
}

// Two channels, 30 s of log time at 100 Hz and 10 Hz: 30 chunks of about a second each.
std::string writeMission(const std::string& name, std::vector<McapMessage>* written = nullptr) {
  const std::string path = tempPath(name);
  McapWriter w(path, "", "skyswarm-test");
  const std::uint16_t schema = w.addSchema("swarm::Pose", "omgidl", "module swarm { struct Pose { double x; }; };");
  const std::uint16_t pose = w.addChannel(schema, "swarm/pose", "cdr", {{"agent_id", "1"}, {"partition", "agent-1"}});
  const std::uint16_t scan = w.addChannel(schema, "swarm/lidar", "cdr", {{"agent_id", "1"}});
  w.addMetadata({"skyswarm", {{"commit", "abc123"}, {"qos_profile", "localhost"}}});
  w.attach({5, 6, "scenario.yaml", "application/yaml", Bytes{'n', 'a', 'm', 'e', ':', ' ', 'x'}});
  for (std::uint64_t k = 0; k < 3000; ++k) {
    const std::uint64_t t = 1'000'000'000ull + k * 10'000'000ull;
    McapMessage m = message(pose, t, 40);
    w.write(m);
    if (written) written->push_back(m);
    if (k % 10 == 0) {
      McapMessage s = message(scan, t + 5'000'000, 5000);  // (no two channels at one log time)
      w.write(s);
      if (written) written->push_back(s);
    }
  }
  w.close();
  return path;
}

TEST(Mcap, TheCrcIsZlibsCrc32) {
  const std::string text = "123456789";
  EXPECT_EQ(crc32(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()), 0xCBF43926u);
  // Continued over two parts, as the data section's CRC is.
  const auto* p = reinterpret_cast<const std::uint8_t*>(text.data());
  EXPECT_EQ(crc32(p + 4, 5, crc32(p, 4)), 0xCBF43926u);
}

TEST(Mcap, AWrittenFileReadsBackWithItsSummaryIndexesAttachmentAndMetadata) {
  std::vector<McapMessage> written;
  const std::string path = writeMission("roundtrip.mcap", &written);
  const Bytes bytes = readAll(path);
  // The magic at both ends, the Header first, the Footer last.
  const std::uint8_t magic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
  ASSERT_GT(bytes.size(), 100u);
  EXPECT_EQ(std::memcmp(bytes.data(), magic, 8), 0);
  EXPECT_EQ(std::memcmp(bytes.data() + bytes.size() - 8, magic, 8), 0);
  EXPECT_EQ(bytes[8], 0x01);
  EXPECT_EQ(bytes[bytes.size() - 37], 0x02);

  const McapReader r(path);
  const McapSummary& s = r.summary();
  EXPECT_TRUE(s.complete) << s.problem;
  EXPECT_EQ(s.library, "skyswarm-test");
  ASSERT_EQ(s.schemas.size(), 1u);
  EXPECT_EQ(s.schemas.at(1).name, "swarm::Pose");
  EXPECT_EQ(s.schemas.at(1).encoding, "omgidl");
  ASSERT_EQ(s.channels.size(), 2u);
  EXPECT_EQ(s.channels.at(1).topic, "swarm/pose");
  EXPECT_EQ(s.channels.at(1).metadata.at("partition"), "agent-1");
  EXPECT_EQ(s.statistics.message_count, written.size());
  EXPECT_EQ(s.statistics.channel_message_counts.at(1), 3000u);
  EXPECT_EQ(s.statistics.channel_message_counts.at(2), 300u);
  EXPECT_EQ(s.statistics.message_start_time, 1'000'000'000ull);
  EXPECT_EQ(s.statistics.message_end_time, 1'000'000'000ull + 2999 * 10'000'000ull);  // the last pose
  EXPECT_GE(s.chunks.size(), 29u);  // a chunk per second of log time
  EXPECT_EQ(s.statistics.chunk_count, s.chunks.size());
  for (const McapChunkIndex& c : s.chunks) {
    EXPECT_EQ(c.compression, "zstd");
    EXPECT_EQ(bytes[c.chunk_start_offset], 0x06);
    for (const auto& [channel, at] : c.message_index_offsets) EXPECT_EQ(bytes[at], 0x07) << channel;
  }
  ASSERT_EQ(s.attachments.size(), 1u);
  EXPECT_EQ(s.attachments[0].name, "scenario.yaml");
  EXPECT_EQ(std::string(s.attachments[0].data.begin(), s.attachments[0].data.end()), "name: x");
  ASSERT_EQ(s.metadata.size(), 1u);
  EXPECT_EQ(s.metadata[0].metadata.at("commit"), "abc123");

  std::vector<McapMessage> read;
  r.forEachMessage([&](const McapMessage& m) { read.push_back(m); });
  ASSERT_EQ(read.size(), written.size());
  for (std::size_t i = 0; i < read.size(); ++i) {
    EXPECT_EQ(read[i].channel_id, written[i].channel_id);
    EXPECT_EQ(read[i].log_time, written[i].log_time);
    EXPECT_EQ(read[i].publish_time, written[i].publish_time);
    EXPECT_EQ(read[i].sequence, written[i].sequence);
    ASSERT_EQ(read[i].data, written[i].data) << i;
  }
  std::filesystem::remove(path);
}

TEST(Mcap, AReadByLogTimeGivesExactlyTheMessagesInThatTime) {
  const std::string path = writeMission("seek.mcap");
  const McapReader r(path);
  const std::uint64_t from = 10'000'000'000ull, to = 10'500'000'000ull;  // half a second, 20 s in
  std::size_t in_range = 0, seen = 0;
  r.forEachMessage([&](const McapMessage& m) {
    ++seen;
    in_range += (m.log_time >= from && m.log_time <= to) ? 1 : 0;
  }, std::make_pair(from, to));
  EXPECT_EQ(in_range, 51u + 5u);  // poses every 10 ms (both ends included) and scans every 100 ms
  EXPECT_EQ(seen, in_range);
  std::filesystem::remove(path);
}

// A recorder killed mid-mission leaves a file with no summary and a chunk cut anywhere: every whole chunk before
// the cut still reads, and the reader says where the file ends.
TEST(Mcap, AFileCutShortReadsUpToItsLastWholeChunkAndSaysWhereItEnds) {
  const std::string path = writeMission("whole.mcap");
  const Bytes bytes = readAll(path);
  const McapReader whole(path);
  const std::vector<McapChunkIndex> chunks = whole.summary().chunks;
  ASSERT_GE(chunks.size(), 10u);
  const std::string cut = tempPath("cut.mcap");
  for (const std::size_t k : {std::size_t{3}, std::size_t{9}}) {
    // Inside chunk k: chunks 0..k-1 read (and their message indexes; then the file ends).
    const std::uint64_t at = chunks[k].chunk_start_offset + chunks[k].chunk_length / 2;
    writeAll(cut, bytes, at);
    const McapReader r(cut);
    EXPECT_FALSE(r.summary().complete);
    EXPECT_EQ(r.summary().statistics.chunk_count, k);
    EXPECT_EQ(r.summary().readable_bytes, chunks[k].chunk_start_offset);
    EXPECT_NE(r.summary().problem.find("starts at byte " + std::to_string(chunks[k].chunk_start_offset)),
              std::string::npos)
        << r.summary().problem;
    EXPECT_EQ(r.summary().channels.size(), 2u);  // written before any chunk
    std::uint64_t messages = 0, last = 0;
    r.forEachMessage([&](const McapMessage& m) {
      ++messages;
      last = m.log_time;
    });
    EXPECT_EQ(last, chunks[k - 1].message_end_time);
    std::uint64_t expected = 0;
    whole.forEachMessage([&](const McapMessage& m) { expected += m.log_time <= last ? 1 : 0; });
    EXPECT_EQ(messages, expected);
  }
  // Cut in the summary or the footer: the data section is whole; the reader says no summary follows it.
  for (const std::size_t tail : {std::size_t{1}, std::size_t{20}, std::size_t{200}}) {
    writeAll(cut, bytes, bytes.size() - tail);
    const McapReader r(cut);
    EXPECT_FALSE(r.summary().complete) << tail;
    EXPECT_EQ(r.summary().statistics.chunk_count, chunks.size()) << tail;
  }
  std::filesystem::remove(cut);
  std::filesystem::remove(path);
}

TEST(Mcap, ACorruptFileIsRefusedWithTheFileAndTheOffsetNamed) {
  const std::string path = writeMission("corrupt.mcap");
  Bytes bytes = readAll(path);
  const McapReader whole(path);
  const McapChunkIndex c = whole.summary().chunks.at(2);
  const std::string bad = tempPath("bad.mcap");
  // A flipped byte inside a chunk's compressed records.
  Bytes flipped = bytes;
  flipped[c.chunk_start_offset + c.chunk_length - 10] ^= 0x5A;
  writeAll(bad, flipped, flipped.size());
  try {
    McapReader r(bad);
    ADD_FAILURE() << "a corrupt chunk was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad + " at byte " + std::to_string(c.chunk_start_offset)), std::string::npos)
        << e.what();
  }
  // Not MCAP at all.
  writeAll(bad, Bytes{'h', 'e', 'l', 'l', 'o', ' ', 'w', 'o', 'r', 'l', 'd'}, 11);
  try {
    McapReader r(bad);
    ADD_FAILURE() << "a text file was read as MCAP";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not an MCAP file"), std::string::npos) << e.what();
  }
  // A summary whose CRC does not hold.
  Bytes summary_flipped = bytes;
  summary_flipped[bytes.size() - 37 - 3] ^= 0x01;
  writeAll(bad, summary_flipped, summary_flipped.size());
  EXPECT_THROW(McapReader r(bad), std::runtime_error);
  std::filesystem::remove(bad);
  std::filesystem::remove(path);
}

TEST(Mcap, AFileThatCannotBeCreatedIsNamed) {
  try {
    McapWriter w("/nonexistent-dir/x.mcap", "", "t");
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x.mcap"), std::string::npos);
  }
}

}  // namespace
}  // namespace swarm::record
