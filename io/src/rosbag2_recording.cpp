#include "rosbag2_recording.hpp"

#include <sqlite3.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

#include "legslam/core/error.hpp"
#include "mcap_file.hpp"

namespace legslam::io::detail {
namespace {

namespace fs = std::filesystem;

bool isSqliteFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char head[16] = {};
  return in.read(head, 16) && std::memcmp(head, "SQLite format 3", 16) == 0;
}

// A rosbag2 MCAP file: one channel per topic; the schema carries the definition.
class McapSource : public Ros2File {
 public:
  explicit McapSource(const std::string& path) : file_(path) {
    for (const auto& [id, ch] : file_.channels()) {
      Ros2Topic t;
      t.name = ch.topic;
      t.encoding = ch.message_encoding;
      if (const auto s = file_.schemas().find(ch.schema_id); s != file_.schemas().end()) {
        t.type = s->second.name;
        t.definition = s->second.data;
        t.definition_encoding = s->second.encoding;
      }
      index_of_channel_[id] = topics_.size();
      topics_.push_back(std::move(t));
    }
    rewind();
  }
  const std::vector<Ros2Topic>& topics() const override { return topics_; }
  std::string storage() const override { return "mcap"; }
  std::vector<std::string> compressions() const override { return file_.compressions(); }
  std::pair<uint64_t, uint64_t> timeSpan() override { return file_.timeSpan(); }
  void rewind() override { cursor_ = std::make_unique<McapFile::Cursor>(file_); }
  bool next(Ros2Message& out) override {
    McapMessage m;
    if (!cursor_->next(m)) return false;
    out.topic = &topics_[index_of_channel_.at(m.channel_id)];
    out.log_time = m.log_time;
    out.data = m.data;
    out.size = m.size;
    out.file = &file_.path();
    out.offset = m.file_offset;
    out.row_id = false;
    out.keep = m.keep;
    return true;
  }

 private:
  McapFile file_;
  std::vector<Ros2Topic> topics_;
  std::map<uint16_t, size_t> index_of_channel_;
  std::unique_ptr<McapFile::Cursor> cursor_;
};

// A rosbag2 SQLite file (.db3): tables topics and messages, message_definitions from ROS 2 Iron on.
class SqliteSource : public Ros2File {
 public:
  explicit SqliteSource(const std::string& path) : path_(path) {
    try {
      open();
    } catch (...) {
      sqlite3_close(db_);  // the destructor does not run for a constructor that throws
      throw;
    }
  }
  ~SqliteSource() override {
    messages_.reset();
    sqlite3_close(db_);
  }
  const std::vector<Ros2Topic>& topics() const override { return topics_; }
  std::string storage() const override { return "sqlite3"; }
  std::vector<std::string> compressions() const override { return {}; }
  std::pair<uint64_t, uint64_t> timeSpan() override {
    Statement s(*this, "SELECT min(timestamp), max(timestamp) FROM messages");
    if (!s.step() || sqlite3_column_type(s.stmt, 0) == SQLITE_NULL) return {0, 0};
    return {static_cast<uint64_t>(sqlite3_column_int64(s.stmt, 0)), static_cast<uint64_t>(sqlite3_column_int64(s.stmt, 1))};
  }
  void rewind() override {
    messages_ = std::make_unique<Statement>(*this, "SELECT topic_id, timestamp, data, id FROM messages ORDER BY timestamp, id");
  }
  bool next(Ros2Message& out) override {
    if (!messages_) rewind();
    if (!messages_->step()) return false;
    sqlite3_stmt* st = messages_->stmt;
    const auto topic = index_of_id_.find(sqlite3_column_int64(st, 0));
    const int64_t id = sqlite3_column_int64(st, 3);
    if (topic == index_of_id_.end())
      throw Error("rosbag2 database '" + path_ + "': message id " + std::to_string(id) + " names topic id " +
                  std::to_string(sqlite3_column_int64(st, 0)) + ", which the topics table does not have");
    out.topic = &topics_[topic->second];
    out.log_time = static_cast<uint64_t>(sqlite3_column_int64(st, 1));
    out.data = static_cast<const uint8_t*>(sqlite3_column_blob(st, 2));
    out.size = static_cast<size_t>(sqlite3_column_bytes(st, 2));
    out.file = &path_;
    out.offset = static_cast<uint64_t>(id);
    out.row_id = true;
    out.keep.reset();
    return true;
  }

