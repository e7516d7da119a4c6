#pragma once
// Reading MCAP files (the container of ROS 2 recordings since Iron), by the MCAP format specification:
// records of [opcode u8][length u64][content], little-endian; messages either loose in the data section or
// in chunks (uncompressed, lz4 frame or zstd; CRC-checked when the writer stored one). The summary section's
// schemas, channels, statistics and chunk index are used when present and complete; otherwise the data
// section is scanned. Messages come out in log-time order (file order for equal times), merged across
// overlapping chunks, with only the overlapping chunks held in memory. Chunks are read with pread into
// buffers (not memory-mapped: mapping a file page by page costs more than copying it, most of all in VMs).
// Private to legslam_io.
#include <algorithm>
#include <cstdint>
#include <map>
#include <memory>
#include <queue>
#include <string>
#include <vector>

namespace legslam::io::detail {

struct McapSchema {
  std::string name, encoding, data;  ///< e.g. "sensor_msgs/msg/Imu", "ros2msg", the definition text
};
struct McapChannel {
  uint16_t schema_id = 0;
  std::string topic, message_encoding;  ///< e.g. "/imu", "cdr"
};

/// One message; data points into the chunk (or record) buffer that `keep` holds.
struct McapMessage {
  uint16_t channel_id = 0;
  uint64_t log_time = 0;  ///< ns
  const uint8_t* data = nullptr;
  size_t size = 0;
  uint64_t file_offset = 0;  ///< of the Message record (inside its chunk's records for chunked files)
  std::shared_ptr<const std::vector<uint8_t>> keep;
};

class McapFile {
 public:
  /// Opens and indexes the file. Throws legslam::Error naming the file (and the byte offset) when it is
  /// missing, not MCAP, truncated, or its records are inconsistent.
  explicit McapFile(const std::string& path);
  ~McapFile();
  McapFile(const McapFile&) = delete;
  McapFile& operator=(const McapFile&) = delete;

  const std::string& path() const { return path_; }
  const std::string& profile() const { return profile_; }
  const std::map<uint16_t, McapSchema>& schemas() const { return schemas_; }
  const std::map<uint16_t, McapChannel>& channels() const { return channels_; }
  /// Chunk compressions seen ("none", "lz4", "zstd"); empty for a file without chunks.
  const std::vector<std::string>& compressions() const { return compressions_; }
  bool usedSummary() const { return used_summary_; }
  uint64_t size() const { return size_; }
  /// Earliest and latest log time (ns) of the file's messages; {0, 0} for a file without messages.
  std::pair<uint64_t, uint64_t> timeSpan() const;

  /// A pass over all messages in log-time order.
  class Cursor {
   public:
    explicit Cursor(const McapFile& file) : file_(file) {}
    /// The next message, false at the end. Throws legslam::Error for a corrupt chunk or record.
    bool next(McapMessage& out);
    /// Bytes of the file behind the units read so far (for progress).
    uint64_t bytesRead() const { return bytes_read_; }

   private:
    struct Later {
      bool operator()(const std::pair<uint64_t, McapMessage>& a, const std::pair<uint64_t, McapMessage>& b) const {
        return a.second.log_time != b.second.log_time ? a.second.log_time > b.second.log_time : a.first > b.first;
      }
    };
    const McapFile& file_;
    size_t next_unit_ = 0;
    uint64_t order_ = 0, bytes_read_ = 0;
    std::priority_queue<std::pair<uint64_t, McapMessage>, std::vector<std::pair<uint64_t, McapMessage>>, Later>
        pending_;
  };

 private:
  friend class Cursor;
  // A chunk or a loose message, in file order, with the earliest log time it holds.
  struct Unit {
    uint64_t offset = 0, length = 0, start_time = 0, end_time = 0;
    bool chunk = false;
  };
  void readSummary(uint64_t summary_start, uint64_t summary_end);
  void resolveEmptyChunkTimes();
  std::string chunkCompression(uint64_t offset, uint64_t length) const;  // "none", "lz4", "zstd", ...
  void noteCompression(const std::string& c) {
    if (std::find(compressions_.begin(), compressions_.end(), c) == compressions_.end()) compressions_.push_back(c);
  }
  void scanDataSection();
  // The records of a chunk (read, decompressed and CRC-checked), in the returned buffer at [*begin, +*size).
  std::shared_ptr<const std::vector<uint8_t>> chunkRecords(const Unit& u, const uint8_t** begin,
                                                           size_t* size) const;
  // n bytes at offset (n must lie within the file).
  void readAt(uint64_t offset, void* out, size_t n) const;
  std::shared_ptr<std::vector<uint8_t>> readRecord(uint64_t offset, uint64_t length) const;
  // A buffer of at least n bytes, reused once no message holds it (fresh megabytes cost page faults).
  std::shared_ptr<std::vector<uint8_t>> buffer(size_t n) const;
  // Calls on_record(opcode, fields, offset) for each record of [p, p + n), bounds-checked; `base` is the file
  // offset of p (of the chunk, for in_chunk records).
  template <class OnRecord>
  void forEachRecord(const uint8_t* p, size_t n, uint64_t base, bool in_chunk, OnRecord on_record) const;
  // Schema and Channel records (top level or inside a chunk) into schemas_ / channels_.
  void parseDefinitions(const uint8_t* p, size_t n, uint64_t base, bool in_chunk);
  // Message records appended to *out, each holding `keep` (the buffer p lies in).
  void parseMessages(const uint8_t* p, size_t n, uint64_t base, bool in_chunk, std::vector<McapMessage>* out,
                     const std::shared_ptr<const std::vector<uint8_t>>& keep) const;
  [[noreturn]] void fail(const std::string& what, uint64_t offset) const;

  std::string path_, profile_;
  int fd_ = -1;
  mutable void* lz4_ = nullptr;
  mutable std::vector<std::shared_ptr<std::vector<uint8_t>>> pool_;  // one LZ4F decompression context for all chunks (its buffers are megabytes)
  uint64_t size_ = 0;
  std::map<uint16_t, McapSchema> schemas_;
  std::map<uint16_t, McapChannel> channels_;
  std::vector<std::string> compressions_;
  std::vector<Unit> units_;
  std::vector<uint64_t> later_start_;  // smallest start_time of units_[i..]
  bool used_summary_ = false;
};

/// True when the file at `path` begins with the MCAP magic (a content check, not the extension).
bool isMcapFile(const std::string& path);

}  // namespace legslam::io::detail
