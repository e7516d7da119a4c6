// Kinematic lane from raw joints: contact hysteresis, FK leg odometry by stance-foot anchoring, slip flags.
// The oracle for the odometry is the simulator's ground truth (trot gait, IK joints, contact forces), with the
// simulator's own analytic leg FK as the LegKinematics implementation (independent of io's KDL model).
#include <gtest/gtest.h>

#include <cmath>

#include "legslam/core/error.hpp"
#include "legslam/core/kinematic/contact_detector.hpp"
#include "legslam/core/kinematic/kinematic_odometry.hpp"
#include "legslam/core/math/so3.hpp"
#include "legslam/sim/imu_sim.hpp"
#include "legslam/sim/leg_sim.hpp"
#include "legslam/sim/motion.hpp"

namespace legslam {
namespace {

TEST(ContactDetector, ChatterAroundMakeThresholdDoesNotSwitch) {
  ContactDetector d({/*make*/ 40.0, /*break*/ 20.0, /*make_time*/ 0.01, /*break_time*/ 0.01});
  double t = 0.0;
  // Alternating 41 / 39 N every 5 ms: the make condition never holds for 10 ms.
  for (int i = 0; i < 40; ++i, t += 0.005) EXPECT_FALSE(d.update(t, i % 2 ? 39.0 : 41.0)) << i;
  // Held above make: contact after make_time (three samples at 5 ms: 0, 5, 10 ms).
  EXPECT_FALSE(d.update(t, 45.0));
  t += 0.005;
  EXPECT_FALSE(d.update(t, 45.0));
  t += 0.005;
  EXPECT_TRUE(d.update(t, 45.0));
  EXPECT_DOUBLE_EQ(d.lastSwitch(), t);
  // Between the thresholds the state holds: hysteresis.
  for (int i = 0; i < 20; ++i) EXPECT_TRUE(d.update(t += 0.005, 25.0 + (i % 3)));
  // A 5 ms dip below break is not enough; a 10 ms one is.
  EXPECT_TRUE(d.update(t += 0.005, 10.0));
  EXPECT_TRUE(d.update(t += 0.005, 30.0));
  EXPECT_TRUE(d.update(t += 0.005, 10.0));
  EXPECT_TRUE(d.update(t += 0.005, 10.0));
  EXPECT_FALSE(d.update(t += 0.005, 10.0));
  // An unknown force keeps the state.
  EXPECT_FALSE(d.update(t += 0.005, std::nan("")));
}

TEST(ContactDetector, FlagsPassTheSameTimeFilterAndBadConfigThrows) {
  ContactDetector d({40.0, 20.0, 0.0, 0.02});
  EXPECT_TRUE(d.updateFlag(0.0, true));  // make_time 0: immediate
  EXPECT_TRUE(d.updateFlag(0.01, false));
  EXPECT_TRUE(d.updateFlag(0.02, true));  // the break run restarts
  EXPECT_TRUE(d.updateFlag(0.03, false));
  EXPECT_TRUE(d.updateFlag(0.04, false));
  EXPECT_FALSE(d.updateFlag(0.05, false));
  EXPECT_THROW(ContactDetector({10.0, 20.0, 0.01, 0.01}), Error);
  EXPECT_THROW(ContactDetector({40.0, 20.0, -1.0, 0.01}), Error);
}

/// A closed 2 x 40 m oval on flat ground.
std::vector<Eigen::Vector2d> oval(double a = 40, double r = 8) {
  std::vector<Eigen::Vector2d> pts;
  const double pi = M_PI;
  for (double x = 0; x < a; x += 0.5) pts.push_back({x, 0});
  const int n = static_cast<int>(pi * r / 0.5);
  for (int i = 0; i < n; ++i) pts.push_back({a + r * std::cos(-0.5 * pi + pi * i / n), r + r * std::sin(-0.5 * pi + pi * i / n)});
  for (double x = a; x > 0; x -= 0.5) pts.push_back({x, 2 * r});
  for (int i = 0; i < n; ++i) pts.push_back({r * std::cos(0.5 * pi + pi * i / n), r + r * std::sin(0.5 * pi + pi * i / n)});
  pts.push_back(pts.front());
  return pts;
}

/// The simulated quadruped's legs through the simulator's analytic FK (names FL_hip_joint, ...).
class SimLegs final : public LegKinematics {
 public:
  explicit SimLegs(const sim::LegGeometry& g) : g_(g), names_(sim::footNames()) {}
  const std::vector<std::string>& footNames() const override { return names_; }
  std::vector<FootKinematics> feet(const JointState& js) const override {
    std::vector<FootKinematics> out(sim::kLegCount);
    for (int leg = 0; leg < sim::kLegCount; ++leg) {
      const Eigen::Vector3d q(js.position[3 * leg], js.position[3 * leg + 1], js.position[3 * leg + 2]);
      const Eigen::Vector3d qd(js.velocity[3 * leg], js.velocity[3 * leg + 1], js.velocity[3 * leg + 2]);
      out[leg].p_base = sim::legForwardKinematics(g_, leg, q);
      out[leg].v_base = sim::legJacobian(g_, leg, q) * qd;
      out[leg].has_velocity = true;
    }
    return out;
  }

