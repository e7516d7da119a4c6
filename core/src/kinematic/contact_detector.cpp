#include "legslam/core/kinematic/contact_detector.hpp"

#include <cmath>
#include <limits>

#include "legslam/core/error.hpp"

namespace legslam {

ContactDetector::ContactDetector(const ContactDetectorConfig& config)
    : config_(config),
      pending_since_(std::numeric_limits<double>::quiet_NaN()),
      last_switch_(-std::numeric_limits<double>::infinity()) {
  if (!(config.break_force <= config.make_force)) {
    throw Error("contact: break_force (" + std::to_string(config.break_force) + ") must not exceed make_force (" +
                std::to_string(config.make_force) + ")");
  }
  if (!(config.make_time >= 0) || !(config.break_time >= 0)) throw Error("contact: make_time and break_time must be >= 0");
}

bool ContactDetector::apply(double t, bool want_make, bool want_break) {
  const bool asks_switch = contact_ ? want_break : want_make;
  if (!asks_switch) {
    pending_since_ = std::numeric_limits<double>::quiet_NaN();
    return contact_;
  }
  if (std::isnan(pending_since_)) pending_since_ = t;
  const double hold = contact_ ? config_.break_time : config_.make_time;
  if (t - pending_since_ >= hold - 1e-9) {
    contact_ = !contact_;
    last_switch_ = t;
    pending_since_ = std::numeric_limits<double>::quiet_NaN();
  }
  return contact_;
}

bool ContactDetector::update(double t, double force) {
  if (!std::isfinite(force)) return contact_;  // an unknown force keeps the state
  return apply(t, force >= config_.make_force, force <= config_.break_force);
}

bool ContactDetector::updateFlag(double t, bool contact) { return apply(t, contact, !contact); }

}  // namespace legslam
