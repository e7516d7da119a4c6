// ROS 2 recordings (MCAP and SQLite rosbag2) read without ROS 2, checked against recordings written by an
// independent implementation: scripts/ros2-fixtures/write.mjs (npm's @mcap/core and
// @foxglove/rosmsg2-serialization, Debian's sqlite3, lz4 and zstd) converts ROS 1 bags (a simulated one and
// real public data) into every variant; legslam must read the same measurements from each as from the ROS 1
// bag, and `legslam run` must write the same trajectory bytes.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "../../io/src/cdr_reader.hpp"
#include "../../io/src/ros2_schema.hpp"
#include "legslam/core/error.hpp"
#include "legslam/io/bag_reader.hpp"
#include "legslam/io/config_loader.hpp"

namespace fs = std::filesystem;
using namespace legslam;
using namespace legslam::io;

namespace {

const std::string kData = LEGSLAM_DATA_DIR;
const std::string kSource = LEGSLAM_SOURCE_DIR;

int sh(const std::string& cmd) { return std::system(cmd.c_str()); }

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Every measurement the reader delivers, printed exactly (hex floats; scan points as a hash of their
// values), one stream per kind: the order within a topic is the recording's, while messages of different
// topics with equal receive times may come in either order in either format.
struct Transcript {
  std::ostringstream scans, imu, odom, joints, contacts, gt;
  static uint64_t hash(uint64_t h, const void* p, size_t n) {  // FNV-1a
    for (size_t i = 0; i < n; ++i) h = (h ^ static_cast<const uint8_t*>(p)[i]) * 1099511628211ull;
    return h;
  }
  MeasurementSink sink() {
    MeasurementSink s;
    s.on_scan = [this](Scan&& scan) {
      uint64_t h = 14695981039346656037ull;
      for (const auto& p : scan.points) {
        const float f[5] = {p.x, p.y, p.z, p.intensity, p.time};
        h = hash(hash(h, f, sizeof(f)), &p.ring, sizeof(p.ring));
      }
      scans << std::hexfloat << scan.stamp << " " << scan.points.size() << " " << scan.has_time << scan.has_ring
            << " " << h << "\n";
    };
    s.on_imu = [this](const ImuSample& m) {
      imu << std::hexfloat << m.t << " " << m.acc.transpose() << " " << m.gyro.transpose();
      if (m.orientation) imu << " " << m.orientation->coeffs().transpose();
      imu << "\n";
    };
    s.on_leg_odometry = [this](const LegOdometry& o) {
      odom << std::hexfloat << o.t << " " << o.pose.t.transpose() << " " << o.pose.q.coeffs().transpose() << " "
           << o.linear_velocity.transpose() << " " << o.covariance.has_value() << "\n";
    };
    s.on_joint_state = [this](const JointState& j) {
      joints << std::hexfloat << j.t << " " << j.names.size();
      for (double x : j.position) joints << " " << x;
      for (double x : j.velocity) joints << " " << x;
      joints << "\n";
    };
    s.on_foot_contacts = [this](const JointState& j) {
      contacts << std::hexfloat << j.t;
      for (double x : j.effort) contacts << " " << x;
      contacts << "\n";
    };
    s.on_ground_truth = [this](const StampedPose& p) {
      gt << std::hexfloat << p.t << " " << p.pose.t.transpose() << " " << p.pose.q.coeffs().transpose() << "\n";
    };
    return s;
  }
  std::string str() const {
    return "[scans]\n" + scans.str() + "[imu]\n" + imu.str() + "[odom]\n" + odom.str() + "[joints]\n" +
           joints.str() + "[contacts]\n" + contacts.str() + "[gt]\n" + gt.str();
  }
};

class Rosbag2Reader : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("legslam_ros2_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    ASSERT_TRUE(fs::exists(kSource + "/scripts/ros2-fixtures/node_modules"))
        << "the fixture writer's npm packages are missing: run scripts/setup";
    ASSERT_EQ(sh(std::string(LEGSLAM_BINARY) + " sim --world factory --seed 7 --duration-s 8 --out " +
                 (dir_ / "sim").string() + " > /dev/null"),
              0);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  /// The simulated bag converted by the independent writer (once per name).
  static fs::path convert(const std::string& name, const std::string& args, const fs::path& bag = {}) {
    const fs::path out = dir_ / name;
    if (!fs::exists(out)) {
      const std::string cmd = "node " + kSource + "/scripts/ros2-fixtures/write.mjs " +
                              (bag.empty() ? (dir_ / "sim" / "data.bag") : bag).string() + " " + out.string() + " " +
                              args + " > " + (dir_ / (name + ".log")).string() + " 2>&1";
      EXPECT_EQ(sh(cmd), 0) << cmd << "\n" << readFile(dir_ / (name + ".log"));
    }
    return out;
  }
  static std::string transcript(const std::string& path, BagReadStats* stats = nullptr) {
    const RunConfig config = loadConfig((dir_ / "sim" / "config.yaml").string());
    BagTopics topics = config.topics;
    topics.ground_truth = "/ground_truth";
    Transcript t;
    const BagReadStats s = readBag(path, topics, t.sink());
    if (stats) *stats = s;
    return t.str();
  }
  static std::string reference() {
    static const std::string ref = transcript((dir_ / "sim" / "data.bag").string());
    return ref;
  }
  static fs::path dir_;
};
fs::path Rosbag2Reader::dir_;

std::string firstDifference(const std::string& a, const std::string& b) {
  std::istringstream ia(a), ib(b);
  std::string la, lb;
  for (size_t line = 1;; ++line) {
    const bool ga = static_cast<bool>(std::getline(ia, la)), gb = static_cast<bool>(std::getline(ib, lb));
    if (!ga && !gb) return "";
    if (la != lb || ga != gb)
      return "line " + std::to_string(line) + ": '" + la.substr(0, 120) + "' vs '" + lb.substr(0, 120) + "'";
  }
}

}  // namespace

TEST(CdrReader, AlignsFieldsFromTheEndOfTheHeaderInBothByteOrders) {
  // uint8 1, uint32 0x01020304 (3 pad bytes), uint16 7, float64 1.5 (6 pad bytes: aligned to 8 counted from
  // the end of the header), per the CDR rules of the OMG DDS-XTypes spec (XCDR1).
  const uint8_t le[] = {0, 1, 0, 0, 1, 0, 0, 0, 4, 3, 2, 1, 7, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0xF8, 0x3F};
  const uint8_t be[] = {0, 0, 0, 0, 1, 0, 0, 0, 1, 2, 3, 4, 0, 7, 0, 0, 0, 0, 0, 0, 0x3F, 0xF8, 0, 0, 0, 0, 0, 0};
  for (const auto* msg : {le, be}) {
    detail::CdrReader r(msg, sizeof(le));
    EXPECT_EQ(r.u8(), 1);
    EXPECT_EQ(r.u32(), 0x01020304u);
    EXPECT_EQ(r.u16(), 7);
    EXPECT_EQ(r.f64(), 1.5);
    EXPECT_THROW(r.u8(), detail::CdrError);
  }
  const uint8_t pl[] = {0, 3, 0, 0};
  EXPECT_THROW(detail::CdrReader(pl, 4), detail::CdrError);
}

TEST(CdrReader, ShortMessageNamesTheOffset) {
  const uint8_t msg[] = {0, 1, 0, 0, 9, 0, 0, 0, 'a', 'b'};  // a string that claims 9 bytes
  detail::CdrReader r(msg, sizeof(msg));
  try {
    r.string();
    FAIL();
  } catch (const detail::CdrError& e) {
    EXPECT_NE(std::string(e.what()).find("offset 8"), std::string::npos) << e.what();
  }
}

TEST(Ros2Schema, AcceptsTheDefinitionRos2Writes) {
  // sensor_msgs/msg/Imu as ROS 2 Jazzy defines it, comments and constants included.
  const std::string imu =
      "# This is a message to hold data from an IMU\nstd_msgs/Header header # time\n\n"
      "geometry_msgs/Quaternion orientation\nfloat64[9] orientation_covariance # Row major about x, y, z\n"
      "geometry_msgs/Vector3 angular_velocity\nfloat64[9] angular_velocity_covariance\n"
      "geometry_msgs/Vector3 linear_acceleration\nfloat64[9] linear_acceleration_covariance\n"
      "================================================================================\n"
      "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"
      "================================================================================\n"
      "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
      "================================================================================\n"
      "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";
  EXPECT_EQ(detail::ros2SchemaMismatch("sensor_msgs/Imu", imu), "");
  std::string f32 = imu;
  f32.replace(f32.find("float64 y 0"), 11, "float32 y 0");
  EXPECT_NE(detail::ros2SchemaMismatch("sensor_msgs/Imu", f32).find("Quaternion field 2"), std::string::npos);
  EXPECT_EQ(detail::ros1TypeName("sensor_msgs/msg/PointCloud2"), "sensor_msgs/PointCloud2");
}

TEST_F(Rosbag2Reader, EveryVariantGivesTheRos1BagsMeasurements) {
  const std::string ref = reference();
  ASSERT_GT(ref.size(), 1000u);
  const std::pair<const char*, const char*> variants[] = {
      {"plain.mcap", "--format mcap --compression none"},
      {"lz4.mcap", "--format mcap --compression lz4 --chunk-size 200000"},
      {"zstd_nosummary.mcap", "--format mcap --compression zstd --no-summary"},
      {"unchunked.mcap", "--format mcap --no-chunks"},
      {"split_mcap", "--format rosbag2-mcap --compression zstd --split-messages 4000"},
      {"split_db3", "--format rosbag2-sqlite --split-messages 5000"},
      {"old_db3", "--format rosbag2-sqlite --no-definitions --no-leading-slash"},
      {"bigendian.mcap", "--format mcap --big-endian-topic /imu/data --big-endian-topic /points_raw"},
  };
  for (const auto& [name, args] : variants) {
    const fs::path rec = convert(name, args);
    BagReadStats stats;
    const std::string got = transcript(rec.string(), &stats);
    EXPECT_EQ(firstDifference(got, ref), "") << name;
    EXPECT_GT(stats.scans, 10u) << name;
  }
}

TEST_F(Rosbag2Reader, SummaryCountsMatchTheRos1Bag) {
  const BagSummary ref = summarizeBag((dir_ / "sim" / "data.bag").string());
  const BagSummary s = summarizeBag(convert("split_mcap", "--format rosbag2-mcap --compression zstd --split-messages 4000").string());
  EXPECT_EQ(s.format, "rosbag2 mcap (" + std::to_string((s.messages + 3999) / 4000) + " files)");
  EXPECT_EQ(s.compression, "zstd");
  EXPECT_EQ(s.messages, ref.messages);
  ASSERT_EQ(s.topics.size(), ref.topics.size());
  for (size_t i = 0; i < ref.topics.size(); ++i) {
    EXPECT_EQ(s.topics[i].name, ref.topics[i].name);
    EXPECT_EQ(s.topics[i].type, ref.topics[i].type);
    EXPECT_EQ(s.topics[i].count, ref.topics[i].count);
    EXPECT_DOUBLE_EQ(s.topics[i].first_time, ref.topics[i].first_time);
    EXPECT_EQ(s.topics[i].point_fields, ref.topics[i].point_fields);
  }
}

TEST_F(Rosbag2Reader, RunWritesTheSameTrajectoryBytes) {
  const fs::path mcap = convert("lz4.mcap", "--format mcap --compression lz4 --chunk-size 200000");
  const fs::path db3 = convert("split_db3", "--format rosbag2-sqlite --split-messages 5000");
  std::string ref;
  for (const fs::path& in : {dir_ / "sim" / "data.bag", mcap, db3}) {
    const fs::path out = dir_ / ("run_" + in.filename().string());
    const std::string cmd = std::string(LEGSLAM_BINARY) + " run " + in.string() + " --config " +
                            (dir_ / "sim" / "config.yaml").string() + " --out " + out.string() +
                            " --mode parallel --no-map --quiet";
    ASSERT_EQ(sh(cmd), 0) << cmd;
    const std::string traj = readFile(out / "trajectory.tum");
    ASSERT_GT(traj.size(), 100u);
    if (ref.empty()) ref = traj;
    else EXPECT_EQ(traj, ref) << in;
  }
}

TEST_F(Rosbag2Reader, RealPublicBagConvertedReadsTheSamePoses) {
  // evo's ROS_example.bag (real data, recorded by others): its three PoseStamped topics.
  const std::string bag = kData + "/rosbag/ROS_example.bag";
  const fs::path rec = convert("ros_example", "--format rosbag2-mcap --compression lz4", bag);
  for (const char* topic : {"groundtruth", "/ORB-SLAM", "S-PTAM"}) {
    const Trajectory a = readPoseTopic(bag, topic), b = readPoseTopic(rec.string(), topic);
    ASSERT_EQ(a.size(), b.size()) << topic;
    for (size_t i = 0; i < a.size(); ++i) {
      ASSERT_EQ(a[i].t, b[i].t) << topic << " " << i;
      ASSERT_EQ(a[i].pose.t, b[i].pose.t) << topic << " " << i;
    }
  }
  EXPECT_EQ(readPoseTopic(rec.string(), "groundtruth").size(), 12765u);  // the data README's count
}

// Bad input: one line naming the file (and topic / offset), never a crash.
TEST_F(Rosbag2Reader, BadRecordingsGiveOneLineErrors) {
  const std::string plain = convert("plain.mcap", "--format mcap --compression none").string();
  const std::string bytes = readFile(plain);
  auto write = [&](const std::string& name, const std::string& content) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << content;
    return p.string();
  };
  auto error = [&](const std::string& path) {
    try {
      transcript(path);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  auto expectError = [&](const std::string& path, const std::string& what) {
    const std::string e = error(path);
    EXPECT_NE(e.find(what), std::string::npos) << e;
    EXPECT_NE(e.find(path), std::string::npos) << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  };
  expectError(write("truncated.mcap", bytes.substr(0, bytes.size() / 2)), "truncated");
  // A byte of the first chunk's records flipped: the chunk's CRC no longer matches.
  std::string corrupt = bytes;
  corrupt[corrupt.size() / 3] ^= 0x55;
  expectError(write("crc.mcap", corrupt), "CRC");
  // An unknown chunk compression and message encoding (same-length names patched in).
  const std::string lz4 = readFile(convert("lz4.mcap", "--format mcap --compression lz4 --chunk-size 200000"));
  std::string lz5 = lz4;
  for (size_t at = 0; (at = lz5.find(std::string("\3\0\0\0lz4", 7), at)) != std::string::npos; at += 7) lz5[at + 6] = '5';
  expectError(write("lz5.mcap", lz5), "compression 'lz5'");
  std::string xdr = bytes;
  for (size_t at = 0; (at = xdr.find(std::string("\3\0\0\0cdr", 7), at)) != std::string::npos; at += 7) xdr[at + 4] = 'x';
  expectError(write("xdr.mcap", xdr), "message encoding 'xdr'");
  // metadata.yaml naming a file that is not there.
  const fs::path split = convert("split_mcap", "--format rosbag2-mcap --compression zstd --split-messages 4000");
  const fs::path broken = dir_ / "missing_split";
  fs::create_directories(broken);
  fs::copy_file(split / "metadata.yaml", broken / "metadata.yaml");
  expectError(broken.string(), "does not exist");
  // A CDR message shorter than its schema, and a definition that disagrees (SQLite makes both easy).
  const fs::path db3 = convert("one_db3", "--format rosbag2-sqlite");
  fs::path file;
  for (const auto& e : fs::directory_iterator(db3))
    if (e.path().extension() == ".db3") file = e.path();
  ASSERT_FALSE(file.empty());
  const fs::path shortmsg = dir_ / "short.db3", schema = dir_ / "schema.db3";
  fs::copy_file(file, shortmsg);
  fs::copy_file(file, schema);
  ASSERT_EQ(sh("sqlite3 " + shortmsg.string() +
               " \"UPDATE messages SET data = substr(data, 1, 40) WHERE id = (SELECT min(m.id) FROM messages m JOIN "
               "topics t ON m.topic_id = t.id WHERE t.name = '/imu/data')\""),
            0);
  const std::string e = error(shortmsg.string());
  EXPECT_NE(e.find("topic '/imu/data'"), std::string::npos) << e;
  EXPECT_NE(e.find("offset"), std::string::npos) << e;
  ASSERT_EQ(sh("sqlite3 " + schema.string() +
               " \"UPDATE message_definitions SET encoded_message_definition = replace(encoded_message_definition, "
               "'float64[9] orientation_covariance', 'float32[9] orientation_covariance') WHERE topic_type = "
               "'sensor_msgs/msg/Imu'\""),
            0);
  const std::string es = error(schema.string());
  EXPECT_NE(es.find("topic '/imu/data'"), std::string::npos) << es;
  EXPECT_NE(es.find("orientation_covariance"), std::string::npos) << es;
  expectError(write("garbage.mcap", std::string("\x89MCAP0\r\n", 8) + std::string(100, 'x')), "MCAP file");
}

// legslam's own MCAP writer (`sim --format mcap`): an independent reader (@mcap/core's stream and indexed
// readers, rosmsg2-serialization's CDR decoder, in scripts/ros2-fixtures/check.mjs) accepts it message for
// message against the ROS 1 bag of the same seed, and legslam reads the same measurements from it.
TEST_F(Rosbag2Reader, SimulatedMcapPassesAnIndependentReader) {
  for (const char* compress : {"", " --lz4"}) {
    const fs::path out = dir_ / (std::string("sim_mcap") + (compress[0] ? "_zstd" : ""));
    ASSERT_EQ(sh(std::string(LEGSLAM_BINARY) + " sim --world factory --seed 7 --duration-s 8 --format mcap" + compress +
                 " --out " + out.string() + " > /dev/null"),
              0);
    const fs::path mcap = out / "data.mcap";
    const std::string log = (dir_ / "check.log").string();
    EXPECT_EQ(sh("node " + kSource + "/scripts/ros2-fixtures/check.mjs " + (dir_ / "sim" / "data.bag").string() + " " +
                 mcap.string() + " > " + log + " 2>&1"),
              0)
        << readFile(log);
    EXPECT_NE(readFile(log).find("summary: "), std::string::npos) << readFile(log);  // indexed reader used
    EXPECT_EQ(firstDifference(transcript(mcap.string()), reference()), "") << compress;
    EXPECT_EQ(summarizeBag(mcap.string()).compression, compress[0] ? "zstd" : "none");
  }
}

// `legslam convert` on real public bags (evo's examples: PoseStamped topics; /tf and /tf_static): the
// independent reader accepts every message field by field, and legslam reads the same poses back.
TEST_F(Rosbag2Reader, ConvertedRealBagsPassAnIndependentReader) {
  for (const char* name : {"tf_example", "ROS_example"}) {
    const std::string bag = kData + "/rosbag/" + name + ".bag";
    const fs::path mcap = dir_ / (std::string(name) + "_converted.mcap");
    ASSERT_EQ(sh(std::string(LEGSLAM_BINARY) + " convert " + bag + " " + mcap.string() + " --zstd > /dev/null"), 0);
    const std::string log = (dir_ / "check.log").string();
    EXPECT_EQ(sh("node " + kSource + "/scripts/ros2-fixtures/check.mjs " + bag + " " + mcap.string() + " > " + log +
                 " 2>&1"),
              0)
        << readFile(log);
  }
  const Trajectory a = readPoseTopic(kData + "/rosbag/ROS_example.bag", "S-PTAM");
  const Trajectory b = readPoseTopic((dir_ / "ROS_example_converted.mcap").string(), "S-PTAM");
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i].pose.t, b[i].pose.t) << i;
  // An output that cannot be written: one line, exit 1, nothing left behind.
  const fs::path bad = dir_ / "no_such_dir" / "x.mcap";
  EXPECT_NE(sh(std::string(LEGSLAM_BINARY) + " convert " + kData + "/rosbag/tf_example.bag " + bad.string() +
               " 2> /dev/null"),
            0);
  EXPECT_FALSE(fs::exists(bad));
  // The input as the output is refused before anything is written.
  const fs::path copy = dir_ / "self.bag";
  fs::copy_file(kData + "/rosbag/tf_example.bag", copy);
  EXPECT_NE(sh(std::string(LEGSLAM_BINARY) + " convert " + copy.string() + " " + copy.string() + " 2> /dev/null"), 0);
  EXPECT_EQ(readFile(copy), readFile(kData + "/rosbag/tf_example.bag"));
}
