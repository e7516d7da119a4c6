#include "mcap_file.hpp"

#include <fcntl.h>
#include <isa-l/crc.h>
#include <lz4frame.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <new>

#include "legslam/core/error.hpp"

namespace legslam::io::detail {
namespace {

constexpr uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
enum Op : uint8_t {
  kHeader = 0x01, kFooter = 0x02, kSchema = 0x03, kChannel = 0x04, kMessage = 0x05, kChunk = 0x06,
  kChunkIndex = 0x08, kStatistics = 0x0B, kDataEnd = 0x0F
};
constexpr size_t kRecordHead = 9;  // opcode + u64 length

// Little-endian fields of one record's content; `ok` turns false (and reads return 0) past its end.
struct Fields {
  const uint8_t* p;
  size_t n, at = 0;
  bool ok = true;
  template <class T>
  T num() {
    if (!ok || n - at < sizeof(T)) return ok = false, T{};
    T v;
    std::memcpy(&v, p + at, sizeof(T));  // MCAP is little-endian, as is every host legslam builds for
    at += sizeof(T);
    return v;
  }
  std::string str() {
    const uint32_t len = num<uint32_t>();
    if (!ok || n - at < len) return ok = false, std::string();
    std::string s(reinterpret_cast<const char*>(p + at), len);
    at += len;
    return s;
  }
  void skipMap() {
    const uint32_t len = num<uint32_t>();
    if (!ok || n - at < len) ok = false;
    else at += len;
  }
};

}  // namespace

bool isMcapFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  uint8_t head[8] = {};
  return in.read(reinterpret_cast<char*>(head), 8) && std::memcmp(head, kMagic, 8) == 0;
}

void McapFile::fail(const std::string& what, uint64_t offset) const {
  throw Error("MCAP file '" + path_ + "': " + what + " at byte offset " + std::to_string(offset));
}

McapFile::McapFile(const std::string& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw Error("MCAP file '" + path + "' cannot be opened: " + std::strerror(errno));
  try {
    struct stat st {};
    if (::fstat(fd_, &st) != 0 || st.st_size < 0) throw Error("MCAP file '" + path + "' cannot be read");
    size_ = static_cast<uint64_t>(st.st_size);
    uint8_t head[8 + kRecordHead] = {};
    if (size_ < 8) fail("not an MCAP file (no MCAP magic)", 0);
    readAt(0, head, std::min<uint64_t>(size_, sizeof(head)));
    if (std::memcmp(head, kMagic, 8) != 0) fail("not an MCAP file (no MCAP magic)", 0);
    // Header record, then (at the end) Footer record + magic: a file without them was cut short.
    if (size_ < 8 + kRecordHead || head[8] != kHeader) fail("no Header record", 8);
    {
      uint64_t len;
      std::memcpy(&len, head + 9, 8);
      if (len > size_ - 8 - kRecordHead) fail("truncated: Header record runs past the end of the file", 8);
      const auto header = readRecord(8, kRecordHead + len);
      Fields f{header->data() + kRecordHead, len};
      profile_ = f.str();
    }
    constexpr uint64_t kFooterSize = kRecordHead + 20;
    uint8_t tail[kFooterSize + 8] = {};
    const uint64_t footer_at = size_ >= 16 + kFooterSize ? size_ - 8 - kFooterSize : 0;
    if (footer_at != 0) readAt(footer_at, tail, sizeof(tail));
    if (footer_at == 0 || std::memcmp(tail + kFooterSize, kMagic, 8) != 0 || tail[0] != kFooter)
      fail("truncated or unfinished recording: no Footer record and closing magic (file of " +
               std::to_string(size_) + " bytes)",
           size_);
    Fields footer{tail + kRecordHead, 20};
    const uint64_t summary_start = footer.num<uint64_t>();
    const uint64_t summary_offset_start = footer.num<uint64_t>();
    if (summary_start != 0) {
      if (summary_start < 8 || summary_start > footer_at) fail("Footer's summary_start is out of range", footer_at);
      if (summary_offset_start != 0 && (summary_offset_start < summary_start || summary_offset_start > footer_at))
        fail("Footer's summary_offset_start is out of range", footer_at);
      readSummary(summary_start, summary_offset_start != 0 ? summary_offset_start : footer_at);
    }
    if (!used_summary_) scanDataSection();
    resolveEmptyChunkTimes();
    later_start_.assign(units_.size() + 1, UINT64_MAX);
    for (size_t i = units_.size(); i-- > 0;) later_start_[i] = std::min(later_start_[i + 1], units_[i].start_time);
  } catch (...) {
    if (lz4_) LZ4F_freeDecompressionContext(static_cast<LZ4F_dctx*>(lz4_));
    ::close(fd_);
    throw;
  }
}

