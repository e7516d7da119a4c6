#include "bag_file_check.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <vector>

#include "legslam/core/error.hpp"

namespace legslam::io::detail {
namespace {

// Record op codes of the bag 2.0 format.
constexpr uint8_t kOpMessageData = 0x02;
constexpr uint8_t kOpBagHeader = 0x03;
constexpr uint8_t kOpIndexData = 0x04;
constexpr uint8_t kOpChunk = 0x05;
constexpr uint8_t kOpChunkInfo = 0x06;
constexpr uint8_t kOpConnection = 0x07;

// Record headers are small (a few fields); anything larger is corruption, not data.
constexpr uint32_t kMaxHeaderLength = 1u << 20;

using Fields = std::map<std::string, std::string>;

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

class BagWalker {
 public:
  BagWalker(const std::string& path, std::FILE* file, uint64_t size)
      : path_(path), file_(file), size_(size) {}

  [[noreturn]] void truncated(uint64_t at, const std::string& what) const {
    throw Error("bag file '" + path_ + "' is truncated: " + what + " at byte " + std::to_string(at) +
                " extends past the end of the file (" + std::to_string(size_) +
                " bytes); the recording was probably interrupted (`rosbag reindex` may recover a copy)");
  }
  [[noreturn]] void corrupt(uint64_t at, const std::string& what) const {
    throw Error("bag file '" + path_ + "' is corrupt at byte " + std::to_string(at) + ": " + what);
  }

  // Reads through a window of kWindow bytes: consecutive small records (headers, IMU messages) come from
  // one read, while the data of large messages (point clouds) that the walk skips is never read, so checking
  // a bag of clouds reads a few percent of its bytes.
  void readAt(uint64_t pos, void* out, size_t n, const char* what) const {
    if (pos > size_ || n > size_ - pos) truncated(pos, what);
    if (n == 0) return;  // (an empty header or data block; memcpy must not see a null buffer)
    if (pos < cache_pos_ || pos - cache_pos_ > cache_.size() || n > cache_.size() - (pos - cache_pos_)) {
      constexpr size_t kWindow = 16 * 1024;
      cache_.resize(static_cast<size_t>(std::min<uint64_t>(std::max(n, kWindow), size_ - pos)));
      cache_pos_ = pos;
      if (fseeko(file_, static_cast<off_t>(pos), SEEK_SET) != 0 ||
          std::fread(cache_.data(), 1, cache_.size(), file_) != cache_.size()) {
        cache_.clear();
        throw Error("bag file '" + path_ + "': read error at byte " + std::to_string(pos) + ": " +
                    std::strerror(errno));
      }
    }
    std::memcpy(out, cache_.data() + (pos - cache_pos_), n);
  }
  uint32_t readU32(uint64_t pos, const char* what) const {
    uint8_t b[4];
    readAt(pos, b, 4, what);
    return uint32_t{b[0]} | uint32_t{b[1]} << 8 | uint32_t{b[2]} << 16 | uint32_t{b[3]} << 24;
  }

  // Parses "len name=value" fields; `base` is the byte offset of the header for messages.
  Fields parseFields(const std::vector<uint8_t>& h, uint64_t base) const {
    Fields fields;
    size_t q = 0;
    while (q < h.size()) {
      if (h.size() - q < 4) corrupt(base + q, "record header field length is cut off");
      uint32_t len;
      std::memcpy(&len, h.data() + q, 4);
      q += 4;
      if (len > h.size() - q)
        corrupt(base + q, "record header field of " + std::to_string(len) + " bytes exceeds its header");
      const auto begin = h.begin() + static_cast<std::ptrdiff_t>(q);
      const auto end = begin + len;
      const auto eq = std::find(begin, end, '=');
      if (eq == end || eq == begin) corrupt(base + q, "record header field without 'name='");
      fields[std::string(begin, eq)] = std::string(eq + 1, end);
      q += len;
    }
    return fields;
  }

  struct Record {
    uint64_t pos = 0;  // start of the record
    uint8_t op = 0;
    Fields fields;
    uint64_t data_pos = 0;  // start of the data block
    uint32_t data_len = 0;
    uint64_t end() const { return data_pos + data_len; }
  };

