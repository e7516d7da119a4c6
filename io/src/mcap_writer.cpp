#include "mcap_writer.hpp"

#include <isa-l/crc.h>
#include <lz4frame.h>
#include <zstd.h>

#include <algorithm>

#include "legslam/core/error.hpp"
#include "ros2_schema.hpp"

namespace legslam::io::detail {
namespace {

constexpr char kMagic[] = "\x89MCAP0\r\n";
constexpr size_t kChunkBytes = 1 << 20;

template <class T>
void num(std::string& s, T v) {  // little-endian, as MCAP is and every host legslam builds for
  s.append(reinterpret_cast<const char*>(&v), sizeof(T));
}
void str(std::string& s, const std::string& v) {
  num<uint32_t>(s, static_cast<uint32_t>(v.size()));
  s += v;
}
std::string record(uint8_t op, const std::string& content) {
  std::string r(1, static_cast<char>(op));
  num<uint64_t>(r, content.size());
  return r + content;
}

}  // namespace

McapWriter::McapWriter(const std::string& path, const std::string& compression)
    : path_(path), compression_(compression) {
  if (compression != "" && compression != "lz4" && compression != "zstd")
    throw Error("MCAP file '" + path + "': unknown chunk compression '" + compression + "'");
  out_.open(path, std::ios::binary | std::ios::trunc);
  if (!out_) throw Error("MCAP file '" + path + "': cannot open for writing");
  open_ = true;
  std::string header;
  str(header, "ros2");
  str(header, "legslam");
  put(std::string(kMagic, 8) + record(0x01, header));
}

McapWriter::~McapWriter() {
  try {
    close();
  } catch (...) {
  }
}

void McapWriter::put(const std::string& bytes) {
  out_.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out_) throw Error("MCAP file '" + path_ + "': write failed (disk full?)");
  offset_ += bytes.size();
}

void McapWriter::write(const std::string& topic, const std::string& type, uint64_t log_time,
                       const std::vector<uint8_t>& data) {
  if (!open_) throw Error("MCAP file '" + path_ + "': write after close");
  auto ch = channels_.find(topic);
  if (ch == channels_.end()) {
    // Schema and Channel go to the data section now, ahead of the chunk that will hold this message.
    auto [schema, added] = schema_ids_.emplace(type, static_cast<uint16_t>(schema_ids_.size() + 1));
    std::string records;
    if (added) {
      std::string s;
      num<uint16_t>(s, schema->second);
      str(s, type);
      str(s, "ros2msg");
      str(s, ros2Definition(type));
      records += record(0x03, s);
      summary_schemas_ += record(0x03, s);
    }
    const uint16_t id = static_cast<uint16_t>(channels_.size() + 1);
    std::string c;
    num<uint16_t>(c, id);
    num<uint16_t>(c, schema->second);
    str(c, topic);
    str(c, "cdr");
    num<uint32_t>(c, 0);  // no metadata
    records += record(0x04, c);
    summary_channels_ += record(0x04, c);
    put(records);
    ch = channels_.emplace(topic, Channel{id}).first;
  }
  std::string m;
  num<uint16_t>(m, ch->second.id);
  num<uint32_t>(m, ++ch->second.sequence);
  num<uint64_t>(m, log_time);
  num<uint64_t>(m, log_time);
  m.append(reinterpret_cast<const char*>(data.data()), data.size());
  if (chunk_.empty()) chunk_start_ = chunk_end_ = log_time;
  chunk_start_ = std::min(chunk_start_, log_time);
  chunk_end_ = std::max(chunk_end_, log_time);
  if (message_count_ == 0) first_time_ = last_time_ = log_time;
  first_time_ = std::min(first_time_, log_time);
  last_time_ = std::max(last_time_, log_time);
  ++message_count_;
  ++ch->second.count;
  chunk_index_[ch->second.id].emplace_back(log_time, chunk_.size());
  chunk_ += record(0x05, m);
  if (chunk_.size() >= kChunkBytes) flushChunk();
}

