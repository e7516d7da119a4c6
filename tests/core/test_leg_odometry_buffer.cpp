// Leg-odometry buffer: SE(3) interpolation against an analytic motion, gaps, resets, time offset.
#include <gtest/gtest.h>

#include <cmath>

#include "legslam/core/kinematic/leg_odometry_buffer.hpp"

namespace legslam {
namespace {

// Constant forward speed along x, constant yaw rate, linear climb: interpolating samples at 100 Hz must
// reproduce the analytic pose between them (translation is linear in t, yaw is linear in t).
Pose3 analytic(double t) {
  const double yaw = 0.3 * t;
  return Pose3(Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())), Eigen::Vector3d(1.0 * t, 0.5 * t, 0.02 * t));
}

LegOdometry sample(double t) {
  LegOdometry o;
  o.t = t;
  o.pose = analytic(t);
  return o;
}

TEST(LegOdometryBuffer, InterpolatesLinearMotionExactly) {
  LegOdometryBuffer buf;
  for (int i = 0; i <= 100; ++i) buf.add(sample(0.01 * i));
  for (double t : {0.0, 0.005, 0.333, 0.5, 0.9999, 1.0}) {
    LegOdometryLookup why;
    auto p = buf.interpolate(t, &why);
    ASSERT_TRUE(p) << t;
    EXPECT_EQ(why, LegOdometryLookup::kOk);
    const Pose3 truth = analytic(t);
    EXPECT_LT((p->t - truth.t).norm(), 1e-12) << t;
    EXPECT_LT(so3::log(p->q.conjugate() * truth.q).norm(), 1e-12) << t;
  }
}

TEST(LegOdometryBuffer, SlerpMidpointOfRotation) {
  LegOdometryBuffer buf;
  LegOdometry a, b;
  a.t = 0.0;
  b.t = 0.1;
  b.pose = Pose3(Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX())), Eigen::Vector3d(0.1, 0, 0));
  buf.add(a);
  buf.add(b);
  auto p = buf.interpolate(0.05);
  ASSERT_TRUE(p);
  EXPECT_NEAR(so3::log(p->q).x(), 0.1, 1e-12);
  EXPECT_NEAR(p->t.x(), 0.05, 1e-12);
}

TEST(LegOdometryBuffer, ReportsOutsideAndGaps) {
  LegOdometryBufferConfig cfg;
  cfg.max_gap = 0.1;
  LegOdometryBuffer buf(cfg);
  LegOdometryLookup why;
  EXPECT_FALSE(buf.interpolate(0.0, &why));
  EXPECT_EQ(why, LegOdometryLookup::kEmpty);
  buf.add(sample(0.0));
  buf.add(sample(0.05));
  buf.add(sample(0.5));  // 0.45 s gap
  EXPECT_FALSE(buf.interpolate(-0.1, &why));
  EXPECT_EQ(why, LegOdometryLookup::kBeforeFirst);
  EXPECT_FALSE(buf.interpolate(0.6, &why));
  EXPECT_EQ(why, LegOdometryLookup::kAfterLast);
  EXPECT_FALSE(buf.interpolate(0.3, &why));
  EXPECT_EQ(why, LegOdometryLookup::kGap);
  EXPECT_TRUE(buf.interpolate(0.02, &why));
}

TEST(LegOdometryBuffer, TimeOffsetShiftsStamps) {
  LegOdometryBufferConfig cfg;
  cfg.time_offset = 0.25;
  LegOdometryBuffer buf(cfg);
  for (int i = 0; i <= 100; ++i) buf.add(sample(0.01 * i));
  auto p = buf.interpolate(0.75);  // leg clock 0.5
  ASSERT_TRUE(p);
  EXPECT_LT((p->t - analytic(0.5).t).norm(), 1e-12);
}

TEST(LegOdometryBuffer, ResetStartsNewSegmentAndOutOfOrderIsDropped) {
  LegOdometryBuffer buf;
  buf.add(sample(0.0));
  buf.add(sample(0.01));
  buf.add(sample(0.005));  // out of order
  EXPECT_EQ(buf.outOfOrder(), 1u);
  LegOdometry reset = sample(0.02);
  reset.pose.t += Eigen::Vector3d(5, 0, 0);  // odometry restarted elsewhere
  buf.add(reset);
  EXPECT_EQ(buf.resets(), 1u);
  EXPECT_NE(buf.segmentAt(0.005), buf.segmentAt(0.02));
  LegOdometryLookup why;
  EXPECT_FALSE(buf.interpolate(0.015, &why));  // never interpolate across a reset
  EXPECT_EQ(why, LegOdometryLookup::kGap);
}

}  // namespace
}  // namespace legslam

namespace legslam {
namespace {

TEST(LegOdometryBuffer, VarianceIsInterpolatedWhenTheOdometryReportsOne) {
  LegOdometryBuffer buf;
  for (int i = 0; i <= 10; ++i) {
    LegOdometry o = sample(0.1 * i);
    Eigen::Matrix<double, 6, 1> v;
    v << 1, 2, 3, 4, 5, 6;
    o.covariance = Eigen::Matrix<double, 6, 6>((v * (0.1 * i)).asDiagonal());  // grows linearly with time
    buf.add(o);
  }
  const auto v = buf.varianceAt(0.45);
  ASSERT_TRUE(v);
  for (int k = 0; k < 6; ++k) EXPECT_NEAR((*v)[k], (k + 1) * 0.45, 1e-12) << k;
  EXPECT_FALSE(buf.varianceAt(1.5));  // after the last sample

  LegOdometryBuffer without;  // a controller that publishes no covariance
  for (int i = 0; i <= 10; ++i) without.add(sample(0.1 * i));
  EXPECT_FALSE(without.varianceAt(0.45));
}

}  // namespace
}  // namespace legslam
