// Keyframe retirement: which old keyframes release their clouds.
#include <gtest/gtest.h>

#include <algorithm>

#include "legslam/core/estimator/keyframe_retirement.hpp"

namespace legslam {
namespace {

/// Laps of a 100 m straight-and-back route at 1 m/s, a keyframe every metre (one per second).
std::vector<RetirementCandidate> laps(int n) {
  std::vector<RetirementCandidate> kfs;
  double t = 0;
  for (int lap = 0; lap < n; ++lap) {
    for (int i = 0; i < 100; ++i, t += 1.0)
      kfs.push_back({t, Eigen::Vector3d(i + 0.5, 0.3, 0.0), true, false});
    t += 20.0;  // a stop at the end of the route before the next lap
  }
  return kfs;
}

void releaseClouds(std::vector<RetirementCandidate>& kfs, const std::vector<int>& retired) {
  for (int i : retired) kfs[static_cast<size_t>(i)].has_clouds = false;
}

int lapOf(int i) { return i / 100; }

/// Retirement on (mapping.retire_after: 60, the default).
RetirementConfig on() {
  RetirementConfig c;
  c.settle_time = 60.0;
  return c;
}

TEST(KeyframeRetirement, OnePassKeepsEveryKeyframe) {
  std::vector<RetirementCandidate> kfs = laps(1);
  kfs.push_back({500.0, Eigen::Vector3d(500, 0, 0), true, false});  // much later, elsewhere
  EXPECT_TRUE(keyframesToRetire(kfs, on(), 2.0).empty());
}

TEST(KeyframeRetirement, LapsKeepTheFirstAndTheLatestSettledPass) {
  std::vector<RetirementCandidate> kfs = laps(5);  // laps 120 s apart
  const std::vector<int> retired = keyframesToRetire(kfs, on(), 2.0);
  // Settled: older than 60 s before the newest keyframe (t = 579), so laps 0-3 and lap 4's first 39 metres.
  // Each 2 m cell holds two keyframes per lap; laps 1 and 2 are passes between the first and the latest
  // settled one (lap 3's, or lap 4's in the cells up to 40 m, where lap 3 is retired too).
  const auto count = [&](int lap) {
    return std::count_if(retired.begin(), retired.end(), [&](int i) { return lapOf(i) == lap; });
  };
  EXPECT_EQ(count(0), 0);
  EXPECT_EQ(count(1), 100);
  EXPECT_EQ(count(2), 100);
  EXPECT_EQ(count(3), 40);
  EXPECT_EQ(count(4), 0);
  for (int i : retired) {
    if (lapOf(i) == 3) {
      EXPECT_LT(i % 100, 40) << i;
    }
  }
  // Another call retires nothing more: the choice is stable.
  releaseClouds(kfs, retired);
  EXPECT_TRUE(keyframesToRetire(kfs, on(), 2.0).empty());
}

TEST(KeyframeRetirement, CloudsStayBoundedByThePlaceNotTheLaps) {
  // After each lap, retirement runs: the keyframes with clouds stay near three laps' worth (the first, the
  // latest settled and the unsettled newest), however many laps.
  std::vector<RetirementCandidate> all = laps(12);
  std::vector<RetirementCandidate> kfs;
  for (size_t i = 0; i < all.size(); ++i) {
    kfs.push_back(all[i]);
    if (i % 10 == 9) releaseClouds(kfs, keyframesToRetire(kfs, on(), 2.0));
    if (i % 100 == 99) {
      const auto kept =
          std::count_if(kfs.begin(), kfs.end(), [](const RetirementCandidate& k) { return k.has_clouds; });
      EXPECT_LE(kept, 300) << "after lap " << i / 100;
    }
  }
}

TEST(KeyframeRetirement, StandingKeepsTheFirstAndLastFewAndWhatTheSubmapUses) {
  std::vector<RetirementCandidate> kfs;
  for (int i = 0; i < 200; ++i) kfs.push_back({5.0 * i, Eigen::Vector3d(0.2, 0.2, 0), true, i == 50});
  const RetirementConfig c = on();  // a keyframe every 5 s while standing: one long pass
  const std::vector<int> retired = keyframesToRetire(kfs, c, 2.0);
  // Settled: t < 995 - 60, i.e. keyframes 0..186; kept: 0-2 and 184-186, and 50 (in the submap).
  ASSERT_EQ(retired.size(), 187u - 6u - 1u);
  EXPECT_EQ(retired.front(), 3);
  EXPECT_EQ(retired.back(), 183);
  EXPECT_EQ(std::count(retired.begin(), retired.end(), 50), 0);
}

TEST(KeyframeRetirement, OffKeepsEverything) {
  RetirementConfig c = on();
  c.settle_time = 0.0;
  EXPECT_TRUE(keyframesToRetire(laps(5), c, 2.0).empty());
}

}  // namespace
}  // namespace legslam
