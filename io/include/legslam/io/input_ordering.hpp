#pragma once
// One order for every input, fixed by the stamps, whatever order the messages arrive in. A bag read by
// `legslam run` and the same data reaching legslam_node over TCP under any CPU load then reach the estimator
// in the same sequence, so they give the same estimate (DESIGN.md: the node is `legslam run` on a live feed).
//
// The order: by key, equal keys by kind (IMU, foot contacts, joint states, leg odometry, scan, GNSS), equal
// kinds by arrival. A message's key is its stamp, except a scan's: the first IMU stamp at or after the scan's
// last point, so the IMU that covers the sweep (and the leg odometry up to it) comes just before its scan and
// the estimator processes the scan the moment it is released.
//
// A message is released once no stream can still deliver something that goes before it: every stream it
// waits for has delivered a message at or past its key. A stream silent for more than `reorder_window`
// seconds of data time (behind the newest input) is not waited for until it speaks again; what it then
// delivers behind messages already released is passed on at once and counted as late (the estimator's own
// out-of-order checks then apply). A message behind its own stream but not behind the order is put back in
// its place. Within that window the sequence depends on the stamps alone.
#include <array>
#include <cstddef>
#include <deque>
#include <limits>
#include <optional>
#include <string>
#include <variant>

#include "legslam/core/measurements.hpp"

namespace legslam::io {

/// One input on its way to the estimator.
struct FeedItem {
  /// Also the order of equal keys: a joint state finds the IMU and the contacts of its own stamp.
  enum class Kind { kImu, kFootContacts, kJointState, kLegOdometry, kScan, kGnss };
  static constexpr size_t kKinds = 6;
  Kind kind = Kind::kImu;
  double stamp = 0;  ///< the message's stamp (a scan's: its first point)
  std::variant<ImuSample, JointState, LegOdometry, Scan, GnssPosition> data;
};

class InputOrdering {
 public:
  /// `waited[k]`: whether the order waits for kind k (a stream configured and expected); GNSS is never
  /// waited for (fixes are sparse). `reorder_window`: data seconds a stream may lag before it is passed over.
  InputOrdering(const std::array<bool, FeedItem::kKinds>& waited, double reorder_window);

  void push(ImuSample s);
  void push(LegOdometry o);
  void pushJointState(JointState j);
  void pushFootContacts(JointState c);
  void push(Scan s);
  void push(GnssPosition g);

  /// The next input in the order, once it is known to be next (nullopt: wait for more input).
  std::optional<FeedItem> pop();
  /// End of data: pop() then returns everything held, in order, without waiting.
  void finish() { finished_ = true; }

  /// The newest stamp that has arrived on any stream (a scan counts by its last point); -inf before any.
  double newestArrival() const { return newest_; }
  size_t held() const;
  size_t maxHeld() const { return max_held_; }
  size_t late() const { return late_; }
  /// Messages that arrived behind their own stream's newest but in time, and were put back in stamp order.
  size_t reordered() const { return reordered_; }
  /// One line for the run's warnings, empty when nothing arrived late.
  std::string warning() const;

 private:
  struct Held {
    FeedItem item;
    double key;
    bool resolved;  ///< a scan's key is known (its covering IMU sample arrived, or the IMU is not waited for)
  };
  static constexpr double kNone = -std::numeric_limits<double>::infinity();

  void add(FeedItem item, double key, bool resolved);
  /// A scan's key from its last point: the first IMU stamp at or after it (nullopt: not arrived yet).
  std::optional<double> scanKey(double end) const;
  void resolveScans();
  bool stalled(size_t kind) const;
  /// Whether (key, kind) goes before everything the other streams can still deliver.
  bool releasable(double key, size_t kind) const;

  std::array<bool, FeedItem::kKinds> waited_;
  double window_;
  std::array<std::deque<Held>, FeedItem::kKinds> queues_;
  std::deque<FeedItem> late_queue_;       ///< arrived behind released messages: passed on first
  std::array<double, FeedItem::kKinds> last_{};  ///< newest key (scans: last point) pushed per stream
  double newest_ = kNone, first_ = kNone;
  double released_key_ = kNone;           ///< key of the last message released in order
  size_t released_kind_ = 0;
  double released_imu_ = kNone;           ///< stamp of the newest IMU sample released
  size_t late_ = 0, reordered_ = 0, max_held_ = 0;
  double first_late_t_ = 0;
  std::string first_late_kind_;
  bool finished_ = false;
};

/// legslam_node's rule for a scan whose turn has come (input.max_scan_lag): drop it when its last point is more
/// than `max_lag` s of data behind the newest input and the worker has been busy without a pause for as long
/// (`newest_when_idle`: the newest input when it last found nothing to do). Scans the ordering held back for a
/// silent stream come out old in one burst after a pause, and are kept. `max_lag` 0 never drops.
inline bool dropScan(double scan_end, double newest, double newest_when_idle, double max_lag) {
  return max_lag > 0.0 && newest - scan_end > max_lag && newest - newest_when_idle > max_lag;
}

/// A scan's last point: its stamp plus its latest point time (the stamp without per-point time).
double sweepEnd(const Scan& scan);

/// Which kinds to wait for under a run's topics: IMU and scans always, the leg odometry topic when it feeds the
/// lane, joint states and foot contacts when the leg odometry is computed from them (FK).
std::array<bool, FeedItem::kKinds> waitedKinds(bool leg_odometry, bool joint_states, bool foot_contacts);

}  // namespace legslam::io