void McapFile::resolveEmptyChunkTimes() {
  // The specification gives a chunk without messages the times 0 and 0; taken at its word such a chunk would
  // make every chunk before it load at once. Its real times come from its records; an empty one is dropped.
  std::vector<Unit> kept;
  for (Unit u : units_) {
    if (u.chunk && u.start_time == 0 && u.end_time == 0) {
      const uint8_t* records;
      size_t n;
      std::vector<McapMessage> msgs;
      const auto keep = chunkRecords(u, &records, &n);
      parseMessages(records, n, u.offset, true, &msgs, keep);
      if (msgs.empty()) continue;
      u.start_time = UINT64_MAX;
      for (const McapMessage& m : msgs) {
        u.start_time = std::min(u.start_time, m.log_time);
        u.end_time = std::max(u.end_time, m.log_time);
      }
    }
    kept.push_back(u);
  }
  units_ = std::move(kept);
}

std::string McapFile::chunkCompression(uint64_t offset, uint64_t length) const {
  uint8_t head[kRecordHead + 64] = {};
  const uint64_t n = std::min<uint64_t>(sizeof(head), length);
  readAt(offset, head, n);
  Fields f{head + kRecordHead, n - kRecordHead};
  for (int i = 0; i < 3; ++i) f.num<uint64_t>();
  f.num<uint32_t>();
  const std::string compression = f.str();
  if (!f.ok) fail("Chunk record's compression name is cut off", offset);
  return compression.empty() ? "none" : compression;
}

McapFile::~McapFile() {
  if (lz4_) LZ4F_freeDecompressionContext(static_cast<LZ4F_dctx*>(lz4_));
  ::close(fd_);
}

void McapFile::readAt(uint64_t offset, void* out, size_t n) const {
  for (size_t done = 0; done < n;) {
    const ssize_t got = ::pread(fd_, static_cast<uint8_t*>(out) + done, n - done, static_cast<off_t>(offset + done));
    if (got <= 0) fail(got == 0 ? "unexpected end of file" : std::string("read error: ") + std::strerror(errno), offset + done);
    done += static_cast<size_t>(got);
  }
}

std::shared_ptr<std::vector<uint8_t>> McapFile::buffer(size_t n) const {
  for (auto& b : pool_)
    if (b.use_count() == 1) {
      if (b->size() < n) b->resize(n);
      return b;
    }
  auto b = std::make_shared<std::vector<uint8_t>>(n);
  if (pool_.size() < 8) pool_.push_back(b);
  return b;
}

std::shared_ptr<std::vector<uint8_t>> McapFile::readRecord(uint64_t offset, uint64_t length) const {
  std::shared_ptr<std::vector<uint8_t>> buf;
  try {
    buf = std::make_shared<std::vector<uint8_t>>(length);
  } catch (const std::bad_alloc&) {
    fail("cannot allocate the " + std::to_string(length) + "-byte record", offset);
  }
  readAt(offset, buf->data(), length);
  return buf;
}

