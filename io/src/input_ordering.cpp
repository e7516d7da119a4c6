#include "legslam/io/input_ordering.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace legslam::io {

namespace {
constexpr size_t kImu = static_cast<size_t>(FeedItem::Kind::kImu);
constexpr size_t kScan = static_cast<size_t>(FeedItem::Kind::kScan);

const char* kindName(size_t k) {
  static const char* names[] = {"IMU", "foot contacts", "joint states", "leg odometry", "scan", "GNSS"};
  return names[k];
}

/// (key, kind) pairs in the order's sense.
bool before(double key_a, size_t kind_a, double key_b, size_t kind_b) {
  return key_a < key_b || (key_a == key_b && kind_a < kind_b);
}

}  // namespace

double sweepEnd(const Scan& s) {
  float latest = 0.f;
  if (s.has_time) {
    for (const LidarPoint& p : s.points) latest = std::max(latest, p.time);
  }
  return s.stamp + latest;
}

std::array<bool, FeedItem::kKinds> waitedKinds(bool leg_odometry, bool joint_states, bool foot_contacts) {
  std::array<bool, FeedItem::kKinds> w{};
  w[kImu] = w[kScan] = true;
  w[static_cast<size_t>(FeedItem::Kind::kLegOdometry)] = leg_odometry;
  w[static_cast<size_t>(FeedItem::Kind::kJointState)] = joint_states;
  w[static_cast<size_t>(FeedItem::Kind::kFootContacts)] = foot_contacts;
  return w;
}

InputOrdering::InputOrdering(const std::array<bool, FeedItem::kKinds>& waited, double reorder_window)
    : waited_(waited), window_(reorder_window) {
  waited_[static_cast<size_t>(FeedItem::Kind::kGnss)] = false;
  last_.fill(kNone);
}

void InputOrdering::push(ImuSample s) {
  const double t = s.t;
  add({FeedItem::Kind::kImu, t, std::move(s)}, t, true);
}

void InputOrdering::push(LegOdometry o) {
  const double t = o.t;
  add({FeedItem::Kind::kLegOdometry, t, std::move(o)}, t, true);
}

void InputOrdering::pushJointState(JointState j) {
  const double t = j.t;
  add({FeedItem::Kind::kJointState, t, std::move(j)}, t, true);
}

void InputOrdering::pushFootContacts(JointState c) {
  const double t = c.t;
  add({FeedItem::Kind::kFootContacts, t, std::move(c)}, t, true);
}

void InputOrdering::push(GnssPosition g) {
  const double t = g.t;
  add({FeedItem::Kind::kGnss, t, std::move(g)}, t, true);
}

void InputOrdering::push(Scan s) {
  const double stamp = s.stamp, end = sweepEnd(s);
  add({FeedItem::Kind::kScan, stamp, std::move(s)}, end, false);
}

void InputOrdering::add(FeedItem item, double key, bool resolved) {
  const size_t kind = static_cast<size_t>(item.kind);
  if (!std::isfinite(key)) {  // no place in any order: on at once, for the estimator's checks
    late_queue_.push_back(std::move(item));
    return;
  }
  if (first_ == kNone) first_ = key;
  newest_ = std::max(newest_, key);
  // Behind what was released already (a stream that was passed over, or out of order by more than the order
  // waited): passed on at once, for the estimator's own checks.
  const bool behind_order = kind == kScan ? released_imu_ >= key : before(key, kind, released_key_, released_kind_);
  if (behind_order) {
    if (late_++ == 0) {
      first_late_t_ = item.stamp;
      first_late_kind_ = kindName(kind);
    }
    late_queue_.push_back(std::move(item));
    return;
  }
  auto& q = queues_[kind];
  if (kind == kScan && !resolved) {
    if (const std::optional<double> k = scanKey(key)) {
      key = *k;
      resolved = true;
    }
  }
  if (last_[kind] != kNone && key < last_[kind]) {
    // Behind its own stream but not behind the order: put back in its place.
    ++reordered_;
    const auto at = std::upper_bound(q.begin(), q.end(), key, [](double k, const Held& h) { return k < h.key; });
    q.insert(at, {std::move(item), key, resolved});
  } else {
    last_[kind] = key;
    q.push_back({std::move(item), key, resolved});
  }
  resolveScans();
  max_held_ = std::max(max_held_, held());
}

std::optional<double> InputOrdering::scanKey(double end) const {
  if (!waited_[kImu] || stalled(kImu) || finished_) return end;
  if (last_[kImu] == kNone || last_[kImu] < end) return std::nullopt;  // its covering IMU sample has not arrived
  // The first IMU sample at or after the last point; gone already only when the IMU was passed over.
  const auto& imu = queues_[kImu];
  const auto first =
      std::lower_bound(imu.begin(), imu.end(), end, [](const Held& h, double k) { return h.key < k; });
  return first != imu.end() ? first->key : end;
}

void InputOrdering::resolveScans() {
  auto& scans = queues_[kScan];
  // Unresolved scans are the newest ones: walk back from the end.
  auto it = scans.end();
  while (it != scans.begin() && !std::prev(it)->resolved) --it;
  for (; it != scans.end(); ++it) {
    const std::optional<double> key = scanKey(it->key);
    if (!key) return;
    it->key = *key;
    it->resolved = true;
  }
}

bool InputOrdering::stalled(size_t kind) const {
  const double last = last_[kind] == kNone ? first_ : last_[kind];
  return newest_ - last > window_;
}

bool InputOrdering::releasable(double key, size_t kind) const {
  for (size_t k = 0; k < FeedItem::kKinds; ++k) {
    if (k == kind || !waited_[k] || !queues_[k].empty() || stalled(k)) continue;
    // An empty stream's next message has a key past its last one (a scan's: past its last point).
    if (last_[k] == kNone || key > last_[k]) return false;
  }
  return true;
}

std::optional<FeedItem> InputOrdering::pop() {
  if (!late_queue_.empty()) {
    FeedItem item = std::move(late_queue_.front());
    late_queue_.pop_front();
    return item;
  }
  resolveScans();  // the IMU may have been passed over since
  size_t best = FeedItem::kKinds;
  for (size_t k = 0; k < FeedItem::kKinds; ++k) {
    if (queues_[k].empty()) continue;
    if (best == FeedItem::kKinds || before(queues_[k].front().key, k, queues_[best].front().key, best)) best = k;
  }
  if (best == FeedItem::kKinds) return std::nullopt;
  Held& head = queues_[best].front();
  if (!finished_ && (!head.resolved || !releasable(head.key, best))) return std::nullopt;
  released_key_ = head.key;
  released_kind_ = best;
  if (best == kImu) released_imu_ = head.key;
  FeedItem item = std::move(head.item);
  queues_[best].pop_front();
  return item;
}

size_t InputOrdering::held() const {
  size_t n = late_queue_.size();
  for (const auto& q : queues_) n += q.size();
  return n;
}

std::string InputOrdering::warning() const {
  if (late_ == 0) return "";
  char buf[300];
  std::snprintf(buf, sizeof(buf),
                "%zu message(s) arrived behind inputs already passed on (first: %s at t=%.3f) and were passed on "
                "out of stamp order (a stream more than input.reorder_window = %.1f s behind the others, or a "
                "scan after the next one)",
                late_, first_late_kind_.c_str(), first_late_t_, window_);
  return buf;
}

}  // namespace legslam::io
