// GaitTrajectory: analytic derivatives against numeric differentiation of pose(t), loop closure, speed
// profile (stops, cruise speed), body height over the terrain, config errors.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "legslam/core/error.hpp"
#include "legslam/sim/motion.hpp"
#include "legslam/sim/world.hpp"

namespace legslam::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A rounded rectangle (straights 30 m and 10 m, corner radius 5 m) sampled every ~0.5 m, starting at (0,0)
// heading +x, as World::loop() delivers it.
std::vector<Eigen::Vector2d> roundedRectangle() {
  std::vector<Eigen::Vector2d> pts;
  const double a = 30, b = 10, r = 5;
  auto add_line = [&](Eigen::Vector2d p0, Eigen::Vector2d p1) {
    const int n = static_cast<int>(std::ceil((p1 - p0).norm() / 0.5));
    for (int i = 0; i < n; ++i) pts.push_back(p0 + (p1 - p0) * (double(i) / n));
  };
  auto add_arc = [&](Eigen::Vector2d c, double a0) {
    const int n = static_cast<int>(std::ceil(0.5 * kPi * r / 0.5));
    for (int i = 0; i < n; ++i) {
      const double ang = a0 + 0.5 * kPi * i / n;
      pts.push_back(c + r * Eigen::Vector2d(std::cos(ang), std::sin(ang)));
    }
  };
  add_line({0, 0}, {a, 0});
  add_arc({a, r}, -0.5 * kPi);
  add_line({a + r, r}, {a + r, r + b});
  add_arc({a, r + b}, 0.0);
  add_line({a, 2 * r + b}, {0, 2 * r + b});
  add_arc({0, r + b}, 0.5 * kPi);
  add_line({-r, r + b}, {-r, r});
  add_arc({0, r}, kPi);
  pts.push_back({0, 0});
  return pts;
}

double hilly(double x, double y) { return 0.4 * std::sin(0.15 * x) + 0.25 * std::cos(0.2 * y) - 0.25; }

Eigen::Vector3d rotationRate(const Pose3& a, const Pose3& b, double dt) {  // body rate from R_a^T R_b
  return so3::log(a.q.conjugate() * b.q) / dt;
}

TEST(GaitTrajectory, AnalyticDerivativesMatchNumericDifferentiation) {
  const GaitTrajectory traj(roundedRectangle(), hilly);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> pick(0.5, traj.duration() - 0.5);
  const double h = 1e-4;
  for (int i = 0; i < 300; ++i) {
    const double t = pick(rng);
    const BodyState s = traj.state(t);
    const BodyState sp = traj.state(t + h), sm = traj.state(t - h);
    const Eigen::Vector3d v_num = (sp.pose.t - sm.pose.t) / (2 * h);
    const Eigen::Vector3d a_num = (sp.velocity - sm.velocity) / (2 * h);
    const Eigen::Vector3d w_num = rotationRate(sm.pose, sp.pose, 2 * h);
    const Eigen::Vector3d alpha_num = (sp.omega - sm.omega) / (2 * h);
    EXPECT_LT((s.velocity - v_num).norm(), 1e-6) << "t=" << t;
    EXPECT_LT((s.acceleration - a_num).norm(), 1e-4) << "t=" << t;
    EXPECT_LT((s.omega - w_num).norm(), 1e-6) << "t=" << t;
    EXPECT_LT((s.alpha - alpha_num).norm(), 1e-3) << "t=" << t;
    EXPECT_LT((traj.velocity(t) - s.velocity).norm(), 1e-12);
    EXPECT_LT((traj.angularVelocity(t) - s.omega).norm(), 1e-12);
  }
}

TEST(GaitTrajectory, ClosesTheLoopWithAPlausibleSpeedProfile) {
  const MotionConfig cfg;
  const auto loop = roundedRectangle();
  const GaitTrajectory traj(loop, hilly, cfg);
  const Pose3 start = traj.pose(0.0), end = traj.pose(traj.duration());
  EXPECT_LT((end.t - start.t).norm(), 1e-6);
  EXPECT_LT(so3::log(start.q.conjugate() * end.q).norm(), 1e-6);
  EXPECT_LT(start.t.head<2>().norm(), 0.3);  // the loop starts at (0, 0)

  // Speed: never above cruise, about cruise on the straights; stops of stop_duration in the middle.
  double max_speed = 0.0, horizontal = 0.0;
  int stops = 0;
  double still = 0.0;
  const double dt = 0.01;
  for (double t = 0; t <= traj.duration(); t += dt) {
    const BodyState s = traj.state(t);
    const double v = s.velocity.head<2>().norm();
    max_speed = std::max(max_speed, v);
    horizontal += v * dt;
    if (v < 0.01) {  // a stop, blurred by the 0.3 s speed smoothing at its edges
      still += dt;
    } else {
      if (still >= cfg.stop_duration_s - 0.1 && t > cfg.start_hold_s + 1.0) ++stops;
      still = 0.0;
    }
  }
  EXPECT_LE(max_speed, cfg.cruise_speed * 1.02);
  EXPECT_GE(max_speed, cfg.cruise_speed * 0.95);
  EXPECT_EQ(stops, cfg.stops);
  double polyline = 0;
  for (size_t i = 1; i < loop.size(); ++i) polyline += (loop[i] - loop[i - 1]).norm();
  EXPECT_NEAR(horizontal, polyline, 0.03 * polyline);  // smoothing cuts the corners a little
  EXPECT_GT(traj.pathLength(), horizontal);            // 3D length includes the hills and the bounce
  EXPECT_GT(polyline / traj.duration(), 0.5);          // ~1 m/s trot with stops and turns
}