void McapFile::readSummary(uint64_t begin, uint64_t end) {
  uint64_t chunk_count = 0, message_count = 0;
  bool have_statistics = false;
  std::vector<Unit> chunks;
  const auto summary = readRecord(begin, end - begin);
  // The summary's byte at file offset `at` (begin <= at <= end). Not a base pointer moved back by `begin`: that
  // points outside the buffer (undefined, and null for an empty summary; found by fuzz_mcap).
  const auto byteAt = [&](uint64_t at) { return summary->data() + (at - begin); };
  for (uint64_t at = begin; at < end;) {
    if (end - at < kRecordHead) fail("summary record header runs past the summary", at);
    const uint8_t op = *byteAt(at);
    uint64_t len;
    std::memcpy(&len, byteAt(at) + 1, 8);
    if (len > end - at - kRecordHead) fail("summary record runs past the summary", at);
    Fields f{byteAt(at) + kRecordHead, len};
    if (op == kSchema || op == kChannel) {
      parseDefinitions(byteAt(at), kRecordHead + len, at, false);
    } else if (op == kChunkIndex) {
      Unit u;
      u.chunk = true;
      u.start_time = f.num<uint64_t>();
      u.end_time = f.num<uint64_t>();
      u.offset = f.num<uint64_t>();
      u.length = f.num<uint64_t>();
      uint8_t op_at = 0;
      if (f.ok && u.offset >= 8 && u.offset < size_ && u.length <= size_ - u.offset && u.length >= kRecordHead + 40)
        readAt(u.offset, &op_at, 1);
      if (op_at != kChunk) fail("ChunkIndex points at no Chunk record", at);
      chunks.push_back(u);
    } else if (op == kStatistics) {
      message_count = f.num<uint64_t>();
      f.num<uint16_t>();  // schemas
      f.num<uint32_t>();  // channels
      f.num<uint32_t>();  // attachments
      f.num<uint32_t>();  // metadata
      chunk_count = f.num<uint32_t>();
      have_statistics = f.ok;
    }
    at += kRecordHead + len;
  }
  // The index serves only when it covers every message: all chunks listed, no loose messages.
  if (!have_statistics || channels_.empty() || chunks.size() != chunk_count || (chunk_count == 0 && message_count > 0))
    return;
  std::sort(chunks.begin(), chunks.end(), [](const Unit& a, const Unit& b) { return a.offset < b.offset; });
  for (const Unit& u : chunks) noteCompression(chunkCompression(u.offset, u.length));
  units_ = std::move(chunks);
  used_summary_ = true;
}

void McapFile::scanDataSection() {
  schemas_.clear();
  channels_.clear();
  units_.clear();
  for (uint64_t at = 8; at < size_ - 8;) {
    if (size_ - 8 - at < kRecordHead) fail("truncated record header", at);
    uint8_t head[kRecordHead + 16];
    readAt(at, head, std::min<uint64_t>(sizeof(head), size_ - 8 - at));
    const uint8_t op = head[0];
    uint64_t len;
    std::memcpy(&len, head + 1, 8);
    if (len > size_ - 8 - at - kRecordHead) fail("truncated: record (opcode " + std::to_string(op) + ") runs past the end", at);
    if (op == kDataEnd || op == kFooter) break;
    if (op == kChunk) {
      Unit u{at, kRecordHead + len, 0, 0, true};
      Fields f{head + kRecordHead, std::min<uint64_t>(len, 16)};
      u.start_time = f.num<uint64_t>();
      u.end_time = f.num<uint64_t>();
      if (!f.ok) fail("Chunk record too short", at);
      const uint8_t* records;
      size_t n;
      noteCompression(chunkCompression(u.offset, u.length));
      const auto keep = chunkRecords(u, &records, &n);  // decompressed once here: it may hold schemas, channels
      parseDefinitions(records, n, at, true);
      units_.push_back(u);
    } else if (op == kMessage) {
      Fields f{head + kRecordHead, std::min<uint64_t>(len, 16)};
      f.num<uint16_t>();
      f.num<uint32_t>();
      const uint64_t log_time = f.num<uint64_t>();
      if (!f.ok) fail("Message record too short", at);
      units_.push_back({at, kRecordHead + len, log_time, log_time, false});
    } else if (op == kSchema || op == kChannel) {
      const auto rec = readRecord(at, kRecordHead + len);
      parseDefinitions(rec->data(), rec->size(), at, false);
    }
    at += kRecordHead + len;
  }
}