void McapWriter::flushChunk() {
  if (chunk_.empty()) return;
  std::string packed;
  if (compression_ == "zstd") {
    packed.resize(ZSTD_compressBound(chunk_.size()));
    const size_t n = ZSTD_compress(packed.data(), packed.size(), chunk_.data(), chunk_.size(), 3);
    if (ZSTD_isError(n)) throw Error("MCAP file '" + path_ + "': zstd: " + ZSTD_getErrorName(n));
    packed.resize(n);
  } else if (compression_ == "lz4") {
    packed.resize(LZ4F_compressFrameBound(chunk_.size(), nullptr));
    const size_t n = LZ4F_compressFrame(packed.data(), packed.size(), chunk_.data(), chunk_.size(), nullptr);
    if (LZ4F_isError(n)) throw Error("MCAP file '" + path_ + "': lz4: " + LZ4F_getErrorName(n));
    packed.resize(n);
  }
  const std::string& records = compression_.empty() ? chunk_ : packed;
  std::string c;
  num<uint64_t>(c, chunk_start_);
  num<uint64_t>(c, chunk_end_);
  num<uint64_t>(c, chunk_.size());
  num<uint32_t>(c, crc32_gzip_refl(0, reinterpret_cast<const unsigned char*>(chunk_.data()), chunk_.size()));
  str(c, compression_);
  num<uint64_t>(c, records.size());
  c += records;
  const std::string r = record(0x06, c);
  ChunkRef ref{chunk_start_, chunk_end_, offset_, r.size(), records.size(), chunk_.size(), "", 0};
  put(r);
  // One MessageIndex per channel: where each message sits in the uncompressed records (indexed readers).
  std::string indexes;
  for (const auto& [id, entries] : chunk_index_) {
    std::string mi;
    num<uint16_t>(mi, id);
    num<uint32_t>(mi, static_cast<uint32_t>(entries.size() * 16));
    for (const auto& [t, at] : entries) {
      num<uint64_t>(mi, t);
      num<uint64_t>(mi, at);
    }
    num<uint16_t>(ref.index_offsets, id);
    num<uint64_t>(ref.index_offsets, offset_ + indexes.size());
    indexes += record(0x07, mi);
  }
  ref.index_length = indexes.size();
  put(indexes);
  chunks_.push_back(std::move(ref));
  chunk_.clear();
  chunk_index_.clear();
}

void McapWriter::close() {
  if (!open_) return;
  open_ = false;
  flushChunk();
  std::string data_end;
  num<uint32_t>(data_end, 0);  // no data-section CRC
  put(record(0x0F, data_end));
  const uint64_t summary_start = offset_;
  std::string summary = summary_schemas_ + summary_channels_;
  std::string stats;
  num<uint64_t>(stats, message_count_);
  num<uint16_t>(stats, static_cast<uint16_t>(schema_ids_.size()));
  num<uint32_t>(stats, static_cast<uint32_t>(channels_.size()));
  num<uint32_t>(stats, 0);  // attachments
  num<uint32_t>(stats, 0);  // metadata
  num<uint32_t>(stats, static_cast<uint32_t>(chunks_.size()));
  num<uint64_t>(stats, first_time_);
  num<uint64_t>(stats, last_time_);
  num<uint32_t>(stats, static_cast<uint32_t>(channels_.size() * 10));
  std::vector<std::pair<uint16_t, uint64_t>> counts;
  for (const auto& [topic, ch] : channels_) counts.emplace_back(ch.id, ch.count);
  std::sort(counts.begin(), counts.end());
  for (const auto& [id, n] : counts) {
    num<uint16_t>(stats, id);
    num<uint64_t>(stats, n);
  }
  summary += record(0x0B, stats);
  for (const ChunkRef& c : chunks_) {
    std::string ci;
    num<uint64_t>(ci, c.start);
    num<uint64_t>(ci, c.end);
    num<uint64_t>(ci, c.offset);
    num<uint64_t>(ci, c.length);
    str(ci, c.index_offsets);
    num<uint64_t>(ci, c.index_length);
    str(ci, compression_);
    num<uint64_t>(ci, c.compressed);
    num<uint64_t>(ci, c.uncompressed);
    summary += record(0x08, ci);
  }
  std::string footer;
  num<uint64_t>(footer, summary_start);
  num<uint64_t>(footer, 0);  // no summary offsets
  num<uint32_t>(footer, 0);  // no summary CRC
  put(summary + record(0x02, footer) + std::string(kMagic, 8));
  out_.close();
  if (!out_) throw Error("MCAP file '" + path_ + "': cannot finish writing");
}

}  // namespace legslam::io::detail
