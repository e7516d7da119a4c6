// GaitTrajectory: the simulated quadruped's body motion (see motion.hpp for the model and its smoothness).
#include "legslam/sim/motion.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "legslam/core/error.hpp"
#include "legslam/sim/world.hpp"

namespace legslam::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kProfileDt = 0.01;  // s, grid of the speed profile (quintic Hermite knots)

void require(bool ok, const char* field, const char* expected) {
  if (!ok) throw Error(std::string("motion.") + field + ": expected " + expected);
}

/// Periodic Gaussian smoothing of samples whose value continues as v[j mod n] + floor(j / n) * winding.
std::vector<double> smoothPeriodic(const std::vector<double>& v, double sigma_samples, double winding) {
  const int n = static_cast<int>(v.size());
  if (sigma_samples <= 1e-9) return v;
  const int half = std::min(static_cast<int>(std::ceil(3.0 * sigma_samples)), 4 * n);
  std::vector<double> kernel(2 * half + 1);
  double sum = 0.0;
  for (int k = -half; k <= half; ++k) sum += kernel[k + half] = std::exp(-0.5 * k * k / (sigma_samples * sigma_samples));
  std::vector<double> out(n);
  for (int i = 0; i < n; ++i) {
    double acc = 0.0;
    for (int k = -half; k <= half; ++k) {
      const int j = i + k;
      const int wrap = static_cast<int>(std::floor(static_cast<double>(j) / n));
      acc += kernel[k + half] * (v[j - wrap * n] + wrap * winding);
    }
    out[i] = acc / sum;
  }
  return out;
}

/// Gaussian smoothing of a finite series padded with its end values.
std::vector<double> smoothClamped(const std::vector<double>& v, double sigma_samples) {
  const int n = static_cast<int>(v.size());
  if (sigma_samples <= 1e-9 || n == 0) return v;
  const int half = static_cast<int>(std::ceil(3.0 * sigma_samples));
  std::vector<double> kernel(2 * half + 1);
  double sum = 0.0;
  for (int k = -half; k <= half; ++k) sum += kernel[k + half] = std::exp(-0.5 * k * k / (sigma_samples * sigma_samples));
  std::vector<double> out(n);
  for (int i = 0; i < n; ++i) {
    double acc = 0.0;
    for (int k = -half; k <= half; ++k) acc += kernel[k + half] * v[std::clamp(i + k, 0, n - 1)];
    out[i] = acc / sum;
  }
  return out;
}

/// Uniform cubic B-spline basis weights and their first and second derivatives at tau in [0, 1).
void bsplineBasis(double tau, double b[4], double db[4], double ddb[4]) {
  const double t2 = tau * tau, t3 = t2 * tau, m = 1.0 - tau;
  b[0] = m * m * m / 6.0;
  b[1] = (3 * t3 - 6 * t2 + 4) / 6.0;
  b[2] = (-3 * t3 + 3 * t2 + 3 * tau + 1) / 6.0;
  b[3] = t3 / 6.0;
  db[0] = -0.5 * m * m;
  db[1] = (9 * t2 - 12 * tau) / 6.0;
  db[2] = (-9 * t2 + 6 * tau + 3) / 6.0;
  db[3] = 0.5 * t2;
  ddb[0] = m;
  ddb[1] = 3 * tau - 2;
  ddb[2] = -3 * tau + 1;
  ddb[3] = tau;
}

struct Osc {  // w(t) * sin(phase(t) + offset) with its time derivatives
  double v, d, dd;
};
Osc oscillation(double w, double dw, double ddw, double phase, double omega, double offset) {
  const double s = std::sin(phase + offset), c = std::cos(phase + offset);
  return {w * s, dw * s + w * omega * c, ddw * s + 2 * dw * omega * c - w * omega * omega * s};
}

}  // namespace