std::shared_ptr<const std::vector<uint8_t>> McapFile::chunkRecords(const Unit& u, const uint8_t** begin,
                                                                   size_t* size) const {
  std::shared_ptr<std::vector<uint8_t>> record;
  try {
    record = buffer(u.length);
  } catch (const std::bad_alloc&) {
    fail("cannot allocate the " + std::to_string(u.length) + "-byte Chunk", u.offset);
  }
  readAt(u.offset, record->data(), u.length);
  Fields f{record->data() + kRecordHead, u.length - kRecordHead};
  f.num<uint64_t>();
  f.num<uint64_t>();
  const uint64_t uncompressed_size = f.num<uint64_t>();
  const uint32_t crc = f.num<uint32_t>();
  const std::string compression = f.str();
  const uint64_t records_len = f.num<uint64_t>();
  if (!f.ok || records_len > f.n - f.at) fail("Chunk record's records run past the record", u.offset);
  const uint8_t* src = f.p + f.at;
  std::shared_ptr<std::vector<uint8_t>> out;
  if (compression.empty()) {
    if (records_len != uncompressed_size) fail("uncompressed Chunk's sizes disagree", u.offset);
    *begin = src;
    *size = records_len;
    out = std::move(record);
  } else {
    if (compression != "zstd" && compression != "lz4")
      fail("Chunk compression '" + compression + "' is not supported (expected none, lz4 or zstd)", u.offset);
    // A claimed size beyond what the compressed bytes can expand to is corruption, not a reason to allocate:
    // a zstd frame that states its size must state this one; otherwise a zstd block of 128 KiB takes at least
    // 4 bytes, an lz4 byte expands to at most 255.
    uint64_t bound = 255 * records_len + 64;
    if (compression == "zstd") {
      const unsigned long long stated = ZSTD_getFrameContentSize(src, records_len);
      bound = stated == ZSTD_CONTENTSIZE_UNKNOWN ? records_len * 32768 + 131072
              : stated == ZSTD_CONTENTSIZE_ERROR ? 0
                                                 : stated;
    }
    if (uncompressed_size > bound || uncompressed_size > (uint64_t{1} << 34))
      fail("Chunk claims " + std::to_string(uncompressed_size) + " uncompressed bytes from " +
               std::to_string(records_len) + " " + compression + " bytes",
           u.offset);
    try {
      out = buffer(uncompressed_size);
    } catch (const std::bad_alloc&) {
      fail("cannot allocate the Chunk's " + std::to_string(uncompressed_size) + " uncompressed bytes", u.offset);
    }
    if (compression == "zstd") {
      const size_t got = ZSTD_decompress(out->data(), uncompressed_size, src, records_len);
      if (ZSTD_isError(got) || got != uncompressed_size)
        fail(std::string("zstd Chunk does not decompress: ") +
                 (ZSTD_isError(got) ? ZSTD_getErrorName(got) : "wrong size"),
             u.offset);
    } else if (compression == "lz4") {
      if (!lz4_) {
        LZ4F_dctx* created = nullptr;
        if (LZ4F_isError(LZ4F_createDecompressionContext(&created, LZ4F_VERSION))) fail("lz4 context", u.offset);
        lz4_ = created;
      }
      LZ4F_dctx* ctx = static_cast<LZ4F_dctx*>(lz4_);
      LZ4F_resetDecompressionContext(ctx);
      size_t dst_at = 0, src_at = 0, hint = 1;
      while (hint != 0 && src_at < records_len) {
        size_t dst_n = uncompressed_size - dst_at, src_n = records_len - src_at;
        // The whole output buffer stays put: lz4 then decodes straight into it, with no internal copies. The
        // frame's own content checksum is skipped where the chunk's CRC checks the same bytes.
        LZ4F_decompressOptions_t opts{};
        opts.stableDst = 1;
        opts.skipChecksums = crc != 0;
        hint = LZ4F_decompress(ctx, out->data() + dst_at, &dst_n, src + src_at, &src_n, &opts);
        if (LZ4F_isError(hint)) {
          fail(std::string("lz4 Chunk does not decompress: ") + LZ4F_getErrorName(hint), u.offset);
        }
        dst_at += dst_n;
        src_at += src_n;
        if (dst_n == 0 && src_n == 0) break;
      }
      if (dst_at != uncompressed_size) fail("lz4 Chunk decompresses to the wrong size", u.offset);
    } else {
      fail("Chunk compression '" + compression + "' is not supported (expected none, lz4 or zstd)", u.offset);
    }
    *begin = out->data();
    *size = uncompressed_size;
  }
  // MCAP's CRC is zlib's CRC-32; ISA-L computes it with carry-less multiplication, ~5x zlib's speed.
  if (crc != 0 && crc32_gzip_refl(0, *begin, *size) != crc)
    fail("Chunk CRC mismatch (the records are corrupt)", u.offset);
  return out;
}