 private:
  sim::LegGeometry g_;
  std::vector<std::string> names_;
};

struct WalkResult {
  double max_error = 0, final_error = 0, final_dz = 0, path = 0;
  KinematicOdometryStats stats;
  size_t true_slips = 0;
  int coasting = 0;
  double max_verr = 0;  ///< largest velocity disagreement of an anchoring foot, m/s
};

/// Walks the oval for `duration` s at 200 Hz: IMU from the trajectory (ideal but for a constant gyro bias),
/// mounted at ko_cfg.base_imu, joints and contact forces from the leg simulator; returns the FK odometry's
/// position error against the true base.
WalkResult walk(const sim::LegSimConfig& leg_cfg, double duration, const KinematicOdometryConfig& ko_cfg,
                const Eigen::Vector3d& gyro_bias = Eigen::Vector3d::Zero()) {
  const auto flat = [](double, double) { return 0.0; };
  const sim::GaitTrajectory traj(oval(), flat, sim::MotionConfig{}, duration);
  sim::LegSimulator legs(leg_cfg, traj, flat, 7);
  const SimLegs model(leg_cfg.geometry);
  KinematicOdometry odo(ko_cfg, sim::kLegCount);
  odo.setInitialPose(traj.pose(0.0));
  WalkResult r;
  Eigen::Vector3d prev = traj.pose(0.0).t;
  for (double t = 0.0; t <= traj.duration(); t += 0.005) {
    const sim::BodyState s = traj.state(t);
    ImuSample imu = sim::idealImu(s, ko_cfg.base_imu, ko_cfg.gravity.norm());
    imu.t = t;
    imu.gyro += gyro_bias;
    odo.addImu(imu);
    const JointState contacts = legs.contacts(t);
    std::vector<FootContact> fc(sim::kLegCount);
    for (int leg = 0; leg < sim::kLegCount; ++leg) fc[leg].force = contacts.effort[leg];
    const KinematicStep step = odo.addFeet(t, model.feet(legs.joints(t)), fc);
    const double e = (step.odometry.pose.t - s.pose.t).norm();
    r.max_error = std::max(r.max_error, e);
    r.final_error = e;
    r.final_dz = step.odometry.pose.t.z() - s.pose.t.z();
    r.path += (s.pose.t - prev).norm();
    prev = s.pose.t;
    r.coasting += step.coasting;
    for (const FootStatus& f : step.feet) {
      if (f.anchoring) r.max_verr = std::max(r.max_verr, f.velocity_error.norm());
    }
  }
  r.stats = odo.stats();
  r.true_slips = legs.slipCount();
  return r;
}

TEST(KinematicOdometry, TracksCleanTrotWithoutSlipFlags) {
  const WalkResult r = walk(sim::LegSimConfig{}, 60.0, KinematicOdometryConfig{});
  RecordProperty("max_error_m", std::to_string(r.max_error));
  std::printf("clean trot: path %.1f m, max error %.4f m, final %.4f m, switches %zu, coasting %d, max velocity disagreement %.3f m/s\n",
              r.path, r.max_error, r.final_error, r.stats.contact_switches, r.coasting, r.max_verr);
  EXPECT_GT(r.path, 30.0);
  // Ideal joints and IMU: stance anchoring is exact; what remains is the IMU coasting through each handover
  // (make_time + settle_time, 30 ms per step) and the attitude filter: measured 5.3 mm over 51 m. 1 cm bound.
  EXPECT_LT(r.max_error, 0.01);
  EXPECT_EQ(r.stats.slips, 0u);
  EXPECT_GT(r.stats.contact_switches, 100u);  // the trot did step
}

// A roll/pitch gyro bias tilts the accelerometer-levelled attitude by about bias / tilt_gain, and the legs
// then climb; learnt during the standing start (start_gyro_bias) it is removed before the walk.
TEST(KinematicOdometry, StartGyroBiasRemovesTheTiltClimb) {
  const Eigen::Vector3d bias(0.003, -0.003, 0.002);  // rad/s, ~1.5 sigma of the simulator's turn-on bias
  KinematicOdometryConfig learn, no_learning;
  learn.start_gyro_bias = true;
  no_learning.start_gyro_bias = false;
  const WalkResult off = walk(sim::LegSimConfig{}, 60.0, no_learning, bias);
  const WalkResult on = walk(sim::LegSimConfig{}, 60.0, learn, bias);
  const WalkResult clean = walk(sim::LegSimConfig{}, 60.0, learn);
  std::printf("gyro bias: final dz %.4f m without start learning, %.4f m with; xy+z error %.3f / %.3f m\n",
              off.final_dz, on.final_dz, off.final_error, on.final_error);
  EXPECT_GT(std::abs(off.final_dz), 0.05);  // the bias does tilt the uncorrected odometry
  EXPECT_LT(std::abs(on.final_dz), 0.1 * std::abs(off.final_dz));
  EXPECT_LT(on.final_error, 0.2 * off.final_error);  // the yaw part of the bias is learnt too
  EXPECT_LT(clean.max_error, 0.01);  // without a bias, the learning changes nothing that matters
}

// An IMU away from the base origin feels the gait's angular accelerations (alpha x r) and the centripetal
// w x (w x r); read as tilt, the oscillation rectified into a steady sink (simulated factory loop, 5 cm lever
// arm: 0.04 m per 100 m). Removed through the configured mount, the lever arm changes nothing.
TEST(KinematicOdometry, ImuLeverArmDoesNotTiltTheAttitude) {
  KinematicOdometryConfig offset;
  offset.base_imu = Pose3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.15, 0.05, 0.2));
  const WalkResult centred = walk(sim::LegSimConfig{}, 120.0, KinematicOdometryConfig{});
  const WalkResult r = walk(sim::LegSimConfig{}, 120.0, offset);
  std::printf("IMU lever arm: final dz %.4f m (at the base origin %.4f m) over %.1f m\n", r.final_dz,
              centred.final_dz, r.path);
  EXPECT_GT(r.path, 80.0);
  EXPECT_LT(std::abs(r.final_dz - centred.final_dz), 0.01);
  EXPECT_LT(r.max_error, 0.02);
}

