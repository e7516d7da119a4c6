#pragma once
// The boundary between decoded messages and the Estimator, the same for a bag (`legslam run`) and a live robot
// (legslam_node): IMU unit and gap checks (imu_checks.hpp), single stamps leaping ahead held back and dropped
// (stamp_guard.hpp), and the FK leg odometry from raw joints when the config asks for it (run_setup.hpp).
#include <string>
#include <vector>

#include "legslam/core/estimator/estimator.hpp"
#include "legslam/io/imu_checks.hpp"
#include "legslam/io/run_setup.hpp"
#include "legslam/io/stamp_guard.hpp"

namespace legslam::io {

class EstimatorFeed {
 public:
  /// `estimator` and `inputs` (its fk) must outlive the feed.
  EstimatorFeed(Estimator& estimator, const RunConfig& config, RunInputs& inputs);

  /// Throws legslam::Error naming the IMU topic when its accelerometer is in g (imu_checks.hpp).
  void addImu(const ImuSample& sample);
  void addLegOdometry(const LegOdometry& odometry);
  void addJointState(const JointState& joints);     ///< FK only: becomes leg odometry
  void addFootContacts(const JointState& contacts); ///< FK only
  /// The scans the estimator processed because of this one (zero, one or several: scans wait for the IMU).
  /// By value, as Estimator::addScan: a moved-in scan reaches the estimator's queue without a copy.
  std::vector<ScanResult> addScan(Scan scan);

  /// End of data: what the guards hold is delivered, the IMU checks conclude (may throw like addImu). Call
  /// before Estimator::finish().
  std::vector<ScanResult> flush();

  /// One line per kind of problem seen at the boundary.
  std::vector<std::string> warnings() const;
  double firstScanStamp() const { return first_scan_; }  ///< -1 before the first scan
  double lastScanStamp() const { return last_scan_; }

 private:
  void deliverImu(const ImuSample& sample);
  void deliverScan(Scan&& scan, std::vector<ScanResult>* out);

  Estimator& estimator_;
  RunInputs& inputs_;
  bool fk_imu_bias_;
  ImuUnitCheck imu_units_;
  StampJumpGuard<ImuSample> imu_jumps_;
  StampJumpGuard<LegOdometry> leg_jumps_;
  StampJumpGuard<Scan> scan_jumps_;
  double first_scan_ = -1, last_scan_ = -1;
};

}  // namespace legslam::io
