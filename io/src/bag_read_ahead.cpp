// readBagAhead: the bag is read and decoded on a second thread while the caller's thread runs the sink.
// The sink sees the same calls in the same order as with readBag, so results do not depend on it.
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <variant>

#include "legslam/io/bag_reader.hpp"

namespace legslam::io {

namespace {

struct Progress {
  double fraction;
};
struct FootContacts {
  JointState contacts;
};
using Item = std::variant<Scan, ImuSample, LegOdometry, JointState, FootContacts, StampedPose, GnssFix, Progress>;

// A bounded queue between the reading thread and the caller's.
class ItemQueue {
 public:
  explicit ItemQueue(size_t capacity) : capacity_(capacity) {}
  /// False when the consumer has stopped (the item is dropped).
  bool push(Item item) {
    std::unique_lock<std::mutex> lock(m_);
    not_full_.wait(lock, [&] { return items_.size() < capacity_ || stopped_; });
    if (stopped_) return false;
    items_.push_back(std::move(item));
    not_empty_.notify_one();
    return true;
  }
  /// False when the producer is done and everything was taken.
  bool pop(Item* item) {
    std::unique_lock<std::mutex> lock(m_);
    not_empty_.wait(lock, [&] { return !items_.empty() || done_; });
    if (items_.empty()) return false;
    *item = std::move(items_.front());
    items_.pop_front();
    not_full_.notify_one();
    return true;
  }
  void producerDone() {
    std::lock_guard<std::mutex> lock(m_);
    done_ = true;
    not_empty_.notify_all();
  }
  void consumerStopped() {
    std::lock_guard<std::mutex> lock(m_);
    stopped_ = true;
    not_full_.notify_all();
  }
  bool stopped() {
    std::lock_guard<std::mutex> lock(m_);
    return stopped_;
  }

 private:
  std::mutex m_;
  std::condition_variable not_full_, not_empty_;
  std::deque<Item> items_;
  size_t capacity_;
  bool done_ = false, stopped_ = false;
};

}  // namespace

BagReadStats readBagAhead(const std::string& path, const BagTopics& topics, const MeasurementSink& sink,
                          size_t queue_items) {
  ItemQueue queue(std::max<size_t>(queue_items, 1));
  BagReadStats stats;
  std::exception_ptr reader_error;
  // The reader's sink only queues; the real sink runs below, on this thread.
  MeasurementSink producer;
  if (sink.on_scan) producer.on_scan = [&](Scan&& s) { queue.push(std::move(s)); };
  if (sink.on_imu) producer.on_imu = [&](const ImuSample& s) { queue.push(s); };
  if (sink.on_leg_odometry) producer.on_leg_odometry = [&](const LegOdometry& o) { queue.push(o); };
  if (sink.on_joint_state) producer.on_joint_state = [&](const JointState& j) { queue.push(j); };
  if (sink.on_foot_contacts) producer.on_foot_contacts = [&](const JointState& c) { queue.push(FootContacts{c}); };
  if (sink.on_ground_truth) producer.on_ground_truth = [&](const StampedPose& p) { queue.push(p); };
  if (sink.on_gnss) producer.on_gnss = [&](const GnssFix& f) { queue.push(f); };
  // Progress is queued too (the sink's progress sees the state of the items before it); the reader stops
  // once the consumer has said stop or failed.
  producer.on_progress = [&](double fraction) {
    if (sink.on_progress) queue.push(Progress{fraction});
    return !queue.stopped();
  };
  std::thread reader([&] {
    try {
      stats = readBag(path, topics, producer);
    } catch (...) {
      reader_error = std::current_exception();
    }
    queue.producerDone();
  });

  std::exception_ptr sink_error;
  Item item;
  while (queue.pop(&item)) {
    if (sink_error) continue;  // drain, so the reader can finish
    try {
      std::visit(
          [&](auto& v) {
            using T = std::decay_t<decltype(v)>;
            if constexpr (std::is_same_v<T, Scan>) sink.on_scan(std::move(v));
            else if constexpr (std::is_same_v<T, ImuSample>) sink.on_imu(v);
            else if constexpr (std::is_same_v<T, LegOdometry>) sink.on_leg_odometry(v);
            else if constexpr (std::is_same_v<T, JointState>) sink.on_joint_state(v);
            else if constexpr (std::is_same_v<T, FootContacts>) sink.on_foot_contacts(v.contacts);
            else if constexpr (std::is_same_v<T, StampedPose>) sink.on_ground_truth(v);
            else if constexpr (std::is_same_v<T, GnssFix>) sink.on_gnss(v);
            else if (!sink.on_progress(v.fraction)) queue.consumerStopped();
          },
          item);
    } catch (...) {
      sink_error = std::current_exception();
      queue.consumerStopped();
    }
  }
  reader.join();
  if (sink_error) std::rethrow_exception(sink_error);  // the caller's own exception, as with readBag
  if (reader_error) std::rethrow_exception(reader_error);
  return stats;
}

}  // namespace legslam::io