template <class OnRecord>
void McapFile::forEachRecord(const uint8_t* p, size_t n, uint64_t base, bool in_chunk, OnRecord on_record) const {
  for (size_t at = 0; at < n;) {
    const uint64_t where = in_chunk ? base : base + at;
    if (n - at < kRecordHead) fail("record header runs past its " + std::string(in_chunk ? "chunk" : "section"), where);
    const uint8_t op = p[at];
    uint64_t len;
    std::memcpy(&len, p + at + 1, 8);
    if (len > n - at - kRecordHead) fail("record runs past its " + std::string(in_chunk ? "chunk" : "section"), where);
    Fields f{p + at + kRecordHead, len};
    on_record(op, f, where);
    at += kRecordHead + len;
  }
}

void McapFile::parseDefinitions(const uint8_t* p, size_t n, uint64_t base, bool in_chunk) {
  forEachRecord(p, n, base, in_chunk, [&](uint8_t op, Fields& f, uint64_t where) {
    if (op == kSchema) {
      const uint16_t id = f.num<uint16_t>();
      McapSchema s;
      s.name = f.str();
      s.encoding = f.str();
      s.data = f.str();
      if (!f.ok) fail("Schema record too short", where);
      schemas_[id] = std::move(s);
    } else if (op == kChannel) {
      const uint16_t id = f.num<uint16_t>();
      McapChannel c;
      c.schema_id = f.num<uint16_t>();
      c.topic = f.str();
      c.message_encoding = f.str();
      f.skipMap();
      if (!f.ok) fail("Channel record too short", where);
      channels_[id] = std::move(c);
    }
  });
}

void McapFile::parseMessages(const uint8_t* p, size_t n, uint64_t base, bool in_chunk, std::vector<McapMessage>* out,
                             const std::shared_ptr<const std::vector<uint8_t>>& keep) const {
  forEachRecord(p, n, base, in_chunk, [&](uint8_t op, Fields& f, uint64_t where) {
    if (op != kMessage) return;
    McapMessage m;
    m.channel_id = f.num<uint16_t>();
    f.num<uint32_t>();  // sequence
    m.log_time = f.num<uint64_t>();
    f.num<uint64_t>();  // publish time
    if (!f.ok) fail("Message record too short", where);
    if (!channels_.count(m.channel_id))
      fail("Message on channel " + std::to_string(m.channel_id) + ", which no Channel record defines", where);
    m.data = f.p + f.at;
    m.size = f.n - f.at;
    m.file_offset = where;
    m.keep = keep;
    out->push_back(std::move(m));
  });
}

std::pair<uint64_t, uint64_t> McapFile::timeSpan() const {
  if (units_.empty()) return {0, 0};
  uint64_t last = 0;
  for (const Unit& u : units_) last = std::max(last, u.end_time);
  return {later_start_.front(), last};
}

bool McapFile::Cursor::next(McapMessage& out) {
  const McapFile& file = file_;
  while (next_unit_ < file.units_.size() &&
         (pending_.empty() || pending_.top().second.log_time > file.later_start_[next_unit_])) {
    const Unit& u = file.units_[next_unit_++];
    bytes_read_ = u.offset + u.length;
    std::vector<McapMessage> msgs;
    if (u.chunk) {
      const uint8_t* records;
      size_t n;
      const auto keep = file.chunkRecords(u, &records, &n);
      file.parseMessages(records, n, u.offset, true, &msgs, keep);
    } else {
      const auto record = file.readRecord(u.offset, u.length);
      file.parseMessages(record->data(), record->size(), u.offset, false, &msgs, record);
    }
    for (McapMessage& m : msgs) {
      // The merge relies on the chunk's declared times: a message outside them would come out of order.
      if (m.log_time < u.start_time || m.log_time > u.end_time)
        file.fail("Message log time " + std::to_string(m.log_time) + " outside its Chunk's declared range", u.offset);
      pending_.emplace(order_++, std::move(m));
    }
  }
  if (pending_.empty()) return false;
  out = pending_.top().second;
  pending_.pop();
  return true;
}

}  // namespace legslam::io::detail
