#include "legslam/io/estimator_feed.hpp"

namespace legslam::io {

namespace {
ImuUnitCheckConfig unitCheckConfig(const RunConfig& config) {
  ImuUnitCheckConfig c;
  c.max_gap_s = config.estimator.imu.max_gap;
  return c;
}
}  // namespace

EstimatorFeed::EstimatorFeed(Estimator& estimator, const RunConfig& config, RunInputs& inputs)
    : estimator_(estimator),
      inputs_(inputs),
      fk_imu_bias_(config.robot.estimator_imu_bias),
      imu_units_(inputs.topics.imu, unitCheckConfig(config)),
      imu_jumps_(inputs.topics.imu),
      leg_jumps_(inputs.topics.leg_odometry.empty() ? inputs.topics.joint_states : inputs.topics.leg_odometry),
      scan_jumps_(inputs.topics.lidar) {}

void EstimatorFeed::deliverImu(const ImuSample& s) {
  imu_units_.add(s);
  estimator_.addImu(s);
  if (inputs_.fk) inputs_.fk->addImu(s);
}

void EstimatorFeed::addImu(const ImuSample& sample) {
  imu_jumps_.push(sample, sample.t, [this](const ImuSample& s) { deliverImu(s); });
}

void EstimatorFeed::addLegOdometry(const LegOdometry& odometry) {
  leg_jumps_.push(odometry, odometry.t, [this](const LegOdometry& o) { estimator_.addLegOdometry(o); });
}

void EstimatorFeed::addJointState(const JointState& joints) {
  if (!inputs_.fk) return;
  if (auto o = inputs_.fk->addJointState(joints)) addLegOdometry(*o);
}

void EstimatorFeed::addFootContacts(const JointState& contacts) {
  if (inputs_.fk) inputs_.fk->addFootContacts(contacts);
}

void EstimatorFeed::deliverScan(Scan&& scan, std::vector<ScanResult>* out) {
  if (first_scan_ < 0) first_scan_ = scan.stamp;
  last_scan_ = scan.stamp;
  std::vector<ScanResult> r = estimator_.addScan(std::move(scan));
  out->insert(out->end(), r.begin(), r.end());
  // FK attitude from the estimator's bias-corrected IMU (robot.estimator_imu_bias, off by default: the
  // estimator's biases are not independent of the LiDAR lane's tilt, and feeding them made the FK
  // elevation worse on the full simulated loops, see docs/config.md).
  if (inputs_.fk && fk_imu_bias_) inputs_.fk->setImuBias(estimator_.currentBias());
}

std::vector<ScanResult> EstimatorFeed::addScan(Scan scan) {
  std::vector<ScanResult> out;
  const double stamp = scan.stamp;
  scan_jumps_.push(std::move(scan), stamp, [&](Scan&& s) { deliverScan(std::move(s), &out); });
  return out;
}

std::vector<ScanResult> EstimatorFeed::flush() {
  std::vector<ScanResult> out;
  imu_jumps_.flush([this](const ImuSample& s) { deliverImu(s); });
  leg_jumps_.flush([this](const LegOdometry& o) { estimator_.addLegOdometry(o); });
  scan_jumps_.flush([&](Scan&& s) { deliverScan(std::move(s), &out); });
  imu_units_.finish();
  return out;
}

std::vector<std::string> EstimatorFeed::warnings() const {
  std::vector<std::string> w = imu_units_.warnings();
  for (const std::string& s : {imu_jumps_.warning(), leg_jumps_.warning(), scan_jumps_.warning()}) {
    if (!s.empty()) w.push_back(s);
  }
  return w;
}

}  // namespace legslam::io