GaitTrajectory::Jet GaitTrajectory::Hermite::eval(double t) const {
  const int last = static_cast<int>(y.size()) - 1;
  double x = std::clamp(t / dt, 0.0, static_cast<double>(last));
  int i = std::min(static_cast<int>(std::floor(x)), last - 1);
  const double u = x - i;
  const double h = dt;
  const double y0 = y[i], y1 = y[i + 1];
  const double v0 = h * dy[i], v1 = h * dy[i + 1], a0 = h * h * ddy[i], a1 = h * h * ddy[i + 1];
  const double c0 = y0, c1 = v0, c2 = 0.5 * a0;
  const double c3 = 10 * (y1 - y0) - 6 * v0 - 4 * v1 - 1.5 * a0 + 0.5 * a1;
  const double c4 = -15 * (y1 - y0) + 8 * v0 + 7 * v1 + 1.5 * a0 - a1;
  const double c5 = 6 * (y1 - y0) - 3 * v0 - 3 * v1 - 0.5 * a0 + 0.5 * a1;
  Jet j;
  j.v = c0 + u * (c1 + u * (c2 + u * (c3 + u * (c4 + u * c5))));
  j.d = (c1 + u * (2 * c2 + u * (3 * c3 + u * (4 * c4 + u * 5 * c5)))) / h;
  j.dd = (2 * c2 + u * (6 * c3 + u * (12 * c4 + u * 20 * c5))) / (h * h);
  return j;
}

GaitTrajectory::Jet GaitTrajectory::splineScalar(const std::vector<double>& ctrl, double winding, double u) const {
  const double fl = std::floor(u);
  const long seg = static_cast<long>(fl);
  double b[4], db[4], ddb[4];
  bsplineBasis(u - fl, b, db, ddb);
  Jet j;
  for (int k = 0; k < 4; ++k) {
    const long idx = seg - 1 + k;
    const long wrap = static_cast<long>(std::floor(static_cast<double>(idx) / n_));
    const double c = ctrl[idx - wrap * n_] + wrap * winding;
    j.v += b[k] * c;
    j.d += db[k] * c;
    j.dd += ddb[k] * c;
  }
  return j;  // derivatives with respect to u
}

void GaitTrajectory::splineXY(double u, Eigen::Vector2d& p, Eigen::Vector2d& dp, Eigen::Vector2d& ddp) const {
  const double fl = std::floor(u);
  const long seg = static_cast<long>(fl);
  double b[4], db[4], ddb[4];
  bsplineBasis(u - fl, b, db, ddb);
  p.setZero();
  dp.setZero();
  ddp.setZero();
  for (int k = 0; k < 4; ++k) {
    long idx = (seg - 1 + k) % n_;
    if (idx < 0) idx += n_;
    p += b[k] * ctrl_xy_[idx];
    dp += db[k] * ctrl_xy_[idx];
    ddp += ddb[k] * ctrl_xy_[idx];
  }
}

GaitTrajectory::GaitTrajectory(const World& world, const MotionConfig& config, double duration_limit_s)
    : GaitTrajectory(world.loop(), [&world](double x, double y) { return world.groundHeight(x, y); }, config,
                     duration_limit_s) {}

