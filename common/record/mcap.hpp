#pragma once
// MCAP files (https://mcap.dev/spec), written and read by the project itself: no C++ MCAP library is packaged
// in Debian. A plain file format with no DDS in it: swarm-spy's recorder (spy/recorder.hpp) feeds the writer,
// and the reader serves playback, replay and the tests.
//
// What the writer makes: the magic, a Header, then the data section, where every Schema and Channel record
// goes out as soon as it is added (outside any chunk, so that a file cut short still says what its messages
// are), messages in zstd-compressed Chunks, each followed by its Message Index records, Attachments and
// Metadata; on close, Data End, the summary (Schemas, Channels, Statistics, Chunk Indexes, Attachment Indexes,
// Metadata Indexes), one Summary Offset per group, the Footer and the magic. Every CRC is written. A chunk is
// closed once it holds kChunkBytes or spans kChunkSpanNs of log time, and the file is flushed after each, so a
// recorder killed mid-mission loses at most its open chunk.

#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace swarm::record {

using Bytes = std::vector<std::uint8_t>;
using StringMap = std::map<std::string, std::string>;

struct McapSchema {
  std::uint16_t id = 0;
  std::string name, encoding;
  Bytes data;
};

struct McapChannel {
  std::uint16_t id = 0, schema_id = 0;
  std::string topic, message_encoding;
  StringMap metadata;
};

struct McapMessage {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0, publish_time = 0;  // [ns]
  Bytes data;
};

struct McapAttachment {
  std::uint64_t log_time = 0, create_time = 0;
  std::string name, media_type;
  Bytes data;
};

struct McapMetadata {
  std::string name;
  StringMap metadata;
};

struct McapStatistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0, attachment_count = 0, metadata_count = 0, chunk_count = 0;
  std::uint64_t message_start_time = 0, message_end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

struct McapChunkIndex {
  std::uint64_t message_start_time = 0, message_end_time = 0, chunk_start_offset = 0, chunk_length = 0;
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::string compression;
  std::uint64_t compressed_size = 0, uncompressed_size = 0;
};

// CRC-32 (IEEE 802.3, as zlib), continued from `crc` (0 to start).
std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc = 0);

class McapWriter {
 public:
  static constexpr std::size_t kChunkBytes = 4u << 20;               // uncompressed
  static constexpr std::uint64_t kChunkSpanNs = 1'000'000'000ull;     // of log time

  // Creates (or replaces) `path`; throws std::runtime_error naming it when it cannot.
  McapWriter(const std::string& path, const std::string& profile, const std::string& library);
  ~McapWriter();  // closes, if close() was not called
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  std::uint16_t addSchema(const std::string& name, const std::string& encoding, const std::string& data);
  std::uint16_t addChannel(std::uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                           const StringMap& metadata);
  void write(const McapMessage& message);
  void attach(const McapAttachment& attachment);
  void addMetadata(const McapMetadata& metadata);
  // Writes what is left and the summary; throws std::runtime_error when the file cannot be written.
  void close();
  const McapStatistics& statistics() const { return stats_; }

 private:
  void putRecord(std::uint8_t opcode, const Bytes& content);  // into the file
  void closeChunk();
  void flushFile();

  std::string path_;
  std::FILE* file_ = nullptr;
  std::uint64_t offset_ = 0;  // bytes written so far
  std::uint32_t data_crc_ = 0;
  std::vector<McapSchema> schemas_;
  std::vector<McapChannel> channels_;
  std::vector<McapChunkIndex> chunk_indexes_;
  Bytes attachment_indexes_, metadata_indexes_;  // the summary's records, as they will be written
  McapStatistics stats_;
  // The open chunk: its records, and each channel's (log_time, offset in the records) index.
  Bytes chunk_;
  std::uint64_t chunk_start_ = 0, chunk_end_ = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_;
  bool closed_ = false;
};

// What a reader found in a file.
struct McapSummary {
  std::string profile, library;
  std::map<std::uint16_t, McapSchema> schemas;
  std::map<std::uint16_t, McapChannel> channels;
  std::vector<McapChunkIndex> chunks;
  std::vector<McapAttachment> attachments;
  std::vector<McapMetadata> metadata;
  McapStatistics statistics;
  bool complete = false;  // the summary and footer are there and their CRC holds
  // When not complete: where the readable part ends (the end of the last whole record), and why.
  std::uint64_t readable_bytes = 0;
  std::string problem;
};

// Reads a whole MCAP file. A complete file is read through its summary; one cut short (a recorder killed)
// is scanned record by record up to its last whole record, and `problem` says where and why it ends. Throws
// std::runtime_error naming the file and the offset when what is there is not MCAP or is corrupt (a CRC
// that does not hold, a record that overruns its chunk).
class McapReader {
 public:
  explicit McapReader(const std::string& path);
  const McapSummary& summary() const { return summary_; }
  // Every message in file order (the order it was written), or only those of the chunks whose log times
  // overlap [start, end] when given (read through the chunk index: a seek, not a scan).
  void forEachMessage(const std::function<void(const McapMessage&)>& on,
                      std::optional<std::pair<std::uint64_t, std::uint64_t>> log_time_range = std::nullopt) const;

 private:
  void scan();  // a file with no usable summary
  void readSummary(std::uint64_t summary_start, std::uint64_t footer_offset);
  Bytes chunkRecords(std::uint64_t offset) const;  // the uncompressed records of the chunk at `offset`
  std::string where(std::uint64_t offset) const;

  std::string path_;
  Bytes file_;
  McapSummary summary_;
  std::vector<std::uint64_t> chunk_offsets_;  // every chunk, in file order (from the index or the scan)
  std::vector<McapMessage> loose_;            // messages outside chunks (none from McapWriter)
};

}  // namespace swarm::record
