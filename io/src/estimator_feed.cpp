#include "legslam/io/estimator_feed.hpp"

namespace legslam::io {

namespace {
ImuUnitCheckConfig unitCheckConfig(const RunConfig& config) {
  ImuUnitCheckConfig c;
  c.max_gap_s = config.estimator.imu.max_gap;
  return c;
}

std::array<bool, FeedItem::kKinds> waitedFor(const RunInputs& inputs) {
  const BagTopics& t = inputs.topics;
  const bool fk = inputs.fk.has_value();
  return waitedKinds(!fk && !t.leg_odometry.empty(), fk && !t.joint_states.empty(), fk && !t.foot_contacts.empty());
}
}  // namespace

EstimatorFeed::EstimatorFeed(Estimator& estimator, const RunConfig& config, RunInputs& inputs)
    : estimator_(estimator),
      inputs_(inputs),
      fk_imu_bias_(config.robot.estimator_imu_bias),
      imu_units_(inputs.topics.imu, unitCheckConfig(config)),
      imu_jumps_(inputs.topics.imu),
      leg_jumps_(inputs.topics.leg_odometry),
      joint_jumps_(inputs.topics.joint_states),
      scan_jumps_(inputs.topics.lidar),
      ordering_(waitedFor(inputs), config.input.reorder_window) {}

void EstimatorFeed::pushImu(const ImuSample& sample) {
  imu_jumps_.push(sample, sample.t, [this](ImuSample&& s) { ordering_.push(std::move(s)); });
}

void EstimatorFeed::pushLegOdometry(const LegOdometry& odometry) {
  leg_jumps_.push(odometry, odometry.t, [this](LegOdometry&& o) { ordering_.push(std::move(o)); });
}

void EstimatorFeed::pushJointState(const JointState& joints) {
  if (!inputs_.fk) return;
  joint_jumps_.push(joints, joints.t, [this](JointState&& j) { ordering_.pushJointState(std::move(j)); });
}

void EstimatorFeed::pushFootContacts(const JointState& contacts) {
  if (inputs_.fk) ordering_.pushFootContacts(contacts);
}

void EstimatorFeed::pushScan(Scan scan) {
  const double stamp = scan.stamp;
  scan_jumps_.push(std::move(scan), stamp, [this](Scan&& s) { ordering_.push(std::move(s)); });
}

void EstimatorFeed::pushGnss(const GnssPosition& fix) { ordering_.push(fix); }

void EstimatorFeed::finish() {
  imu_jumps_.flush([this](ImuSample&& s) { ordering_.push(std::move(s)); });
  leg_jumps_.flush([this](LegOdometry&& o) { ordering_.push(std::move(o)); });
  joint_jumps_.flush([this](JointState&& j) { ordering_.pushJointState(std::move(j)); });
  scan_jumps_.flush([this](Scan&& s) { ordering_.push(std::move(s)); });
  ordering_.finish();
}

std::vector<ScanResult> EstimatorFeed::deliver(FeedItem&& item) {
  switch (item.kind) {
    case FeedItem::Kind::kImu: {
      const ImuSample& s = std::get<ImuSample>(item.data);
      imu_units_.add(s);
      estimator_.addImu(s);
      if (inputs_.fk) inputs_.fk->addImu(s);
      return {};
    }
    case FeedItem::Kind::kLegOdometry:
      estimator_.addLegOdometry(std::get<LegOdometry>(item.data));
      return {};
    case FeedItem::Kind::kJointState:
      if (auto o = inputs_.fk->addJointState(std::get<JointState>(item.data))) estimator_.addLegOdometry(*o);
      return {};
    case FeedItem::Kind::kFootContacts:
      inputs_.fk->addFootContacts(std::get<JointState>(item.data));
      return {};
    case FeedItem::Kind::kGnss:
      estimator_.addGnss(std::get<GnssPosition>(item.data));
      return {};
    case FeedItem::Kind::kScan: break;
  }
  Scan& scan = std::get<Scan>(item.data);
  if (first_scan_ < 0) first_scan_ = scan.stamp;
  last_scan_ = scan.stamp;
  std::vector<ScanResult> r = estimator_.addScan(std::move(scan));
  // FK attitude from the estimator's bias-corrected IMU (robot.estimator_imu_bias, off by default: the
  // estimator's biases are not independent of the LiDAR lane's tilt, and feeding them made the FK
  // elevation worse on the full simulated loops, see docs/config.md).
  if (inputs_.fk && fk_imu_bias_) inputs_.fk->setImuBias(estimator_.currentBias());
  return r;
}

std::vector<ScanResult> EstimatorFeed::deliverReady() {
  std::vector<ScanResult> out;
  while (std::optional<FeedItem> item = ordering_.pop()) {
    std::vector<ScanResult> r = deliver(std::move(*item));
    out.insert(out.end(), r.begin(), r.end());
  }
  return out;
}

std::vector<ScanResult> EstimatorFeed::flush() {
  finish();
  std::vector<ScanResult> out = deliverReady();
  imu_units_.finish();
  return out;
}

std::vector<std::string> EstimatorFeed::warnings() const {
  std::vector<std::string> w = imu_units_.warnings();
  for (const std::string& s : {imu_jumps_.warning(), leg_jumps_.warning(), joint_jumps_.warning(),
                               scan_jumps_.warning(), ordering_.warning()}) {
    if (!s.empty()) w.push_back(s);
  }
  return w;
}

}  // namespace legslam::io
