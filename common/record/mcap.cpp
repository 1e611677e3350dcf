#include "common/record/mcap.hpp"

#include <zstd.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace swarm::record {
namespace {

constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// --- Little-endian encoding -----------------------------------------------------------------------------
void putInt(Bytes& b, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void u8(Bytes& b, std::uint8_t v) { b.push_back(v); }
void u16(Bytes& b, std::uint16_t v) { putInt(b, v, 2); }
void u32(Bytes& b, std::uint32_t v) { putInt(b, v, 4); }
void u64(Bytes& b, std::uint64_t v) { putInt(b, v, 8); }
void append(Bytes& b, const void* data, std::size_t n) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  b.insert(b.end(), p, p + n);
}
void str(Bytes& b, const std::string& s) {
  u32(b, static_cast<std::uint32_t>(s.size()));
  append(b, s.data(), s.size());
}
void stringMap(Bytes& b, const StringMap& m) {
  Bytes pairs;
  for (const auto& [k, v] : m) {
    str(pairs, k);
    str(pairs, v);
  }
  u32(b, static_cast<std::uint32_t>(pairs.size()));
  append(b, pairs.data(), pairs.size());
}
void idMap(Bytes& b, const std::map<std::uint16_t, std::uint64_t>& m) {
  u32(b, static_cast<std::uint32_t>(m.size() * 10));
  for (const auto& [k, v] : m) {
    u16(b, k);
    u64(b, v);
  }
}
void record(Bytes& out, std::uint8_t opcode, const Bytes& content) {
  u8(out, opcode);
  u64(out, content.size());
  append(out, content.data(), content.size());
}

Bytes schemaRecord(const McapSchema& s) {
  Bytes b;
  u16(b, s.id);
  str(b, s.name);
  str(b, s.encoding);
  u32(b, static_cast<std::uint32_t>(s.data.size()));
  append(b, s.data.data(), s.data.size());
  return b;
}

Bytes channelRecord(const McapChannel& c) {
  Bytes b;
  u16(b, c.id);
  u16(b, c.schema_id);
  str(b, c.topic);
  str(b, c.message_encoding);
  stringMap(b, c.metadata);
  return b;
}

// --- Decoding, with every read checked against the end of what it reads ---------------------------------
class Cursor {
 public:
  Cursor(const std::uint8_t* data, std::size_t size, std::string what) : p_(data), end_(data + size), what_(std::move(what)) {}
  std::uint64_t uint(int bytes) {
    need(static_cast<std::size_t>(bytes));
    std::uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) v |= std::uint64_t{p_[i]} << (8 * i);
    p_ += bytes;
    return v;
  }
  std::uint8_t u8() { return static_cast<std::uint8_t>(uint(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(uint(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(uint(4)); }
  std::uint64_t u64() { return uint(8); }
  std::string str() {
    const std::size_t n = u32();
    need(n);
    std::string s(reinterpret_cast<const char*>(p_), n);
    p_ += n;
    return s;
  }
  Bytes bytes(std::uint64_t n) {
    need(n);
    Bytes b(p_, p_ + n);
    p_ += n;
    return b;
  }
  Bytes rest() { return bytes(static_cast<std::uint64_t>(end_ - p_)); }
  StringMap stringMap() {
    Cursor m = sub(u32());
    StringMap out;
    while (!m.done()) {
      std::string k = m.str();
      out[k] = m.str();
    }
    return out;
  }
  std::map<std::uint16_t, std::uint64_t> idMap() {
    Cursor m = sub(u32());
    std::map<std::uint16_t, std::uint64_t> out;
    while (!m.done()) {
      const std::uint16_t k = m.u16();
      out[k] = m.u64();
    }
    return out;
  }
  Cursor sub(std::uint64_t n) {
    need(n);
    Cursor c(p_, static_cast<std::size_t>(n), what_);
    p_ += n;
    return c;
  }
  bool done() const { return p_ == end_; }

 private:
  void need(std::uint64_t n) const {
    if (n > static_cast<std::uint64_t>(end_ - p_)) throw std::runtime_error(what_ + " is shorter than its fields");
  }
  const std::uint8_t* p_;
  const std::uint8_t* end_;
  std::string what_;
};

McapSchema readSchema(Cursor c) {
  McapSchema s;
  s.id = c.u16();
  s.name = c.str();
  s.encoding = c.str();
  s.data = c.bytes(c.u32());
  return s;
}

McapChannel readChannel(Cursor c) {
  McapChannel ch;
  ch.id = c.u16();
  ch.schema_id = c.u16();
  ch.topic = c.str();
  ch.message_encoding = c.str();
  ch.metadata = c.stringMap();
  return ch;
}

McapMessage readMessage(Cursor c) {
  McapMessage m;
  m.channel_id = c.u16();
  m.sequence = c.u32();
  m.log_time = c.u64();
  m.publish_time = c.u64();
  m.data = c.rest();
  return m;
}

McapChunkIndex readChunkIndex(Cursor c) {
  McapChunkIndex i;
  i.message_start_time = c.u64();
  i.message_end_time = c.u64();
  i.chunk_start_offset = c.u64();
  i.chunk_length = c.u64();
  i.message_index_offsets = c.idMap();
  i.message_index_length = c.u64();
  i.compression = c.str();
  i.compressed_size = c.u64();
  i.uncompressed_size = c.u64();
  return i;
}

McapAttachment readAttachment(Cursor c, const std::string& what) {
  McapAttachment a;
  a.log_time = c.u64();
  a.create_time = c.u64();
  a.name = c.str();
  a.media_type = c.str();
  a.data = c.bytes(c.u64());
  const std::uint32_t crc = c.u32();
  if (crc != 0) {
    Bytes covered;
    u64(covered, a.log_time);
    u64(covered, a.create_time);
    str(covered, a.name);
    str(covered, a.media_type);
    u64(covered, a.data.size());
    append(covered, a.data.data(), a.data.size());
    if (crc32(covered.data(), covered.size()) != crc) throw std::runtime_error(what + ": the attachment's CRC does not hold");
  }
  return a;
}

McapMetadata readMetadata(Cursor c) {
  McapMetadata m;
  m.name = c.str();
  m.metadata = c.stringMap();
  return m;
}

McapStatistics readStatistics(Cursor c) {
  McapStatistics s;
  s.message_count = c.u64();
  s.schema_count = c.u16();
  s.channel_count = c.u32();
  s.attachment_count = c.u32();
  s.metadata_count = c.u32();
  s.chunk_count = c.u32();
  s.message_start_time = c.u64();
  s.message_end_time = c.u64();
  s.channel_message_counts = c.idMap();
  return s;
}

const std::array<std::uint32_t, 256>& crcTable() {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  return table;
}

}  // namespace

std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc) {
  const auto& t = crcTable();
  crc = ~crc;
  for (std::size_t i = 0; i < size; ++i) crc = t[(crc ^ data[i]) & 0xFF] ^ (crc >> 8);
  return ~crc;
}

// --- Writer ---------------------------------------------------------------------------------------------

McapWriter::McapWriter(const std::string& path, const std::string& profile, const std::string& library)
    : path_(path), file_(std::fopen(path.c_str(), "wb")) {
  if (file_ == nullptr) throw std::runtime_error(path + ": cannot be created: " + std::strerror(errno));
  Bytes b(std::begin(kMagic), std::end(kMagic));
  Bytes header;
  str(header, profile);
  str(header, library);
  record(b, kHeader, header);
  if (std::fwrite(b.data(), 1, b.size(), file_) != b.size()) throw std::runtime_error(path + ": write failed");
  data_crc_ = crc32(b.data(), b.size());
  offset_ = b.size();
}

McapWriter::~McapWriter() {
  try {
    close();
  } catch (const std::exception&) {  // a destructor does not throw; close() is where errors are reported
  }
}

void McapWriter::putRecord(std::uint8_t opcode, const Bytes& content) {
  Bytes b;
  record(b, opcode, content);
  if (std::fwrite(b.data(), 1, b.size(), file_) != b.size()) {
    throw std::runtime_error(path_ + ": write failed: " + std::strerror(errno));
  }
  data_crc_ = crc32(b.data(), b.size(), data_crc_);
  offset_ += b.size();
}

void McapWriter::flushFile() {
  if (std::fflush(file_) != 0) throw std::runtime_error(path_ + ": write failed: " + std::strerror(errno));
}

std::uint16_t McapWriter::addSchema(const std::string& name, const std::string& encoding, const std::string& data) {
  McapSchema s{static_cast<std::uint16_t>(schemas_.size() + 1), name, encoding, Bytes(data.begin(), data.end())};
  putRecord(kSchema, schemaRecord(s));
  schemas_.push_back(std::move(s));
  ++stats_.schema_count;
  return schemas_.back().id;
}

std::uint16_t McapWriter::addChannel(std::uint16_t schema_id, const std::string& topic,
                                     const std::string& message_encoding, const StringMap& metadata) {
  if (channels_.size() >= 0xFFFF) throw std::runtime_error(path_ + ": more than 65535 channels");
  McapChannel c{static_cast<std::uint16_t>(channels_.size() + 1), schema_id, topic, message_encoding, metadata};
  putRecord(kChannel, channelRecord(c));
  channels_.push_back(std::move(c));
  ++stats_.channel_count;
  return channels_.back().id;
}

void McapWriter::write(const McapMessage& m) {
  if (chunk_.empty()) chunk_start_ = chunk_end_ = m.log_time;
  chunk_index_[m.channel_id].push_back({m.log_time, chunk_.size()});
  Bytes content;
  u16(content, m.channel_id);
  u32(content, m.sequence);
  u64(content, m.log_time);
  u64(content, m.publish_time);
  append(content, m.data.data(), m.data.size());
  record(chunk_, kMessage, content);
  chunk_start_ = std::min(chunk_start_, m.log_time);
  chunk_end_ = std::max(chunk_end_, m.log_time);
  if (stats_.message_count == 0 || m.log_time < stats_.message_start_time) stats_.message_start_time = m.log_time;
  stats_.message_end_time = std::max(stats_.message_end_time, m.log_time);
  ++stats_.message_count;
  ++stats_.channel_message_counts[m.channel_id];
  if (chunk_.size() >= kChunkBytes || chunk_end_ - chunk_start_ >= kChunkSpanNs) closeChunk();
}

void McapWriter::closeChunk() {
  if (chunk_.empty()) return;
  Bytes compressed(ZSTD_compressBound(chunk_.size()));
  const std::size_t n = ZSTD_compress(compressed.data(), compressed.size(), chunk_.data(), chunk_.size(), 3);
  if (ZSTD_isError(n)) throw std::runtime_error(path_ + ": zstd: " + ZSTD_getErrorName(n));
  compressed.resize(n);
  McapChunkIndex index;
  index.message_start_time = chunk_start_;
  index.message_end_time = chunk_end_;
  index.chunk_start_offset = offset_;
  index.compression = "zstd";
  index.compressed_size = compressed.size();
  index.uncompressed_size = chunk_.size();
  Bytes content;
  u64(content, chunk_start_);
  u64(content, chunk_end_);
  u64(content, chunk_.size());
  u32(content, crc32(chunk_.data(), chunk_.size()));
  str(content, index.compression);
  u64(content, compressed.size());
  append(content, compressed.data(), compressed.size());
  putRecord(kChunk, content);
  index.chunk_length = offset_ - index.chunk_start_offset;
  const std::uint64_t indexes_start = offset_;
  for (const auto& [channel, entries] : chunk_index_) {
    index.message_index_offsets[channel] = offset_;
    Bytes entries_bytes;
    for (const auto& [t, at] : entries) {
      u64(entries_bytes, t);
      u64(entries_bytes, at);
    }
    Bytes mi;
    u16(mi, channel);
    u32(mi, static_cast<std::uint32_t>(entries_bytes.size()));
    append(mi, entries_bytes.data(), entries_bytes.size());
    putRecord(kMessageIndex, mi);
  }
  index.message_index_length = offset_ - indexes_start;
  chunk_indexes_.push_back(std::move(index));
  ++stats_.chunk_count;
  chunk_.clear();
  chunk_index_.clear();
  flushFile();
}

void McapWriter::attach(const McapAttachment& a) {
  closeChunk();  // attachments never go inside a chunk
  Bytes content;
  u64(content, a.log_time);
  u64(content, a.create_time);
  str(content, a.name);
  str(content, a.media_type);
  u64(content, a.data.size());
  append(content, a.data.data(), a.data.size());
  u32(content, crc32(content.data(), content.size()));
  const std::uint64_t at = offset_;
  putRecord(kAttachment, content);
  Bytes index;
  u64(index, at);
  u64(index, offset_ - at);
  u64(index, a.log_time);
  u64(index, a.create_time);
  u64(index, a.data.size());
  str(index, a.name);
  str(index, a.media_type);
  record(attachment_indexes_, kAttachmentIndex, index);
  ++stats_.attachment_count;
  flushFile();
}

void McapWriter::addMetadata(const McapMetadata& m) {
  closeChunk();
  Bytes content;
  str(content, m.name);
  stringMap(content, m.metadata);
  const std::uint64_t at = offset_;
  putRecord(kMetadata, content);
  Bytes index;
  u64(index, at);
  u64(index, offset_ - at);
  str(index, m.name);
  record(metadata_indexes_, kMetadataIndex, index);
  ++stats_.metadata_count;
  flushFile();
}

void McapWriter::close() {
  if (closed_) return;
  closed_ = true;
  closeChunk();
  Bytes data_end;
  u32(data_end, data_crc_);
  putRecord(kDataEnd, data_end);
  // The summary, one group per opcode, each with its Summary Offset.
  const std::uint64_t summary_start = offset_;
  Bytes summary, offsets;
  const auto group = [&](std::uint8_t opcode, const Bytes& records) {
    if (records.empty()) return;
    Bytes so;
    u8(so, opcode);
    u64(so, summary_start + summary.size());
    u64(so, records.size());
    record(offsets, kSummaryOffset, so);
    append(summary, records.data(), records.size());
  };
  Bytes schemas, channels, statistics, chunk_indexes;
  for (const McapSchema& s : schemas_) record(schemas, kSchema, schemaRecord(s));
  for (const McapChannel& c : channels_) record(channels, kChannel, channelRecord(c));
  {
    Bytes s;
    u64(s, stats_.message_count);
    u16(s, stats_.schema_count);
    u32(s, stats_.channel_count);
    u32(s, stats_.attachment_count);
    u32(s, stats_.metadata_count);
    u32(s, stats_.chunk_count);
    u64(s, stats_.message_start_time);
    u64(s, stats_.message_end_time);
    idMap(s, stats_.channel_message_counts);
    record(statistics, kStatistics, s);
  }
  for (const McapChunkIndex& i : chunk_indexes_) {
    Bytes c;
    u64(c, i.message_start_time);
    u64(c, i.message_end_time);
    u64(c, i.chunk_start_offset);
    u64(c, i.chunk_length);
    idMap(c, i.message_index_offsets);
    u64(c, i.message_index_length);
    str(c, i.compression);
    u64(c, i.compressed_size);
    u64(c, i.uncompressed_size);
    record(chunk_indexes, kChunkIndex, c);
  }
  group(kSchema, schemas);
  group(kChannel, channels);
  group(kStatistics, statistics);
  group(kChunkIndex, chunk_indexes);
  group(kAttachmentIndex, attachment_indexes_);
  group(kMetadataIndex, metadata_indexes_);
  const std::uint64_t offsets_start = summary_start + summary.size();
  Bytes tail = summary;
  append(tail, offsets.data(), offsets.size());
  Bytes footer;
  u8(footer, kFooter);
  u64(footer, 20);
  u64(footer, summary.empty() ? 0 : summary_start);
  u64(footer, offsets.empty() ? 0 : offsets_start);
  Bytes covered = tail;
  append(covered, footer.data(), footer.size());
  u32(footer, crc32(covered.data(), covered.size()));
  append(tail, footer.data(), footer.size());
  append(tail, kMagic, sizeof kMagic);
  const bool ok = std::fwrite(tail.data(), 1, tail.size(), file_) == tail.size();
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!ok || !closed) throw std::runtime_error(path_ + ": write failed: " + std::strerror(errno));
}

// --- Reader ---------------------------------------------------------------------------------------------

McapReader::McapReader(const std::string& path) : path_(path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot be read");
  file_.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  if (file_.size() < 8 || std::memcmp(file_.data(), kMagic, 8) != 0) {
    throw std::runtime_error(path + ": not an MCAP file (no MCAP magic at its start)");
  }
  // A complete file ends with a Footer (9 + 20 bytes) and the magic.
  const std::size_t n = file_.size();
  if (n >= 8 + 9 + 20 + 8 && std::memcmp(file_.data() + n - 8, kMagic, 8) == 0 && file_[n - 37] == kFooter) {
    Cursor f(file_.data() + n - 37 + 9, 20, where(n - 37));
    const std::uint64_t summary_start = f.u64();
    (void)f.u64();
    const std::uint32_t summary_crc = f.u32();
    if (summary_start != 0 && summary_start < n - 37) {
      const std::uint32_t crc = crc32(file_.data() + summary_start, n - 37 + 25 - summary_start);
      if (summary_crc != 0 && crc != summary_crc) throw std::runtime_error(where(summary_start) + ": the summary's CRC does not hold");
      readSummary(summary_start, n - 37);
      return;
    }
  }
  scan();
}

std::string McapReader::where(std::uint64_t offset) const { return path_ + " at byte " + std::to_string(offset); }

void McapReader::readSummary(std::uint64_t summary_start, std::uint64_t footer_offset) {
  // The header first, then the summary's groups; attachments and metadata are read where the indexes say.
  scan();  // header, attachments, metadata and the chunks' offsets, and a check that every record is whole
  std::uint64_t at = summary_start;
  std::vector<McapChunkIndex> chunks;
  while (at < footer_offset) {
    if (footer_offset - at < 9) throw std::runtime_error(where(at) + ": a summary record is cut short");
    Cursor head(file_.data() + at, 9, where(at));
    const std::uint8_t op = head.u8();
    const std::uint64_t len = head.u64();
    if (len > footer_offset - at - 9) throw std::runtime_error(where(at) + ": a summary record overruns the footer");
    Cursor c(file_.data() + at + 9, static_cast<std::size_t>(len), where(at));
    if (op == kSchema) {
      McapSchema s = readSchema(c);
      summary_.schemas[s.id] = s;
    } else if (op == kChannel) {
      McapChannel ch = readChannel(c);
      summary_.channels[ch.id] = ch;
    } else if (op == kStatistics) {
      summary_.statistics = readStatistics(c);
    } else if (op == kChunkIndex) {
      chunks.push_back(readChunkIndex(c));
    }
    at += 9 + len;
  }
  summary_.chunks = std::move(chunks);
  chunk_offsets_.clear();
  for (const McapChunkIndex& i : summary_.chunks) chunk_offsets_.push_back(i.chunk_start_offset);
  summary_.complete = true;
  summary_.problem.clear();
  summary_.readable_bytes = file_.size();
}

void McapReader::scan() {
  std::uint64_t at = 8;
  summary_ = {};
  chunk_offsets_.clear();
  loose_.clear();
  const std::uint64_t n = file_.size();
  while (true) {
    if (at == n) {
      summary_.problem = "the file ends after byte " + std::to_string(at) + " with no Data End, summary or footer";
      break;
    }
    if (n - at < 9) {
      summary_.problem = "the file ends inside a record's header at byte " + std::to_string(at);
      break;
    }
    Cursor head(file_.data() + at, 9, where(at));
    const std::uint8_t op = head.u8();
    const std::uint64_t len = head.u64();
    if (len > n - at - 9) {
      summary_.problem = "the file ends inside a record (opcode " + std::to_string(op) + ") that starts at byte " +
                         std::to_string(at) + " and needs " + std::to_string(9 + len) + " bytes; " +
                         std::to_string(n - at) + " are there";
      break;
    }
    Cursor c(file_.data() + at + 9, static_cast<std::size_t>(len), where(at));
    switch (op) {
      case kHeader:
        summary_.profile = c.str();
        summary_.library = c.str();
        break;
      case kSchema: {
        McapSchema s = readSchema(c);
        summary_.schemas[s.id] = s;
        break;
      }
      case kChannel: {
        McapChannel ch = readChannel(c);
        summary_.channels[ch.id] = ch;
        break;
      }
      case kMessage: {
        McapMessage m = readMessage(c);
        ++summary_.statistics.message_count;
        loose_.push_back(std::move(m));
        break;
      }
      case kChunk: {
        chunk_offsets_.push_back(at);
        ++summary_.statistics.chunk_count;
        // Checked whole now (decompressed, CRC): a file that reads here reads everywhere.
        const Bytes records = chunkRecords(at);
        Cursor r(records.data(), records.size(), where(at));
        while (!r.done()) {
          const std::uint8_t rop = r.u8();
          Cursor rc = r.sub(r.u64());
          if (rop == kMessage) {
            ++summary_.statistics.message_count;
          } else if (rop == kSchema) {
            McapSchema s = readSchema(rc);
            summary_.schemas[s.id] = s;
          } else if (rop == kChannel) {
            McapChannel ch = readChannel(rc);
            summary_.channels[ch.id] = ch;
          }
        }
        break;
      }
      case kAttachment:
        summary_.attachments.push_back(readAttachment(c, where(at)));
        break;
      case kMetadata:
        summary_.metadata.push_back(readMetadata(c));
        break;
      default:
        break;  // message indexes, data end, summary records: not needed to read every message
    }
    at += 9 + len;
    summary_.readable_bytes = at;
    if (op == kDataEnd) {
      summary_.problem = "the data section ends at byte " + std::to_string(at) + ", but no valid summary follows";
      break;
    }
  }
  summary_.statistics.schema_count = static_cast<std::uint16_t>(summary_.schemas.size());
  summary_.statistics.channel_count = static_cast<std::uint32_t>(summary_.channels.size());
  summary_.statistics.attachment_count = static_cast<std::uint32_t>(summary_.attachments.size());
  summary_.statistics.metadata_count = static_cast<std::uint32_t>(summary_.metadata.size());
}

Bytes McapReader::chunkRecords(std::uint64_t offset) const {
  if (offset + 9 > file_.size() || file_[offset] != kChunk) throw std::runtime_error(where(offset) + ": no chunk here");
  Cursor head(file_.data() + offset + 1, 8, where(offset));
  const std::uint64_t len = head.u64();
  if (len > file_.size() - offset - 9) throw std::runtime_error(where(offset) + ": the chunk overruns the file");
  Cursor c(file_.data() + offset + 9, static_cast<std::size_t>(len), where(offset));
  (void)c.u64();
  (void)c.u64();
  const std::uint64_t size = c.u64();
  const std::uint32_t crc = c.u32();
  const std::string compression = c.str();
  const Bytes compressed = c.bytes(c.u64());
  Bytes records;
  if (compression.empty()) {
    records = compressed;
  } else if (compression == "zstd") {
    if (size > (1ull << 32)) throw std::runtime_error(where(offset) + ": a chunk of " + std::to_string(size) + " bytes");
    records.resize(size);
    const std::size_t got = ZSTD_decompress(records.data(), records.size(), compressed.data(), compressed.size());
    if (ZSTD_isError(got) || got != size) throw std::runtime_error(where(offset) + ": the chunk does not decompress");
  } else {
    throw std::runtime_error(where(offset) + ": chunk compression '" + compression + "' is not supported (zstd or none)");
  }
  if (crc != 0 && crc32(records.data(), records.size()) != crc) {
    throw std::runtime_error(where(offset) + ": the chunk's CRC does not hold");
  }
  return records;
}

void McapReader::forEachMessage(const std::function<void(const McapMessage&)>& on,
                                std::optional<std::pair<std::uint64_t, std::uint64_t>> range) const {
  for (const McapMessage& m : loose_) {
    if (!range || (m.log_time >= range->first && m.log_time <= range->second)) on(m);
  }
  for (std::size_t k = 0; k < chunk_offsets_.size(); ++k) {
    if (range && summary_.complete) {
      const McapChunkIndex& i = summary_.chunks[k];
      if (i.message_end_time < range->first || i.message_start_time > range->second) continue;  // seek past it
    }
    const Bytes records = chunkRecords(chunk_offsets_[k]);
    Cursor r(records.data(), records.size(), where(chunk_offsets_[k]));
    while (!r.done()) {
      const std::uint8_t op = r.u8();
      Cursor c = r.sub(r.u64());
      if (op != kMessage) continue;
      const McapMessage m = readMessage(c);
      if (!range || (m.log_time >= range->first && m.log_time <= range->second)) on(m);
    }
  }
}

}  // namespace swarm::record
