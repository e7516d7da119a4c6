#pragma once
// Guards a topic against single glitched header stamps that leap ahead: without it one IMU sample stamped
// 100 s in the future would make every later sample look out of order (the stream would end there), and one
// such scan would wait forever for IMU data to cover it.
//
// A message more than max_jump_s ahead of the topic's previous stamp is held back until the next message
// shows what happened: if the next stamp is not earlier, the topic's clock really moved (a gap, or a clock
// jump of every sensor) and both are delivered; if it is earlier, the held message was a glitch and is
// dropped and counted. The cost is one message of delay after a jump only.
#include <cstddef>
#include <cstdio>
#include <optional>
#include <string>
#include <utility>

namespace legslam::io {

template <typename Message>
class StampJumpGuard {
 public:
  explicit StampJumpGuard(std::string topic, double max_jump_s = 1.0)
      : topic_(std::move(topic)), max_jump_(max_jump_s) {}

  /// Passes `m` (stamp t) on to deliver(m), now or after the next push (see above). m is moved on (deliver
  /// receives an rvalue), so a large message such as a scan is not copied on its way.
  template <typename Deliver>
  void push(Message m, double t, Deliver&& deliver) {
    if (held_) {
      if (t >= held_t_) {
        deliver(std::move(*held_));
        last_t_ = held_t_;
      } else {
        ++dropped_;
        if (dropped_ == 1) first_dropped_t_ = held_t_;
      }
      held_.reset();
    }
    if (has_last_ && t > last_t_ + max_jump_) {
      held_ = std::move(m);
      held_t_ = t;
      return;
    }
    deliver(std::move(m));
    if (!has_last_ || t > last_t_) last_t_ = t;
    has_last_ = true;
  }

  /// End of data: a message still held is delivered (nothing later contradicts it).
  template <typename Deliver>
  void flush(Deliver&& deliver) {
    if (held_) deliver(std::move(*held_));
    held_.reset();
  }

  size_t dropped() const { return dropped_; }

  /// One line for the run's warnings, empty when nothing was dropped.
  std::string warning() const {
    if (dropped_ == 0) return "";
    char buf[96];
    std::snprintf(buf, sizeof(buf), "%zu message(s) with a stamp leaping more than %.1f s ahead (first at t=%.3f)",
                  dropped_, max_jump_, first_dropped_t_);
    return "topic " + topic_ + ": " + buf + " dropped as glitches";
  }

 private:
  std::string topic_;
  double max_jump_;
  bool has_last_ = false;
  double last_t_ = 0;
  std::optional<Message> held_;
  double held_t_ = 0;
  size_t dropped_ = 0;
  double first_dropped_t_ = 0;
};

}  // namespace legslam::io
