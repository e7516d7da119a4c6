#pragma once
// Writing MCAP files as rosbag2 does (profile "ros2", ros2msg schemas, CDR messages), the mirror of
// mcap_file.hpp: Schema and Channel records ahead of the chunk that first uses them, Message records in
// chunks of ~1 MiB (uncompressed, lz4 frame or zstd; each with its CRC-32) each followed by its message
// indexes, then the summary (schemas,
// channels, statistics, chunk index) and the footer. Private to legslam_io.
#include <cstdint>
#include <fstream>
#include <map>
#include <string>
#include <vector>

namespace legslam::io::detail {

class McapWriter {
 public:
  /// compression: "" (none), "lz4" or "zstd". Throws legslam::Error naming the path when it cannot be created.
  McapWriter(const std::string& path, const std::string& compression);
  ~McapWriter();  ///< closes (errors swallowed; call close() to see them)
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  /// One message of `type` (ROS 2 spelling) on `topic`, received at log_time (ns); data is its CDR.
  void write(const std::string& topic, const std::string& type, uint64_t log_time, const std::vector<uint8_t>& data);
  /// Flushes the last chunk and writes the summary and footer. Idempotent.
  void close();

 private:
  struct Channel {
    uint16_t id;
    uint32_t sequence = 0;
    uint64_t count = 0;
  };
  struct ChunkRef {
    uint64_t start, end, offset, length, compressed, uncompressed;
    std::string index_offsets;  // the ChunkIndex's message_index_offsets map entries
    uint64_t index_length;
  };
  void flushChunk();
  void put(const std::string& bytes);

  std::string path_, compression_;
  std::ofstream out_;
  uint64_t offset_ = 0;
  bool open_ = false;
  std::map<std::string, uint16_t> schema_ids_;  // type -> id
  std::map<std::string, Channel> channels_;     // topic -> channel
  std::string summary_schemas_, summary_channels_;
  std::string chunk_;  // Message records of the open chunk
  std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> chunk_index_;  // channel -> (log time, offset)
  uint64_t chunk_start_ = 0, chunk_end_ = 0, message_count_ = 0, first_time_ = 0, last_time_ = 0;
  std::vector<ChunkRef> chunks_;
};

}  // namespace legslam::io::detail