  // Reads one record's header and data length; `limit` bounds the record (end of file or of its chunk).
  Record readRecord(uint64_t pos, uint64_t limit, const char* context) const {
    Record r;
    r.pos = pos;
    if (limit - pos < 4) truncated(pos, std::string(context) + " record");
    const uint32_t header_len = readU32(pos, context);
    if (header_len > kMaxHeaderLength)
      corrupt(pos, "implausible record header length " + std::to_string(header_len));
    if (header_len > limit - pos - 4) truncated(pos, std::string(context) + " record header");
    std::vector<uint8_t> header(header_len);
    readAt(pos + 4, header.data(), header_len, context);
    r.fields = parseFields(header, pos + 4);
    const auto op = r.fields.find("op");
    if (op == r.fields.end() || op->second.size() != 1) corrupt(pos, "record without a one-byte 'op' field");
    r.op = static_cast<uint8_t>(op->second[0]);
    const uint64_t len_pos = pos + 4 + header_len;
    if (limit - len_pos < 4) truncated(len_pos, std::string(context) + " record data length");
    r.data_len = readU32(len_pos, context);
    r.data_pos = len_pos + 4;
    if (r.data_len > limit - r.data_pos) {
      if (limit == size_)
        truncated(pos, std::string(context) + " record of " + std::to_string(r.data_len) + " bytes");
      corrupt(pos, std::string(context) + " record of " + std::to_string(r.data_len) +
                       " bytes extends past its chunk");
    }
    return r;
  }

  uint64_t fieldUint(const Record& r, const char* name, size_t bytes) const {
    const auto it = r.fields.find(name);
    if (it == r.fields.end() || it->second.size() != bytes)
      corrupt(r.pos, "record (op " + std::to_string(r.op) + ") lacks a " + std::to_string(bytes) + "-byte '" +
                         name + "' field");
    uint64_t v = 0;
    for (size_t i = 0; i < bytes; ++i) v |= uint64_t{static_cast<uint8_t>(it->second[i])} << (8 * i);
    return v;
  }