 private:
  void open() {
    if (sqlite3_open_v2(path_.c_str(), &db_, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) fail("cannot be opened");
    std::map<std::string, std::pair<std::string, std::string>> definitions;  // type -> encoding, text
    if (hasTable("message_definitions")) {
      Statement s(*this, "SELECT topic_type, encoding, encoded_message_definition FROM message_definitions");
      while (s.step()) definitions[s.text(0)] = {s.text(1), s.text(2)};
    }
    if (!hasTable("topics") || !hasTable("messages"))
      throw Error("rosbag2 database '" + path_ + "' is not a rosbag2 database (no topics/messages tables)");
    Statement s(*this, "SELECT id, name, type, serialization_format FROM topics ORDER BY id");
    while (s.step()) {
      Ros2Topic t;
      t.name = s.text(1);
      t.type = s.text(2);
      t.encoding = s.text(3);
      if (const auto d = definitions.find(t.type); d != definitions.end()) {
        t.definition_encoding = d->second.first;
        t.definition = d->second.second;
      }
      index_of_id_[sqlite3_column_int64(s.stmt, 0)] = topics_.size();
      topics_.push_back(std::move(t));
    }
  }
  struct Statement {
    Statement(SqliteSource& src, const char* sql) : src(src) {
      if (sqlite3_prepare_v2(src.db_, sql, -1, &stmt, nullptr) != SQLITE_OK) src.fail("cannot be queried");
    }
    ~Statement() { sqlite3_finalize(stmt); }
    bool step() {
      const int rc = sqlite3_step(stmt);
      if (rc == SQLITE_ROW) return true;
      if (rc != SQLITE_DONE) src.fail("cannot be read");
      return false;
    }
    std::string text(int col) {
      const unsigned char* t = sqlite3_column_text(stmt, col);
      return t ? reinterpret_cast<const char*>(t) : "";
    }
    SqliteSource& src;
    sqlite3_stmt* stmt = nullptr;
  };
  bool hasTable(const char* name) {
    Statement s(*this, "SELECT name FROM sqlite_master WHERE type='table'");
    while (s.step())
      if (s.text(0) == name) return true;
    return false;
  }
  [[noreturn]] void fail(const std::string& what) {
    throw Error("rosbag2 database '" + path_ + "' " + what + ": " + (db_ ? sqlite3_errmsg(db_) : "out of memory"));
  }

  std::string path_;
  sqlite3* db_ = nullptr;
  std::vector<Ros2Topic> topics_;
  std::map<int64_t, size_t> index_of_id_;
  std::unique_ptr<Statement> messages_;
};

std::unique_ptr<Ros2File> openFile(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw Error("rosbag2 file '" + path + "' does not exist");
  if (isMcapFile(path)) return std::make_unique<McapSource>(path);
  if (isSqliteFile(path)) return std::make_unique<SqliteSource>(path);
  throw Error("rosbag2 file '" + path + "' is neither MCAP nor SQLite (by its first bytes)");
}

// The files metadata.yaml lists, in order; its storage and compression checked.
std::vector<std::string> filesOfMetadata(const fs::path& dir) {
  const std::string meta = (dir / "metadata.yaml").string();
  YAML::Node info;
  try {
    info = YAML::LoadFile(meta)["rosbag2_bagfile_information"];
  } catch (const std::exception& e) {
    throw Error("rosbag2 metadata '" + meta + "' cannot be parsed: " + e.what());
  }
  if (!info || !info.IsMap()) throw Error("rosbag2 metadata '" + meta + "': no rosbag2_bagfile_information map");
  try {
    const std::string storage = info["storage_identifier"] ? info["storage_identifier"].as<std::string>() : "";
    if (storage != "mcap" && storage != "sqlite3")
      throw Error("rosbag2 metadata '" + meta + "': storage_identifier '" + storage +
                  "' is not supported (expected mcap or sqlite3)");
    const std::string compression = info["compression_format"] ? info["compression_format"].as<std::string>() : "";
    if (!compression.empty())
      throw Error("rosbag2 metadata '" + meta + "': compression_format '" + compression +
                  "' (rosbag2's own file/message compression) is not supported; decompress the recording with "
                  "`ros2 bag convert` or record with MCAP chunk compression instead");
    std::vector<std::string> files;
    if (const YAML::Node paths = info["relative_file_paths"]; paths && paths.IsSequence())
      for (const YAML::Node& p : paths) files.push_back((dir / p.as<std::string>()).string());
    if (files.empty()) throw Error("rosbag2 metadata '" + meta + "': relative_file_paths lists no file");
    for (const std::string& f : files)
      if (std::error_code ec; !fs::is_regular_file(f, ec))
        throw Error("rosbag2 metadata '" + meta + "': relative_file_paths names '" + f + "', which does not exist");
    return files;
  } catch (const YAML::Exception& e) {
    throw Error("rosbag2 metadata '" + meta + "': unexpected content: " + e.what());
  }
}

// The .mcap and .db3 files of a folder, in name order (no exceptions: an unreadable folder has none).
std::vector<std::string> recordingFiles(const fs::path& dir) {
  std::vector<std::string> files;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
    if (it->path().extension() == ".mcap" || it->path().extension() == ".db3") files.push_back(it->path().string());
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

bool isRosbag2(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    if (fs::is_regular_file(fs::path(path) / "metadata.yaml", ec)) return true;
    return !recordingFiles(path).empty();
  }
  if (fs::path(path).filename() == "metadata.yaml") return true;
  return isMcapFile(path) || isSqliteFile(path);
}

Rosbag2Recording::Rosbag2Recording(const std::string& path) : path_(path) {
  std::vector<std::string> files;
  fs::path p(path);
  if (p.filename() == "metadata.yaml") p = p.has_parent_path() ? p.parent_path() : fs::path(".");
  std::error_code ec;
  if (fs::is_directory(p, ec)) {
    if (fs::is_regular_file(p / "metadata.yaml", ec)) {
      files = filesOfMetadata(p);
    } else {
      // An interrupted `ros2 bag record` leaves its files without metadata.yaml: read them in name order.
      files = recordingFiles(p);
      if (files.empty()) throw Error("rosbag2 folder '" + path + "' has neither metadata.yaml nor .mcap/.db3 files");
      warnings_.push_back("rosbag2 folder '" + path + "' has no metadata.yaml; read its " +
                          std::to_string(files.size()) + " recording file(s) in name order");
    }
  } else if (fs::is_regular_file(p, ec)) {
    files.push_back(p.string());
  } else {
    throw Error("recording '" + path + "' does not exist");
  }
  std::map<std::string, size_t> index;
  for (const std::string& f : files) {
    files_.push_back(openFile(f));
    for (const Ros2Topic& t : files_.back()->topics()) {
      const auto [it, inserted] = index.emplace(t.name, topics_.size());
      if (inserted) {
        topics_.push_back(t);
      } else if (topics_[it->second].type != t.type) {
        throw Error("recording '" + path + "': topic '" + t.name + "' has type " + topics_[it->second].type +
                    " in one file and " + t.type + " in '" + f + "'");
      } else if (topics_[it->second].definition.empty()) {
        topics_[it->second].definition = t.definition;
        topics_[it->second].definition_encoding = t.definition_encoding;
      }
    }
  }
  std::sort(topics_.begin(), topics_.end(), [](const Ros2Topic& a, const Ros2Topic& b) { return a.name < b.name; });
}

std::pair<uint64_t, uint64_t> Rosbag2Recording::timeSpan() const {
  std::pair<uint64_t, uint64_t> span{UINT64_MAX, 0};
  for (const auto& f : files_) {
    const auto s = f->timeSpan();
    if (s.first == 0 && s.second == 0) continue;
    span.first = std::min(span.first, s.first);
    span.second = std::max(span.second, s.second);
  }
  return span.first == UINT64_MAX ? std::pair<uint64_t, uint64_t>{0, 0} : span;
}

std::string Rosbag2Recording::storage() const { return files_.front()->storage(); }

std::vector<std::string> Rosbag2Recording::compressions() const {
  std::vector<std::string> out;
  for (const auto& f : files_)
    for (const std::string& c : f->compressions())
      if (std::find(out.begin(), out.end(), c) == out.end()) out.push_back(c);
  return out;
}

Rosbag2Recording::Cursor::Cursor(Rosbag2Recording& rec, const std::vector<std::string>& topics) : rec_(rec) {
  for (size_t f = 0; f < rec.files_.size(); ++f) {
    std::vector<int> of;
    for (const Ros2Topic& t : rec.files_[f]->topics()) {
      int idx = -1;
      for (size_t i = 0; i < rec.topics_.size(); ++i)
        if (rec.topics_[i].name == t.name &&
            (topics.empty() || std::find(topics.begin(), topics.end(), t.name) != topics.end()))
          idx = static_cast<int>(i);
      of.push_back(idx);
    }
    topic_of_.push_back(std::move(of));
    rec.files_[f]->rewind();
    advance(f);
  }
}

void Rosbag2Recording::Cursor::advance(size_t file) {
  Ros2File& f = *rec_.files_[file];
  Head h{{}, file};
  while (f.next(h.msg)) {
    const int idx = topic_of_[file][static_cast<size_t>(h.msg.topic - f.topics().data())];
    if (idx < 0) continue;
    h.msg.topic = &rec_.topics_[static_cast<size_t>(idx)];
    heads_.push(std::move(h));
    return;
  }
}

bool Rosbag2Recording::Cursor::next(Ros2Message& out) {
  // The file whose message went out last moves on only now: its bytes were valid until this call.
  if (advance_next_ != SIZE_MAX) advance(advance_next_);
  advance_next_ = SIZE_MAX;
  if (heads_.empty()) return false;
  out = heads_.top().msg;
  advance_next_ = heads_.top().file;
  heads_.pop();
  return true;
}

}  // namespace legslam::io::detail
