#pragma once
// The boundary between decoded messages and the Estimator, the same for a bag (`legslam run`) and a live robot
// (legslam_node): single stamps leaping ahead held back and dropped (stamp_guard.hpp), every input put into one
// order fixed by the stamps (input_ordering.hpp), IMU unit and gap checks (imu_checks.hpp), and the FK leg
// odometry from raw joints when the config asks for it (run_setup.hpp).
//
// Two sides: push*() take messages as they arrive (cheap: the guards and the ordering), next() hands out the
// next input in the order and deliver() gives it to the estimator. A caller with one thread uses add*(),
// which do all three. With two threads, push*() and next() need one lock between them; deliver() touches only
// the estimator and the FK and may run outside it.
#include <optional>
#include <string>
#include <vector>

#include "legslam/core/estimator/estimator.hpp"
#include "legslam/io/imu_checks.hpp"
#include "legslam/io/input_ordering.hpp"
#include "legslam/io/run_setup.hpp"
#include "legslam/io/stamp_guard.hpp"

namespace legslam::io {

class EstimatorFeed {
 public:
  /// `estimator` and `inputs` (its fk) must outlive the feed.
  EstimatorFeed(Estimator& estimator, const RunConfig& config, RunInputs& inputs);

  void pushImu(const ImuSample& sample);
  void pushLegOdometry(const LegOdometry& odometry);
  void pushJointState(const JointState& joints);      ///< FK only: becomes leg odometry when delivered
  void pushFootContacts(const JointState& contacts);  ///< FK only
  void pushScan(Scan scan);                           ///< by value: a moved-in scan is not copied
  void pushGnss(const GnssPosition& fix);
  /// End of data: what the guards hold is pushed, and the ordering stops waiting.
  void finish();

  /// The next input in stamp order once it is known to be next (nullopt: wait for more input).
  std::optional<FeedItem> next() { return ordering_.pop(); }
  /// Gives one input to the estimator (the FK turns joint states into leg odometry); returns the scans the
  /// estimator processed because of it. Throws legslam::Error naming the IMU topic when its accelerometer is
  /// in g (imu_checks.hpp).
  std::vector<ScanResult> deliver(FeedItem&& item);

  /// push*() and the delivery of everything released, in one call (one thread).
  std::vector<ScanResult> addImu(const ImuSample& s) { pushImu(s); return deliverReady(); }
  std::vector<ScanResult> addLegOdometry(const LegOdometry& o) { pushLegOdometry(o); return deliverReady(); }
  std::vector<ScanResult> addJointState(const JointState& j) { pushJointState(j); return deliverReady(); }
  std::vector<ScanResult> addFootContacts(const JointState& c) { pushFootContacts(c); return deliverReady(); }
  std::vector<ScanResult> addScan(Scan s) { pushScan(std::move(s)); return deliverReady(); }
  std::vector<ScanResult> addGnss(const GnssPosition& g) { pushGnss(g); return deliverReady(); }
  /// finish() and the delivery of what was held. Call before Estimator::finish(); the IMU checks conclude
  /// (may throw like deliver).
  std::vector<ScanResult> flush();

  const InputOrdering& ordering() const { return ordering_; }
  /// One line per kind of problem seen at the boundary.
  std::vector<std::string> warnings() const;
  double firstScanStamp() const { return first_scan_; }  ///< -1 before the first scan
  double lastScanStamp() const { return last_scan_; }

 private:
  std::vector<ScanResult> deliverReady();

  Estimator& estimator_;
  RunInputs& inputs_;
  bool fk_imu_bias_;
  ImuUnitCheck imu_units_;
  StampJumpGuard<ImuSample> imu_jumps_;
  StampJumpGuard<LegOdometry> leg_jumps_;
  StampJumpGuard<JointState> joint_jumps_;
  StampJumpGuard<Scan> scan_jumps_;
  InputOrdering ordering_;
  double first_scan_ = -1, last_scan_ = -1;
};

}  // namespace legslam::io