  BagFileCheck walk() {
    BagFileCheck out;
    out.file_size = size_;
    out.version = 200;
    uint64_t pos = 13;
    uint64_t index_pos = 0;
    bool seen_header = false;
    std::vector<uint64_t> record_starts;  // top-level records, for the index position
    std::set<uint64_t> chunk_starts;
    // The most recent chunk, which the following index-data records describe.
    uint64_t chunk_size = 0;
    std::vector<uint32_t> chunk_message_offsets;  // sorted; only for uncompressed chunks
    bool chunk_walked = false;

    while (pos < size_) {
      const Record r = readRecord(pos, size_, "bag");
      record_starts.push_back(pos);
      switch (r.op) {
        case kOpBagHeader: {
          if (seen_header) corrupt(pos, "second bag header record");
          seen_header = true;
          index_pos = fieldUint(r, "index_pos", 8);
          if (index_pos == 0)
            throw Error("bag file '" + path_ +
                        "' is not indexed (the recording was interrupted?); run "
                        "`rosbag reindex` on it");
          if (index_pos >= size_) truncated(index_pos, "index (index_pos)");
          break;
        }
        case kOpChunk: {
          if (!seen_header) corrupt(pos, "chunk before the bag header");
          const auto comp = r.fields.find("compression");
          if (comp == r.fields.end()) corrupt(pos, "chunk record without 'compression'");
          if (comp->second != "none" && comp->second != "lz4" && comp->second != "bz2")
            corrupt(pos, "unknown chunk compression '" + comp->second + "'");
          chunk_size = fieldUint(r, "size", 4);
          out.compressions.insert(comp->second);
          ++out.chunks;
          chunk_starts.insert(pos);
          chunk_message_offsets.clear();
          chunk_walked = comp->second == "none";
          if (chunk_walked) {
            if (chunk_size != r.data_len)
              corrupt(pos, "uncompressed chunk of " + std::to_string(r.data_len) + " bytes declares size " +
                               std::to_string(chunk_size));
            uint64_t inner = r.data_pos;
            while (inner < r.end()) {
              const Record m = readRecord(inner, r.end(), "chunk");
              if (m.op != kOpMessageData && m.op != kOpConnection)
                corrupt(inner, "record with op " + std::to_string(m.op) + " inside a chunk");
              if (m.op == kOpMessageData) {
                fieldUint(m, "conn", 4);
                fieldUint(m, "time", 8);
                chunk_message_offsets.push_back(static_cast<uint32_t>(inner - r.data_pos));
              }
              inner = m.end();
            }
          } else if (chunk_size == 0 && r.data_len > 0) {
            corrupt(pos, "compressed chunk declares an uncompressed size of 0");
          }
          break;
        }
        case kOpIndexData: {
          if (chunk_starts.empty()) corrupt(pos, "index data before any chunk");
          if (fieldUint(r, "ver", 4) != 1) corrupt(pos, "index data version is not 1");
          fieldUint(r, "conn", 4);
          const uint64_t count = fieldUint(r, "count", 4);
          if (count * 12 != r.data_len)
            corrupt(pos, "index data of " + std::to_string(r.data_len) + " bytes for " +
                             std::to_string(count) + " entries");
          std::vector<uint8_t> entries(r.data_len);
          readAt(r.data_pos, entries.data(), entries.size(), "index data");
          for (uint64_t i = 0; i < count; ++i) {
            uint32_t offset;
            std::memcpy(&offset, entries.data() + i * 12 + 8, 4);
            const bool inside = chunk_walked ? std::binary_search(chunk_message_offsets.begin(),
                                                                  chunk_message_offsets.end(), offset)
                                             : offset < chunk_size;
            if (!inside)
              corrupt(pos, "index entry points to offset " + std::to_string(offset) +
                               ", which is not a message in its chunk");
          }
          break;
        }
        case kOpConnection: {
          fieldUint(r, "conn", 4);
          if (r.fields.count("topic") == 0) corrupt(pos, "connection record without 'topic'");
          std::vector<uint8_t> data(r.data_len);
          readAt(r.data_pos, data.data(), data.size(), "connection record");
          const Fields conn = parseFields(data, r.data_pos);
          if (conn.count("type") == 0 || conn.count("md5sum") == 0)
            corrupt(pos, "connection record without 'type' or 'md5sum'");
          break;
        }
        case kOpChunkInfo: {
          if (fieldUint(r, "ver", 4) != 1) corrupt(pos, "chunk info version is not 1");
          const uint64_t chunk_pos = fieldUint(r, "chunk_pos", 8);
          if (chunk_starts.count(chunk_pos) == 0)
            corrupt(pos, "chunk info points to byte " + std::to_string(chunk_pos) + ", which is not a chunk");
          const uint64_t count = fieldUint(r, "count", 4);
          if (count * 8 != r.data_len) corrupt(pos, "chunk info data size does not match its count");
          break;
        }
        default:
          corrupt(pos, "unknown record op " + std::to_string(r.op) + " at the top level");
      }
      if (!seen_header) corrupt(pos, "the first record is not the bag header");
      pos = r.end();
    }
    if (!seen_header) truncated(13, "bag header");
    if (!std::binary_search(record_starts.begin(), record_starts.end(), index_pos))
      corrupt(index_pos, "the bag header's index_pos is not the start of a record");
    return out;
  }

 private:
  std::string path_;
  std::FILE* file_;
  uint64_t size_;
  mutable std::vector<uint8_t> cache_;  // the read window (readAt)
  mutable uint64_t cache_pos_ = 0;
};

}  // namespace

BagFileCheck checkBagFile(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    throw Error("bag file '" + path + "' cannot be opened: " + std::strerror(errno));
  if (S_ISDIR(st.st_mode)) throw Error("bag file '" + path + "' is a directory, expected a ROS1 .bag file");
  std::unique_ptr<std::FILE, FileCloser> file(std::fopen(path.c_str(), "rb"));
  if (!file) throw Error("bag file '" + path + "' cannot be opened: " + std::strerror(errno));
  const uint64_t size = static_cast<uint64_t>(st.st_size);
  char magic[13] = {};
  const size_t got = std::fread(magic, 1, sizeof(magic), file.get());
  const std::string m(magic, got);
  if (m == "#ROSBAG V1.2\n") {  // legacy format: rosbag handles it, no structural walk here
    BagFileCheck out;
    out.file_size = size;
    out.version = 102;
    return out;
  }
  if (m != "#ROSBAG V2.0\n") {
    if (m.rfind("#ROSBAG", 0) == 0)
      throw Error("bag file '" + path + "' has an unsupported bag version '" + m.substr(0, m.find('\n')) +
                  "', expected #ROSBAG V2.0");
    throw Error("file '" + path +
                "' is not a ROS1 bag (it does not start with '#ROSBAG V2.0'; ROS2 bags are "
                "not supported)");
  }
  BagWalker walker(path, file.get(), size);
  return walker.walk();
}

}  // namespace legslam::io::detail
