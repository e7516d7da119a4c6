// The input ordering: the sequence it gives depends on the stamps alone, whatever the arrival order within the
// reorder window; streams that stall are passed over; late messages are passed on and counted.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "legslam/io/input_ordering.hpp"

namespace legslam::io {
namespace {

using Kind = FeedItem::Kind;

/// A message of a simulated robot: what it is, and when it reaches the node.
struct Message {
  Kind kind;
  double stamp;
  double arrival;
};

/// 4 s of a robot: IMU 200 Hz, leg odometry 100 Hz, joint states and contacts 250 Hz, scans 10 Hz (sweep
/// 0.0995 s, stamped at the first point), a GNSS fix per second. Stamps are not aligned across sensors.
std::vector<Message> robotMessages() {
  std::vector<Message> m;
  for (int i = 0; i < 800; ++i) m.push_back({Kind::kImu, 0.0013 + 0.005 * i, 0});
  for (int i = 0; i < 400; ++i) m.push_back({Kind::kLegOdometry, 0.0031 + 0.01 * i, 0});
  for (int i = 0; i < 1000; ++i) m.push_back({Kind::kJointState, 0.004 * i, 0});
  for (int i = 0; i < 1000; ++i) m.push_back({Kind::kFootContacts, 0.004 * i, 0});
  for (int i = 0; i < 39; ++i) m.push_back({Kind::kScan, 0.05 + 0.1 * i, 0});
  for (int i = 0; i < 4; ++i) m.push_back({Kind::kGnss, 0.5 + i, 0});
  return m;
}

constexpr double kSweep = 0.0995;

void push(InputOrdering& o, const Message& m) {
  switch (m.kind) {
    case Kind::kImu: { ImuSample s; s.t = m.stamp; o.push(s); break; }
    case Kind::kLegOdometry: { LegOdometry l; l.t = m.stamp; o.push(l); break; }
    case Kind::kJointState: { JointState j; j.t = m.stamp; o.pushJointState(j); break; }
    case Kind::kFootContacts: { JointState c; c.t = m.stamp; o.pushFootContacts(c); break; }
    case Kind::kGnss: { GnssPosition g; g.t = m.stamp; o.push(g); break; }
    case Kind::kScan: {
      Scan s;
      s.stamp = m.stamp;
      s.has_time = true;
      s.points.resize(2);
      s.points[1].time = static_cast<float>(kSweep);
      o.push(std::move(s));
      break;
    }
  }
}

using Released = std::vector<std::pair<Kind, double>>;

Released popAll(InputOrdering& o, Released& out) {
  while (auto item = o.pop()) out.emplace_back(item->kind, item->stamp);
  return out;
}

/// Pushes the messages in arrival order, popping whatever is released after each; then finishes.
Released run(std::vector<Message> messages, size_t* late = nullptr, size_t* max_held = nullptr,
             double window = 2.0) {
  std::stable_sort(messages.begin(), messages.end(),
                   [](const Message& a, const Message& b) { return a.arrival < b.arrival; });
  InputOrdering o(waitedKinds(true, true, true), window);
  Released out;
  for (const Message& m : messages) {
    push(o, m);
    popAll(o, out);
  }
  o.finish();
  popAll(o, out);
  if (late) *late = o.late();
  if (max_held) *max_held = o.maxHeld();
  return out;
}

/// The order the ordering promises, computed independently: by key (a scan's key is the first IMU stamp at
/// or after its last point), then kind.
Released expectedOrder(const std::vector<Message>& messages) {
  std::vector<double> imu;
  for (const Message& m : messages) {
    if (m.kind == Kind::kImu) imu.push_back(m.stamp);
  }
  std::sort(imu.begin(), imu.end());
  std::vector<std::tuple<double, int, double>> keyed;
  for (const Message& m : messages) {
    double key = m.stamp;
    if (m.kind == Kind::kScan) key = *std::lower_bound(imu.begin(), imu.end(), m.stamp + kSweep);
    keyed.emplace_back(key, static_cast<int>(m.kind), m.stamp);
  }
  std::sort(keyed.begin(), keyed.end());
  Released out;
  for (const auto& [key, kind, stamp] : keyed) out.emplace_back(static_cast<Kind>(kind), stamp);
  return out;
}

TEST(InputOrdering, AnyArrivalWithinTheWindowGivesTheStampOrder) {
  const std::vector<Message> base = robotMessages();
  const Released expected = expectedOrder(base);
  // A scan is published after its last point; every message is delayed at random by up to `spread` s; per
  // stream the arrival order stays the stamp order (one TCP connection per topic).
  std::mt19937 rng(7);
  for (const double spread : {0.0, 0.02, 0.3, 1.5}) {
    for (int trial = 0; trial < 5; ++trial) {
      std::vector<Message> m = base;
      std::uniform_real_distribution<double> delay(0.0, spread);
      std::array<double, FeedItem::kKinds> last{};
      last.fill(-1.0);
      for (Message& x : m) {
        const size_t k = static_cast<size_t>(x.kind);
        // GNSS is not waited for (sparse fixes would hold everything back): it arrives on time here.
        const double d = x.kind == Kind::kGnss ? 0.0 : delay(rng);
        x.arrival = std::max(last[k], x.stamp + (x.kind == Kind::kScan ? kSweep : 0.0) + d);
        last[k] = x.arrival;
      }
      size_t late = 1;
      const Released got = run(m, &late);
      EXPECT_EQ(late, 0u) << "spread " << spread;
      ASSERT_EQ(got.size(), expected.size());
      EXPECT_TRUE(got == expected) << "spread " << spread << " trial " << trial;
    }
  }
}

TEST(InputOrdering, ScanComesRightAfterTheImuThatCoversItsSweep) {
  std::vector<Message> m = robotMessages();
  for (Message& x : m) x.arrival = x.stamp + (x.kind == Kind::kScan ? kSweep : 0.0);
  const Released got = run(m);
  // The scan at 0.05 (last point 0.1495): IMU up to 0.1513 (the first sample at or after), then the scan.
  const auto scan = std::find(got.begin(), got.end(), std::make_pair(Kind::kScan, 0.05));
  ASSERT_NE(scan, got.end());
  auto prev_imu = std::find_if(std::make_reverse_iterator(scan), got.rend(),
                               [](const auto& r) { return r.first == Kind::kImu; });
  ASSERT_NE(prev_imu, got.rend());
  EXPECT_NEAR(prev_imu->second, 0.1513, 1e-9);
}

TEST(InputOrdering, ReleasesAsSoonAsEveryStreamHasPassed) {
  // Fed in stamp order, the ordering holds only what a stream could still precede: a bounded backlog, no
  // more than about one scan period of messages.
  std::vector<Message> m = robotMessages();
  for (Message& x : m) x.arrival = x.stamp + (x.kind == Kind::kScan ? kSweep : 0.0);
  size_t max_held = 0;
  run(m, nullptr, &max_held);
  EXPECT_LT(max_held, 200u);  // ~0.1 s of IMU, joints, contacts and leg odometry (20 + 25 + 25 + 10 per 0.1 s)
}

TEST(InputOrdering, SilentStreamIsPassedOverAfterTheWindow) {
  // Leg odometry is configured but never published: the rest flows once the window has passed, in order.
  std::vector<Message> m;
  for (const Message& x : robotMessages()) {
    if (x.kind != Kind::kLegOdometry) m.push_back(x);
  }
  for (Message& x : m) x.arrival = x.stamp + (x.kind == Kind::kScan ? kSweep : 0.0);
  std::stable_sort(m.begin(), m.end(), [](const Message& a, const Message& b) { return a.arrival < b.arrival; });
  InputOrdering o(waitedKinds(true, true, true), 0.5);
  Released out;
  double first_release_arrival = -1;
  for (const Message& x : m) {
    push(o, x);
    const size_t before = out.size();
    popAll(o, out);
    if (before == 0 && !out.empty()) first_release_arrival = x.arrival;
  }
  EXPECT_GT(first_release_arrival, 0.5);
  EXPECT_LT(first_release_arrival, 0.6);
  o.finish();
  popAll(o, out);
  EXPECT_EQ(o.late(), 0u);
  EXPECT_TRUE(out == expectedOrder(m));
}

TEST(InputOrdering, MessageLaterThanTheWindowIsPassedOnAndCounted) {
  std::vector<Message> m = robotMessages();
  for (Message& x : m) x.arrival = x.stamp + (x.kind == Kind::kScan ? kSweep : 0.0);
  // The leg odometry stalls for 3 s from t=1 (a controller that froze), then delivers its backlog.
  for (Message& x : m) {
    if (x.kind == Kind::kLegOdometry && x.stamp > 1.0 && x.stamp < 3.0) x.arrival = 3.0;
  }
  size_t late = 0;
  const Released got = run(m, &late, nullptr, 1.0);
  EXPECT_EQ(got.size(), m.size());  // nothing lost
  EXPECT_GT(late, 150u);  // most of the 200 held back came after the rest had moved on
  EXPECT_LE(late, 200u);
  // Everything else is in stamp order.
  Released others, expected_others;
  for (const auto& r : got) if (r.first != Kind::kLegOdometry) others.push_back(r);
  for (const auto& r : expectedOrder(m)) if (r.first != Kind::kLegOdometry) expected_others.push_back(r);
  EXPECT_TRUE(others == expected_others);
}

TEST(InputOrdering, WarningNamesTheWindowKeyAndTheFirstLateMessage) {
  InputOrdering o(waitedKinds(false, false, false), 1.0);
  for (int i = 0; i < 400; ++i) {
    ImuSample s;
    s.t = 0.005 * i;
    o.push(s);
    while (o.pop()) {
    }
  }
  ImuSample old;
  old.t = 0.5;  // behind its own stream
  o.push(old);
  EXPECT_TRUE(o.pop().has_value());
  EXPECT_EQ(o.late(), 1u);
  EXPECT_NE(o.warning().find("input.reorder_window"), std::string::npos) << o.warning();
  EXPECT_NE(o.warning().find("IMU at t=0.500"), std::string::npos) << o.warning();
}

TEST(ScanDropRule, DropsOnlyWhenBehindAndBusyAllAlong) {
  // A worker that paused at t=100 (nothing to do) and is handed a scan that ended at 98.5 while the newest
  // input is 100.2: the ordering held it (a burst after a silent stream), so it is kept.
  EXPECT_FALSE(dropScan(98.5, 100.2, 100.0, 1.0));
  // Busy since 98.0, the newest input at 100.2 and the scan 1.7 s behind: dropped.
  EXPECT_TRUE(dropScan(98.5, 100.2, 98.0, 1.0));
  // Busy all along but the scan only 0.5 s behind: kept.
  EXPECT_FALSE(dropScan(99.7, 100.2, 98.0, 1.0));
  // max_scan_lag 0: never.
  EXPECT_FALSE(dropScan(50.0, 100.2, 0.0, 0.0));
}

}  // namespace
}  // namespace legslam::io