TEST(KinematicOdometry, FlagsInjectedSlipsAndRejectsThem) {
  sim::LegSimConfig cfg;
  cfg.slip_rate_per_min = 6.0;
  cfg.slip_magnitude = 0.06;
  const WalkResult with = walk(cfg, 60.0, KinematicOdometryConfig{});
  KinematicOdometryConfig blind;
  blind.slip_velocity = 1e3;  // detection off: slipping feet keep anchoring
  const WalkResult without = walk(cfg, 60.0, blind);
  std::printf("slips: true %zu, flagged %zu (%zu samples); final error %.4f m with rejection, %.4f m without\n",
              with.true_slips, with.stats.slips, with.stats.slip_samples, with.final_error, without.final_error);
  ASSERT_GE(with.true_slips, 3u);
  // Every injected slip is flagged at least once, and flags are not many more than slips.
  EXPECT_GE(with.stats.slips, with.true_slips);
  EXPECT_LE(with.stats.slips, 2 * with.true_slips);
  EXPECT_EQ(without.stats.slips, 0u);
  // Rejection removes most of the slide the anchoring would otherwise report.
  EXPECT_LT(with.final_error, 0.5 * without.final_error);
}

TEST(KinematicOdometry, CovarianceFollowsContactQuality) {
  // The same displacement with one light stance foot gives a larger covariance than with two firm ones.
  auto run = [](double force, int stance) {
    KinematicOdometryConfig cfg;
    cfg.contact.make_time = cfg.contact.break_time = 0.0;
    cfg.settle_time = 0.0;
    cfg.slip_velocity = 1e3;  // the base starts at 0.5 m/s without an IMU acceleration: not a slip here
    cfg.tilt_gain = 0.0;      // nor a reason to tilt
    KinematicOdometry odo(cfg, 2);
    odo.setInitialPose(Pose3());
    KinematicStep step;
    for (int i = 0; i <= 10; ++i) {
      const double t = 0.01 * i;
      ImuSample imu;
      imu.t = t;
      imu.acc = Eigen::Vector3d(0, 0, 9.80665);
      odo.addImu(imu);
      std::vector<FootKinematics> feet(2);
      for (int f = 0; f < 2; ++f) {
        feet[f].p_base = Eigen::Vector3d(0.2 - 0.005 * i, f ? -0.1 : 0.1, -0.4);  // base walks +x at 0.5 m/s
        feet[f].v_base = Eigen::Vector3d(-0.5, 0, 0);
        feet[f].has_velocity = true;
      }
      std::vector<FootContact> c(2);
      c[0].force = force;
      c[1].force = stance == 2 ? force : 0.0;
      step = odo.addFeet(t, feet, c);
    }
    EXPECT_NEAR(step.odometry.pose.t.x(), 0.05, 1e-9);
    EXPECT_NEAR(step.odometry.linear_velocity.x(), 0.5, 1e-9);
    return (*step.odometry.covariance)(0, 0);
  };
  const double firm2 = run(200.0, 2), firm1 = run(200.0, 1), light1 = run(45.0, 1);
  EXPECT_NEAR(firm1 / firm2, 2.0, 1e-6);  // weights add: two firm feet halve the variance growth
  EXPECT_GT(light1, 2.0 * firm1);          // 25 N above break vs full weight at 80 N above it
}

TEST(KinematicOdometry, SizeMismatchThrows) {
  KinematicOdometry odo(KinematicOdometryConfig{}, 2);
  EXPECT_THROW(odo.addFeet(0.0, std::vector<FootKinematics>(3), std::vector<FootContact>(2)), Error);
  EXPECT_THROW(KinematicOdometry(KinematicOdometryConfig{}, 0), Error);
}

}  // namespace
}  // namespace legslam
