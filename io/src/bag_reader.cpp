#include "legslam/io/bag_reader.hpp"

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <nav_msgs/Odometry.h>
#include <sensor_msgs/NavSatFix.h>
#include <rosbag/bag.h>
#include <rosbag/exceptions.h>
#include <rosbag/view.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/PointCloud2.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "bag_file_check.hpp"
#include "borrowed_point_cloud.hpp"
#include "legslam/core/error.hpp"
#include "legslam/io/pointcloud2.hpp"
#include "legslam/io/ros_messages.hpp"
#include "ros_conversions.hpp"

namespace legslam::io {
namespace {

constexpr const char* kPointCloud2 = "sensor_msgs/PointCloud2";
constexpr const char* kImu = "sensor_msgs/Imu";
constexpr const char* kOdometry = "nav_msgs/Odometry";
constexpr const char* kJointState = "sensor_msgs/JointState";
constexpr const char* kPoseStamped = "geometry_msgs/PoseStamped";
constexpr const char* kPoseWithCovStamped = "geometry_msgs/PoseWithCovarianceStamped";
constexpr const char* kNavSatFix = "sensor_msgs/NavSatFix";

enum class Role { kLidar, kImu, kLegOdometry, kJointStates, kFootContacts, kGroundTruth, kGnss };

const char* roleName(Role r) {
  switch (r) {
    case Role::kLidar:
      return "lidar";
    case Role::kImu:
      return "imu";
    case Role::kLegOdometry:
      return "leg_odometry";
    case Role::kJointStates:
      return "joint_states";
    case Role::kFootContacts:
      return "foot_contacts";
    case Role::kGroundTruth:
      return "ground_truth";
    case Role::kGnss:
      return "gnss";
  }
  return "?";
}

std::vector<std::string> acceptedTypes(Role r) {
  switch (r) {
    case Role::kLidar:
      return {kPointCloud2};
    case Role::kImu:
      return {kImu};
    case Role::kLegOdometry:
      return {kOdometry};
    case Role::kJointStates:
    case Role::kFootContacts:
      return {kJointState};
    case Role::kGroundTruth:
      return {kOdometry, kPoseStamped, kPoseWithCovStamped};
    case Role::kGnss:
      return {kNavSatFix};
  }
  return {};
}

std::string stripSlash(const std::string& t) { return (!t.empty() && t[0] == '/') ? t.substr(1) : t; }

std::string joinTypes(const std::vector<std::string>& types) {
  std::string s;
  for (size_t i = 0; i < types.size(); ++i) s += (i ? " or " : "") + types[i];
  return s;
}

// A bag opened after the structural check, with its connections grouped by topic.
struct OpenedBag {
  std::string path;
  detail::BagFileCheck check;
  rosbag::Bag bag;
  std::map<std::string, std::string> topic_types;  // bag topic name -> datatype
  std::map<std::string, std::string> topic_md5;

  // The bag's spelling of `topic` (leading '/' optional); empty when absent.
  std::string find(const std::string& topic) const {
    for (const auto& [name, type] : topic_types)
      if (name == topic) return name;
    for (const auto& [name, type] : topic_types)
      if (stripSlash(name) == stripSlash(topic)) return name;
    return {};
  }