GaitTrajectory::GaitTrajectory(const std::vector<Eigen::Vector2d>& loop, const GroundFn& ground,
                               const MotionConfig& config, double duration_limit_s)
    : config_(config) {
  const MotionConfig& c = config_;
  require(c.cruise_speed > 0.05 && c.cruise_speed <= 5.0, "cruise_speed", "in (0.05, 5] m/s");
  require(c.max_accel > 0 && c.max_decel > 0, "max_accel/max_decel", "> 0");
  require(c.turn_lateral_accel > 0, "turn_lateral_accel", "> 0");
  require(c.min_turn_speed > 0 && c.min_turn_speed <= c.cruise_speed, "min_turn_speed", "in (0, cruise_speed]");
  require(c.stops >= 0 && c.stops <= 100, "stops", "in [0, 100]");
  require(c.laps >= 1 && c.laps <= 1000, "laps", "in [1, 1000]");
  require(c.stop_duration_s >= 0 && c.start_hold_s >= 0 && c.end_hold_s >= 0, "stop/hold durations", ">= 0");
  require(c.body_height > 0.1 && c.body_height < 2.0, "body_height", "in (0.1, 2) m");
  require(c.gait_frequency_hz > 0 && c.gait_frequency_hz < 10, "gait_frequency_hz", "in (0, 10)");
  require(c.gait_full_speed > 0, "gait_full_speed", "> 0");
  require(duration_limit_s >= 0, "duration", ">= 0 s");
  if (loop.size() < 5) throw Error("motion: the loop needs at least 5 waypoints");
  if ((loop.front() - loop.back()).norm() > 1e-3)
    throw Error("motion: the loop must be closed (first waypoint == last waypoint)");

  // Periodic control polygon: the waypoints without the duplicated end, smoothed.
  n_ = static_cast<int>(loop.size()) - 1;
  double poly_length = 0.0;
  for (size_t i = 1; i < loop.size(); ++i) poly_length += (loop[i] - loop[i - 1]).norm();
  if (poly_length < 1.0) throw Error("motion: the loop is shorter than 1 m");
  ds_per_u_ = poly_length / n_;
  {
    std::vector<double> xs(n_), ys(n_);
    for (int i = 0; i < n_; ++i) xs[i] = loop[i].x(), ys[i] = loop[i].y();
    xs = smoothPeriodic(xs, c.path_smoothing_m / ds_per_u_, 0.0);
    ys = smoothPeriodic(ys, c.path_smoothing_m / ds_per_u_, 0.0);
    ctrl_xy_.resize(n_);
    for (int i = 0; i < n_; ++i) ctrl_xy_[i] = {xs[i], ys[i]};
  }
  // Heading: unwrapped tangent angle of the smoothed curve at each knot, then smoothed.
  std::vector<Eigen::Vector2d> knot_xy(n_);
  ctrl_heading_.resize(n_);
  for (int i = 0; i < n_; ++i) {
    Eigen::Vector2d p, dp, ddp;
    splineXY(static_cast<double>(i), p, dp, ddp);
    knot_xy[i] = p;
    double a = std::atan2(dp.y(), dp.x());
    if (i > 0) {
      while (a - ctrl_heading_[i - 1] > kPi) a -= 2 * kPi;
      while (a - ctrl_heading_[i - 1] < -kPi) a += 2 * kPi;
    }
    ctrl_heading_[i] = a;
  }
  {
    double next = ctrl_heading_[0];  // the heading after a full loop, unwrapped from the last knot
    while (next - ctrl_heading_[n_ - 1] > kPi) next -= 2 * kPi;
    while (next - ctrl_heading_[n_ - 1] < -kPi) next += 2 * kPi;
    heading_winding_ = 2 * kPi * std::round((next - ctrl_heading_[0]) / (2 * kPi));
  }
  ctrl_heading_ = smoothPeriodic(ctrl_heading_, c.heading_smoothing_m / ds_per_u_, heading_winding_);

  // Terrain under the footprint along the path: height, and the slope seen along / across the heading.
  ctrl_ground_.resize(n_);
  ctrl_pitch_.resize(n_);
  ctrl_roll_.resize(n_);
  for (int i = 0; i < n_; ++i) {
    const double yaw = ctrl_heading_[i];
    const Eigen::Vector2d fwd(std::cos(yaw), std::sin(yaw)), left(-std::sin(yaw), std::cos(yaw));
    const Eigen::Vector2d f = c.footprint_half_length * fwd, l = c.footprint_half_width * left;
    const Eigen::Vector2d& p = knot_xy[i];
    const double h_fl = ground((p + f + l).x(), (p + f + l).y());
    const double h_fr = ground((p + f - l).x(), (p + f - l).y());
    const double h_rl = ground((p - f + l).x(), (p - f + l).y());
    const double h_rr = ground((p - f - l).x(), (p - f - l).y());
    ctrl_ground_[i] = 0.25 * (h_fl + h_fr + h_rl + h_rr);
    // Ry(pitch) > 0 turns the nose down, so uphill ahead is a negative pitch; Rx(roll) > 0 lifts the left.
    ctrl_pitch_[i] = -std::atan2(0.5 * (h_fl + h_fr) - 0.5 * (h_rl + h_rr), 2 * c.footprint_half_length);
    ctrl_roll_[i] = std::atan2(0.5 * (h_fl + h_rl) - 0.5 * (h_fr + h_rr), 2 * c.footprint_half_width);
  }
  const double terrain_sigma = c.terrain_smoothing_m / ds_per_u_;
  ctrl_ground_ = smoothPeriodic(ctrl_ground_, terrain_sigma, 0.0);
  ctrl_pitch_ = smoothPeriodic(ctrl_pitch_, terrain_sigma, 0.0);
  ctrl_roll_ = smoothPeriodic(ctrl_roll_, terrain_sigma, 0.0);

  // Speed limit along the path from the curvature, then the braking curve (backward pass).
  const double L = n_ * ds_per_u_;
  std::vector<double> v_brake(n_ + 1);
  v_brake[n_] = 0.0;
  for (int i = n_ - 1; i >= 0; --i) {
    const double kappa = std::abs(splineScalar(ctrl_heading_, heading_winding_, i).d) / ds_per_u_;
    const double v_turn = kappa > 1e-9 ? std::sqrt(c.turn_lateral_accel / kappa) : c.cruise_speed;
    const double v_limit = std::min(c.cruise_speed, std::max(c.min_turn_speed, v_turn));
    v_brake[i] = std::min(v_limit, std::sqrt(v_brake[i + 1] * v_brake[i + 1] + 2 * c.max_decel * ds_per_u_));
  }
  auto brake_at = [&](double s) {  // the same along every lap (one lap: s itself, the walks of before)
    const double in_lap = c.laps == 1 ? s : s - L * std::floor(s / L + 1e-9);
    const double x = std::clamp(in_lap / ds_per_u_, 0.0, static_cast<double>(n_));
    const int i = std::min(static_cast<int>(x), n_ - 1);
    return v_brake[i] + (x - i) * (v_brake[i + 1] - v_brake[i]);
  };
  std::vector<double> barriers;  // the stops of each lap, and its end (a stop at the start between laps)
  for (int lap = 0; lap < c.laps; ++lap) {
    for (int k = 1; k <= c.stops; ++k) barriers.push_back(L * lap + L * k / (c.stops + 1));
    barriers.push_back(L * (lap + 1));
  }

  // A driver on a 10 ms grid: accelerate up to the allowed speed, brake for turns and barriers, hold at stops.
  std::vector<double> v;
  const auto hold = [&](double seconds) {
    for (int k = 0; k < static_cast<int>(std::round(seconds / kProfileDt)); ++k) v.push_back(0.0);
  };
  hold(c.start_hold_s + c.speed_smoothing_s);
  double s = 0.0, speed = 0.0;
  for (size_t b = 0; b < barriers.size(); ++b) {
    const double sb = barriers[b];
    while (sb - s > 1e-9) {
      const double allowed = std::min(brake_at(s), std::sqrt(2 * c.max_decel * std::max(0.0, sb - s)));
      const double next = std::min(allowed, speed + c.max_accel * kProfileDt);
      s = std::min(sb, s + 0.5 * (speed + next) * kProfileDt);
      speed = next;
      v.push_back(speed);
      if (v.size() > 100000000) throw Error("motion: speed profile does not terminate");
    }
    speed = 0.0;
    v.push_back(0.0);
    // The speed smoothing blurs a hold's edges by about one sigma each: hold that much longer so that the
    // robot really stands (speed < 1 cm/s) for the configured time.
    hold((b + 1 < barriers.size() ? c.stop_duration_s : c.end_hold_s) + 2.0 * c.speed_smoothing_s);
  }
  v.push_back(0.0);
  v = smoothClamped(v, c.speed_smoothing_s / kProfileDt);
  const size_t m = v.size();
  std::vector<double> a(m, 0.0);
  for (size_t i = 1; i + 1 < m; ++i) a[i] = (v[i + 1] - v[i - 1]) / (2 * kProfileDt);
  // Arc length consistent with (v, a) at the knots (trapezoid with the end correction, exact for cubic v),
  // rescaled so that the walk ends exactly where it started.
  std::vector<double> sv(m, 0.0);
  for (size_t i = 1; i < m; ++i)
    sv[i] = sv[i - 1] + 0.5 * kProfileDt * (v[i - 1] + v[i]) + kProfileDt * kProfileDt * (a[i - 1] - a[i]) / 12.0;
  const double scale = L * c.laps / sv.back();
  for (size_t i = 0; i < m; ++i) sv[i] *= scale, v[i] *= scale, a[i] *= scale;
  s_of_t_ = {kProfileDt, sv, v, a};

  // Gait weight: 0 standing, 1 trotting; smoothed so that the oscillation amplitudes are C2.
  std::vector<double> w(m);
  for (size_t i = 0; i < m; ++i) {
    const double x = std::clamp(v[i] / c.gait_full_speed, 0.0, 1.0);
    w[i] = x * x * (3 - 2 * x);
  }
  w = smoothClamped(w, 0.2 / kProfileDt);
  std::vector<double> dw(m, 0.0), ddw(m, 0.0);
  for (size_t i = 1; i + 1 < m; ++i) {
    dw[i] = (w[i + 1] - w[i - 1]) / (2 * kProfileDt);
    ddw[i] = (w[i + 1] - 2 * w[i] + w[i - 1]) / (kProfileDt * kProfileDt);
  }
  weight_of_t_ = {kProfileDt, w, dw, ddw};

  duration_ = (m - 1) * kProfileDt;
  if (duration_limit_s > 0.0) duration_ = std::min(duration_, duration_limit_s);
  Eigen::Vector3d prev = pose(0.0).t;
  for (double t = 0.01; t <= duration_ + 1e-9; t += 0.01) {
    const Eigen::Vector3d p = pose(t).t;
    path_length_ += (p - prev).norm();
    prev = p;
  }
}