TEST(GaitTrajectory, BodyRidesAboveTheTerrainWithGaitOscillations) {
  const MotionConfig cfg;
  const GaitTrajectory traj(roundedRectangle(), hilly, cfg);
  double min_h = 1e9, max_h = -1e9, max_tilt = 0;
  double max_bounce_rate = 0;
  for (double t = 0; t <= traj.duration(); t += 0.005) {
    const BodyState s = traj.state(t);
    const double h = s.pose.t.z() - hilly(s.pose.t.x(), s.pose.t.y());
    min_h = std::min(min_h, h);
    max_h = std::max(max_h, h);
    const Eigen::Vector3d up = s.pose.R().col(2);
    max_tilt = std::max(max_tilt, std::acos(std::clamp(up.z(), -1.0, 1.0)));
    max_bounce_rate = std::max(max_bounce_rate, std::abs(s.omega.x()));
  }
  EXPECT_GT(min_h, cfg.body_height - 0.05);
  EXPECT_LT(max_h, cfg.body_height + 0.05);
  EXPECT_LT(max_tilt, 8.0 * kPi / 180);              // slopes here are < 4 deg, plus the gait rocking
  EXPECT_GT(max_bounce_rate, 2 * kPi * 2.0 * 1.0 * kPi / 180);  // roll rocking ~1.5 deg at 2 Hz is present

  // Standing still at the start: no motion at all.
  const BodyState rest = traj.state(0.5);
  EXPECT_LT(rest.velocity.norm(), 1e-9);
  EXPECT_LT(rest.omega.norm(), 1e-9);
}

TEST(GaitTrajectory, LapsRepeatTheLoopWithAStopBetween) {
  MotionConfig cfg;
  const GaitTrajectory one(roundedRectangle(), hilly, cfg);
  cfg.laps = 3;
  const GaitTrajectory three(roundedRectangle(), hilly, cfg);
  // Three times the walk, back at the start, every lap on the loop's path.
  EXPECT_NEAR(three.pathLength(), 3.0 * one.pathLength(), 0.01 * one.pathLength());
  EXPECT_GT(three.duration(), 2.5 * one.duration());
  EXPECT_LT((three.pose(three.duration()).t - three.pose(0.0).t).norm(), 1e-6);
  std::vector<Eigen::Vector2d> path;
  for (double t = 0; t <= one.duration(); t += 0.01) path.push_back(one.pose(t).t.head<2>());
  double worst = 0.0;
  for (double t = 0; t <= three.duration(); t += 0.7) {
    const Eigen::Vector2d p = three.pose(t).t.head<2>();
    double nearest = 1e9;
    for (const Eigen::Vector2d& q : path) nearest = std::min(nearest, (p - q).norm());
    worst = std::max(worst, nearest);
  }
  EXPECT_LT(worst, 0.02);  // the 1-lap path sampled every 1 cm of walk
  int stops = 0;
  double still = 0.0;
  for (double t = 0; t <= three.duration(); t += 0.01) {
    if (three.state(t).velocity.head<2>().norm() < 0.01) {
      still += 0.01;
    } else {
      if (still >= cfg.stop_duration_s - 0.1 && t > cfg.start_hold_s + 1.0) ++stops;
      still = 0.0;
    }
  }
  EXPECT_EQ(stops, 3 * cfg.stops + 2);  // each lap's stops and one at the start between laps
}

TEST(GaitTrajectory, DurationLimitCutsTheWalk) {
  const GaitTrajectory full(roundedRectangle(), hilly);
  const GaitTrajectory cut(roundedRectangle(), hilly, MotionConfig{}, 20.0);
  EXPECT_DOUBLE_EQ(cut.duration(), 20.0);
  EXPECT_LT((cut.pose(10.0).t - full.pose(10.0).t).norm(), 1e-12);
  EXPECT_GT((cut.pose(20.0).t - cut.pose(0.0).t).norm(), 5.0);
}

TEST(GaitTrajectory, WorldLoopsCloseWithinOneMetre) {
  for (const char* name : {"factory", "cocopark"}) {
    const auto world = World::create(WorldConfig{name, 1, 0.0});
    const GaitTrajectory traj(*world);
    EXPECT_LT((traj.pose(traj.duration()).t - traj.pose(0).t).norm(), 1.0) << name;
    EXPECT_NEAR(traj.pathLength(), world->loopLength(), 0.05 * world->loopLength()) << name;
    // Body height above the world's terrain.
    for (double t = 0; t < traj.duration(); t += 1.0) {
      const Pose3 p = traj.pose(t);
      EXPECT_NEAR(p.t.z() - world->groundHeight(p.t.x(), p.t.y()), 0.45, 0.06) << name << " t=" << t;
    }
  }
}

TEST(GaitTrajectory, BadConfigNamesTheField) {
  MotionConfig cfg;
  cfg.cruise_speed = -1;
  try {
    GaitTrajectory(roundedRectangle(), hilly, cfg);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cruise_speed"), std::string::npos) << e.what();
  }
  std::vector<Eigen::Vector2d> open = roundedRectangle();
  open.back() = {5, 5};
  EXPECT_THROW(GaitTrajectory(open, hilly), Error);
}

}  // namespace
}  // namespace legslam::sim