  // find(), but throws when absent.
  std::string resolve(const std::string& topic, const std::string& role) const {
    if (std::string name = find(topic); !name.empty()) return name;
    std::string available;
    for (const auto& [name, type] : topic_types) available += (available.empty() ? "" : ", ") + name;
    throw Error("bag file '" + path + "': " + role + " topic '" + topic + "' is not in the bag (topics: " +
                (available.empty() ? std::string("none") : available) + ")");
  }
};

void openBag(OpenedBag& ob, const std::string& path) {
  ob.path = path;
  ob.check = detail::checkBagFile(path);
  try {
    ob.bag.open(path, rosbag::bagmode::Read);
    rosbag::View all(ob.bag);
    for (const rosbag::ConnectionInfo* c : all.getConnections()) {
      const auto it = ob.topic_types.find(c->topic);
      if (it != ob.topic_types.end() && it->second != c->datatype)
        throw Error("bag file '" + path + "': topic '" + c->topic + "' has connections of two types, " +
                    it->second + " and " + c->datatype);
      ob.topic_types[c->topic] = c->datatype;
      ob.topic_md5[c->topic] = c->md5sum;
    }
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error("bag file '" + path + "' cannot be read: " + e.what());
  }
}

// Per-topic problem counters, turned into one warning line each at the end.
struct TopicIssues {
  size_t non_finite = 0, bad_sizes = 0, zero_stamps = 0, cleared_vectors = 0;
  double first_time = 0;
};

struct ReadContext {
  const OpenedBag& ob;
  BagReadStats& stats;
  std::map<std::string, TopicIssues> issues;
  bool any_time = false;