BodyState GaitTrajectory::state(double t) const {
  const MotionConfig& c = config_;
  t = std::clamp(t, 0.0, duration_);
  const Jet s = s_of_t_.eval(t);
  const double u = s.v / ds_per_u_, du = s.d / ds_per_u_, ddu = s.dd / ds_per_u_;
  auto chain = [&](const Jet& f) { return Jet{f.v, f.d * du, f.dd * du * du + f.d * ddu}; };

  Eigen::Vector2d p, dp, ddp;
  splineXY(u, p, dp, ddp);
  const Eigen::Vector2d vxy = dp * du, axy = ddp * du * du + dp * ddu;
  const Jet yaw = chain(splineScalar(ctrl_heading_, heading_winding_, u));
  const Jet ground = chain(splineScalar(ctrl_ground_, 0.0, u));
  const Jet pitch_slope = chain(splineScalar(ctrl_pitch_, 0.0, u));
  const Jet roll_slope = chain(splineScalar(ctrl_roll_, 0.0, u));
  const Jet w = weight_of_t_.eval(t);

  const double omega_gait = 2 * kPi * c.gait_frequency_hz;
  const double phase = omega_gait * t;
  const double deg = kPi / 180.0;
  const Osc bounce = oscillation(w.v, w.d, w.dd, phase, omega_gait, 0.0);
  const Osc roll_osc = oscillation(w.v, w.d, w.dd, phase, omega_gait, 0.5 * kPi);
  const Osc pitch_osc = oscillation(w.v, w.d, w.dd, phase, omega_gait, 0.25 * kPi);

  const double z = ground.v + c.body_height + c.bounce_amplitude * bounce.v;
  const double dz = ground.d + c.bounce_amplitude * bounce.d;
  const double ddz = ground.dd + c.bounce_amplitude * bounce.dd;
  const double ra = c.roll_amplitude_deg * deg, pa = c.pitch_amplitude_deg * deg;
  const double r = roll_slope.v + ra * roll_osc.v, dr = roll_slope.d + ra * roll_osc.d,
               ddr = roll_slope.dd + ra * roll_osc.dd;
  const double q = pitch_slope.v + pa * pitch_osc.v, dq = pitch_slope.d + pa * pitch_osc.d,
               ddq = pitch_slope.dd + pa * pitch_osc.dd;
  const double y = yaw.v, dy = yaw.d, ddy = yaw.dd;

  BodyState out;
  const Eigen::Quaterniond rot = Eigen::AngleAxisd(y, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(q, Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(r, Eigen::Vector3d::UnitX());
  out.pose = Pose3(rot, Eigen::Vector3d(p.x(), p.y(), z));
  out.velocity = {vxy.x(), vxy.y(), dz};
  out.acceleration = {axy.x(), axy.y(), ddz};
  // Body rates of R = Rz(yaw) Ry(pitch) Rx(roll): omega_b = E(roll, pitch) [droll, dpitch, dyaw].
  const double sr = std::sin(r), cr = std::cos(r), sp = std::sin(q), cp = std::cos(q);
  out.omega = {dr - dy * sp, dq * cr + dy * cp * sr, -dq * sr + dy * cp * cr};
  out.alpha = {ddr - ddy * sp - dy * cp * dq,
               ddq * cr - dq * sr * dr + ddy * cp * sr + dy * (cp * cr * dr - sp * sr * dq),
               -ddq * sr - dq * cr * dr + ddy * cp * cr + dy * (-cp * sr * dr - sp * cr * dq)};
  out.speed_along_path = s.d;
  out.gait_weight = w.v;
  return out;
}

Pose3 GaitTrajectory::pose(double t) const { return state(t).pose; }
Eigen::Vector3d GaitTrajectory::velocity(double t) const { return state(t).velocity; }
Eigen::Vector3d GaitTrajectory::acceleration(double t) const { return state(t).acceleration; }
Eigen::Vector3d GaitTrajectory::angularVelocity(double t) const { return state(t).omega; }

}  // namespace legslam::sim
