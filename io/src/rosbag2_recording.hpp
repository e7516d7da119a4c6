#pragma once
// A ROS 2 recording read without ROS 2: a rosbag2 folder (metadata.yaml and its .mcap or .db3 files, split
// recordings included), a single .mcap file, or a single .db3 file, recognised by content. Messages of all
// files come out in log-time order (merged across files), still CDR-encoded. Private to legslam_io.
#include <cstdint>
#include <memory>
#include <queue>
#include <string>
#include <vector>

namespace legslam::io::detail {

struct Ros2Topic {
  std::string name;
  std::string type;        ///< ROS 2 spelling, e.g. "sensor_msgs/msg/Imu"
  std::string encoding;    ///< message encoding, "cdr" for every rosbag2 recording legslam reads
  std::string definition;  ///< the message definition the file carries ("" when it carries none)
  std::string definition_encoding;  ///< "ros2msg", "ros2idl" or ""
};

struct Ros2Message {
  const Ros2Topic* topic = nullptr;
  uint64_t log_time = 0;  ///< receive time, ns
  const uint8_t* data = nullptr;
  size_t size = 0;
  const std::string* file = nullptr;  ///< the file it came from
  uint64_t offset = 0;                ///< its byte offset (MCAP) or message id (SQLite)
  bool row_id = false;                ///< offset is an SQLite message id
  /// "file 'F' byte offset N" or "file 'F' message id N", for errors.
  std::string where() const {
    return "file '" + (file ? *file : std::string()) + (row_id ? "' message id " : "' byte offset ") +
           std::to_string(offset);
  }
  std::shared_ptr<const void> keep;  ///< holds the bytes `data` points at
};

/// One file of a recording (MCAP or SQLite).
class Ros2File {
 public:
  virtual ~Ros2File() = default;
  virtual const std::vector<Ros2Topic>& topics() const = 0;
  virtual std::string storage() const = 0;  ///< "mcap" or "sqlite3"
  virtual std::vector<std::string> compressions() const = 0;
  /// Earliest and latest log time (ns); {0, 0} without messages.
  virtual std::pair<uint64_t, uint64_t> timeSpan() = 0;
  /// Restarts the pass over this file's messages in log-time order.
  virtual void rewind() = 0;
  /// The next message; false at the end. `data` stays valid until the next call (or while `keep` lives).
  virtual bool next(Ros2Message& out) = 0;
};

class Rosbag2Recording {
 public:
  /// Throws legslam::Error naming the path for a missing path, a folder with neither metadata.yaml nor
  /// recording files, metadata.yaml naming a missing file or an unsupported storage/compression, a file
  /// that is neither MCAP nor SQLite, or two files disagreeing on a topic's type.
  explicit Rosbag2Recording(const std::string& path);

  const std::string& path() const { return path_; }
  const std::vector<Ros2Topic>& topics() const { return topics_; }  ///< by name, once each
  std::string storage() const;
  std::vector<std::string> compressions() const;
  const std::vector<std::string>& warnings() const { return warnings_; }
  /// Earliest and latest log time (ns) over all files.
  std::pair<uint64_t, uint64_t> timeSpan() const;
  size_t files() const { return files_.size(); }

  /// One merged pass over the messages of the given topics (all when empty), in log-time order.
  class Cursor {
   public:
    Cursor(Rosbag2Recording& rec, const std::vector<std::string>& topics);
    bool next(Ros2Message& out);

   private:
    struct Head {
      Ros2Message msg;
      size_t file;
    };
    struct Later {
      bool operator()(const Head& a, const Head& b) const {
        return a.msg.log_time != b.msg.log_time ? a.msg.log_time > b.msg.log_time : a.file > b.file;
      }
    };
    void advance(size_t file);
    Rosbag2Recording& rec_;
    std::vector<std::vector<int>> topic_of_;  // per file, per file topic: index in rec_.topics_ or -1 (unwanted)
    size_t advance_next_ = SIZE_MAX;          // the file whose message was handed out last
    std::priority_queue<Head, std::vector<Head>, Later> heads_;
  };

 private:
  std::string path_;
  std::vector<std::unique_ptr<Ros2File>> files_;
  std::vector<Ros2Topic> topics_;
  std::vector<std::string> warnings_;
};

/// True when `path` is a ROS 2 recording: a folder holding metadata.yaml (or .mcap/.db3 files), a
/// metadata.yaml, or a file beginning with the MCAP or SQLite magic.
bool isRosbag2(const std::string& path);

}  // namespace legslam::io::detail