  void noteTime(double t) {
    if (!any_time) {
      stats.first_time = stats.last_time = t;
      any_time = true;
    }
    stats.first_time = std::min(stats.first_time, t);
    stats.last_time = std::max(stats.last_time, t);
  }
  // Header stamp, or the bag receive time when the stamp is zero (some drivers leave it unset).
  double stamp(const ros::Time& header, const rosbag::MessageInstance& m) {
    bool zero = false;
    const double t = stampOr(header, m.getTime().toSec(), &zero);
    if (zero) {
      TopicIssues& is = issues[m.getTopic()];
      if (is.zero_stamps++ == 0 && is.non_finite == 0) is.first_time = t;
    }
    return t;
  }
  void dropped(const rosbag::MessageInstance& m, bool sizes) {
    TopicIssues& is = issues[m.getTopic()];
    if (is.non_finite + is.bad_sizes == 0) is.first_time = m.getTime().toSec();
    (sizes ? is.bad_sizes : is.non_finite)++;
    ++stats.dropped_messages;
  }
  void finish() {
    for (const auto& [topic, is] : issues) {
      std::ostringstream w;
      w.precision(15);
      if (is.non_finite)
        w << "topic " << topic << ": dropped " << is.non_finite
          << " message(s) with NaN/inf or invalid values (first at bag time " << is.first_time << ")";
      if (is.bad_sizes)
        w << (w.tellp() > 0 ? "; " : "") << "topic " << topic << ": dropped " << is.bad_sizes
          << " JointState message(s) whose vector sizes disagree with 'name' or whose positions are not "
             "finite";
      if (is.cleared_vectors)
        w << (w.tellp() > 0 ? "; " : "") << "topic " << topic << ": cleared non-finite velocity/effort in "
          << is.cleared_vectors << " JointState message(s)";
      if (is.zero_stamps)
        w << (w.tellp() > 0 ? "; " : "") << "topic " << topic << ": " << is.zero_stamps
          << " message(s) had a zero header stamp; their bag receive time was used";
      if (w.tellp() > 0) stats.warnings.push_back(w.str());
    }
  }
};

template <typename Msg>
boost::shared_ptr<Msg> instantiateChecked(const OpenedBag& ob, const rosbag::MessageInstance& m) {
  boost::shared_ptr<Msg> msg = m.instantiate<Msg>();
  if (!msg)
    throw Error("bag file '" + ob.path + "': topic '" + m.getTopic() + "' has type " + m.getDataType() +
                " with md5sum " + m.getMD5Sum() + ", which does not match this build's definition (" +
                ros::message_traits::md5sum<Msg>() + ")");
  return msg;
}

// The converters of ros_messages.hpp, with the bag's bookkeeping: fallback stamps, drop counts.
bool convertJointState(ReadContext& ctx, const rosbag::MessageInstance& m, JointState* out) {
  const auto msg = instantiateChecked<sensor_msgs::JointState>(ctx.ob, m);
  bool cleared = false;
  std::optional<JointState> j = jointStateFromMsg(*msg, ctx.stamp(msg->header.stamp, m), &cleared);
  if (!j) {
    ctx.dropped(m, true);
    return false;
  }
  if (cleared) ctx.issues[m.getTopic()].cleared_vectors++;
  *out = std::move(*j);
  return true;
}

bool convertPose(ReadContext& ctx, const rosbag::MessageInstance& m, StampedPose* out) {
  const std::string& type = m.getDataType();
  std::optional<Pose3> pose;
  if (type == kPoseStamped) {
    const auto msg = instantiateChecked<geometry_msgs::PoseStamped>(ctx.ob, m);
    pose = poseFromMsg(msg->pose);
    out->t = ctx.stamp(msg->header.stamp, m);
  } else if (type == kPoseWithCovStamped) {
    const auto msg = instantiateChecked<geometry_msgs::PoseWithCovarianceStamped>(ctx.ob, m);
    pose = poseFromMsg(msg->pose.pose);
    out->t = ctx.stamp(msg->header.stamp, m);
  } else {
    const auto msg = instantiateChecked<nav_msgs::Odometry>(ctx.ob, m);
    pose = poseFromMsg(msg->pose.pose);
    out->t = ctx.stamp(msg->header.stamp, m);
  }
  if (!pose) {
    ctx.dropped(m, false);
    return false;
  }
  out->pose = *pose;
  return true;
}

template <typename Out, typename Msg, typename Convert>
bool convertChecked(ReadContext& ctx, const rosbag::MessageInstance& m, Out* out, Convert convert) {
  const auto msg = instantiateChecked<Msg>(ctx.ob, m);
  std::optional<Out> v = convert(*msg, ctx.stamp(msg->header.stamp, m));
  if (!v) {
    ctx.dropped(m, false);
    return false;
  }
  *out = std::move(*v);
  return true;
}

bool convertImu(ReadContext& ctx, const rosbag::MessageInstance& m, ImuSample* out) {
  return convertChecked<ImuSample, sensor_msgs::Imu>(ctx, m, out, imuFromMsg);
}

bool convertOdometry(ReadContext& ctx, const rosbag::MessageInstance& m, LegOdometry* out) {
  return convertChecked<LegOdometry, nav_msgs::Odometry>(ctx, m, out, legOdometryFromMsg);
}

bool convertNavSatFix(ReadContext& ctx, const rosbag::MessageInstance& m, GnssFix* out) {
  const auto msg = instantiateChecked<sensor_msgs::NavSatFix>(ctx.ob, m);
  *out = gnssFromMsg(*msg, ctx.stamp(msg->header.stamp, m));
  return true;
}

// Decoded straight from the bag's buffer (BorrowedPointCloud2), before the bag reads on.
Scan convertCloud(ReadContext& ctx, const rosbag::MessageInstance& m) {
  const auto msg = instantiateChecked<detail::BorrowedPointCloud2>(ctx.ob, m);
  size_t dropped = 0;
  Scan scan = detail::decodeCloud(*msg, msg->data, msg->data_size, ctx.stamp(msg->header.stamp, m),
                                  "bag file '" + ctx.ob.path + "' topic '" + m.getTopic() + "'", &dropped);
  ctx.stats.dropped_points += dropped;
  return scan;
}

void checkType(const OpenedBag& ob, const std::string& topic, Role role) {
  const std::string& type = ob.topic_types.at(topic);
  const std::vector<std::string> accepted = acceptedTypes(role);
  if (std::find(accepted.begin(), accepted.end(), type) == accepted.end())
    throw Error("bag file '" + ob.path + "': " + roleName(role) + " topic '" + topic + "' has type " + type +
                ", expected " + joinTypes(accepted));
}

boost::function<bool(const rosbag::ConnectionInfo*)> topicSetQuery(const std::set<std::string>& topics) {
  return [topics](const rosbag::ConnectionInfo* c) { return topics.count(c->topic) > 0; };
}

}  // namespace

BagReadStats readBag(const std::string& path, const BagTopics& topics, const MeasurementSink& sink) {
  OpenedBag ob;
  openBag(ob, path);

  const std::pair<Role, const std::string*> configured[] = {{Role::kLidar, &topics.lidar},
                                                            {Role::kImu, &topics.imu},
                                                            {Role::kLegOdometry, &topics.leg_odometry},
                                                            {Role::kJointStates, &topics.joint_states},
                                                            {Role::kFootContacts, &topics.foot_contacts},
                                                            {Role::kGroundTruth, &topics.ground_truth},
                                                            {Role::kGnss, &topics.gnss}};
  BagReadStats stats;
  std::map<std::string, std::vector<Role>> roles_of_topic;  // one topic may serve several roles
  for (const auto& [role, name] : configured) {
    if (name->empty()) continue;
    if (role == Role::kLegOdometry && topics.leg_odometry_optional && ob.find(*name).empty()) {
      stats.missing_optional.push_back(*name);
      continue;
    }
    const std::string resolved = ob.resolve(*name, roleName(role));
    checkType(ob, resolved, role);
    roles_of_topic[resolved].push_back(role);
  }

  ReadContext ctx{ob, stats, {}, false};
  if (roles_of_topic.empty()) return stats;
  std::set<std::string> wanted;
  for (const auto& [t, r] : roles_of_topic) wanted.insert(t);

  const std::string* current_topic = nullptr;
  bool in_callback = false;
  try {
    rosbag::View view(ob.bag, topicSetQuery(wanted));
    const double t0 = view.getBeginTime().toSec();
    const double span = std::max(view.getEndTime().toSec() - t0, 1e-9);
    size_t n = 0;
    for (const rosbag::MessageInstance& m : view) {
      current_topic = &m.getTopic();
      const std::vector<Role>& roles = roles_of_topic.at(m.getTopic());
      // Progress now and then: every 256 messages and at every scan (scans are the slow part).
      if (sink.on_progress && ((++n % 256) == 0 || roles.front() == Role::kLidar)) {
        in_callback = true;
        const bool go_on = sink.on_progress(std::clamp((m.getTime().toSec() - t0) / span, 0.0, 1.0));
        in_callback = false;
        if (!go_on) {
          stats.stopped_early = true;
          break;
        }
      }
      for (Role role : roles) {
        switch (role) {
          case Role::kLidar: {
            Scan scan = convertCloud(ctx, m);
            ++stats.scans;
            ctx.noteTime(scan.stamp);
            in_callback = true;
            if (sink.on_scan) sink.on_scan(std::move(scan));
            break;
          }
          case Role::kImu: {
            ImuSample s;
            if (!convertImu(ctx, m, &s)) break;
            ++stats.imu;
            ctx.noteTime(s.t);
            in_callback = true;
            if (sink.on_imu) sink.on_imu(s);
            break;
          }
          case Role::kLegOdometry: {
            LegOdometry o;
            if (!convertOdometry(ctx, m, &o)) break;
            ++stats.leg_odometry;
            ctx.noteTime(o.t);
            in_callback = true;
            if (sink.on_leg_odometry) sink.on_leg_odometry(o);
            break;
          }
          case Role::kJointStates:
          case Role::kFootContacts: {
            JointState j;
            if (!convertJointState(ctx, m, &j)) break;
            ctx.noteTime(j.t);
            in_callback = true;
            if (role == Role::kJointStates) {
              ++stats.joint_states;
              if (sink.on_joint_state) sink.on_joint_state(j);
            } else {
              ++stats.foot_contacts;
              if (sink.on_foot_contacts) sink.on_foot_contacts(j);
            }
            break;
          }
          case Role::kGroundTruth: {
            StampedPose p;
            if (!convertPose(ctx, m, &p)) break;
            ++stats.ground_truth;
            ctx.noteTime(p.t);
            in_callback = true;
            if (sink.on_ground_truth) sink.on_ground_truth(p);
            break;
          }
          case Role::kGnss: {
            GnssFix f;
            if (!convertNavSatFix(ctx, m, &f)) break;
            ++stats.gnss;
            ctx.noteTime(f.t);
            in_callback = true;
            if (sink.on_gnss) sink.on_gnss(f);
            break;
          }
        }
        in_callback = false;
      }
    }
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    if (in_callback) throw;  // the caller's exception, not a bag problem
    throw Error("bag file '" + path + "'" +
                (current_topic ? " topic '" + *current_topic + "'" : std::string()) +
                ": cannot read message: " + e.what());
  }
  if (!stats.stopped_early && sink.on_progress) sink.on_progress(1.0);
  ctx.finish();
  return stats;
}

Trajectory readPoseTopic(const std::string& bag_path, const std::string& topic) {
  OpenedBag ob;
  openBag(ob, bag_path);
  const std::string resolved = ob.resolve(topic, "pose");
  const std::string& type = ob.topic_types.at(resolved);
  if (type != kPoseStamped && type != kOdometry && type != kPoseWithCovStamped)
    throw Error("bag file '" + bag_path + "': pose topic '" + resolved + "' has type " + type +
                ", expected " + joinTypes({kPoseStamped, kPoseWithCovStamped, kOdometry}));
  BagReadStats stats;
  ReadContext ctx{ob, stats, {}, false};
  Trajectory traj;
  try {
    rosbag::View view(ob.bag, topicSetQuery({resolved}));
    traj.reserve(view.size());
    for (const rosbag::MessageInstance& m : view) {
      StampedPose p;
      if (convertPose(ctx, m, &p)) traj.push_back(p);
    }
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error("bag file '" + bag_path + "' topic '" + resolved + "': cannot read message: " + e.what());
  }
  if (traj.empty())
    throw Error("bag file '" + bag_path + "': pose topic '" + resolved + "' has no valid messages");
  std::stable_sort(traj.begin(), traj.end(),
                   [](const StampedPose& a, const StampedPose& b) { return a.t < b.t; });
  return traj;
}

BagSummary summarizeBag(const std::string& path) {
  OpenedBag ob;
  openBag(ob, path);
  BagSummary s;
  s.path = path;
  for (const std::string& c : ob.check.compressions) {
    s.compression += (s.compression.empty() ? "" : "+") + c;
    if (c != "none") s.compressed = true;
  }
  if (s.compression.empty()) s.compression = ob.check.version == 102 ? "unknown (bag format 1.2)" : "none";
  try {
    rosbag::View all(ob.bag);
    s.messages = all.size();
    if (s.messages > 0) {
      s.start_time = all.getBeginTime().toSec();
      s.end_time = all.getEndTime().toSec();
      s.duration = s.end_time - s.start_time;
    }
    for (const auto& [topic, type] : ob.topic_types) {
      TopicSummary ts;
      ts.name = topic;
      ts.type = type;
      rosbag::View view(ob.bag, topicSetQuery({topic}));
      ts.count = view.size();
      if (ts.count > 0) {
        ts.first_time = view.getBeginTime().toSec();
        ts.last_time = view.getEndTime().toSec();
        if (ts.count > 1 && ts.last_time > ts.first_time)
          ts.rate_hz = static_cast<double>(ts.count - 1) / (ts.last_time - ts.first_time);
        if (type == kPointCloud2) {
          const auto msg = instantiateChecked<sensor_msgs::PointCloud2>(ob, *view.begin());
          ts.point_field_descs = detail::toFieldDescs(msg->fields);
          for (const auto& f : ts.point_field_descs)
            ts.point_fields.push_back(f.name + ":" + pointFieldTypeName(f.datatype));
        }
      }
      s.topics.push_back(ts);
    }
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error("bag file '" + path + "' cannot be summarized: " + e.what());
  }
  return s;
}

}  // namespace legslam::io
