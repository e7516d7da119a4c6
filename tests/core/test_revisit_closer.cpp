// Revisits on ray-cast scenes: a second pass over a room mapped 100 m earlier, its estimate drifted, becomes
// factors to the old keyframes only once two consecutive registrations agree with the odometry between them;
// a registration that disagrees with it and a stretch just walked add none, and a false alignment in a hall
// of pillars gives way to the true one, which explains more of the old map.
#include <gtest/gtest.h>

#include "core/test_lidar_scene.hpp"
#include "legslam/core/estimator/revisit_closer.hpp"

namespace legslam {
namespace {

using test::poseXYZYaw;

/// The old pass: keyframes along x at their true poses; then the second pass at `truths`, 100 m of walking
/// later, whose estimates are `estimates`. The LiDAR sits at the base origin.
struct SecondPass {
  std::vector<FeatureCloud> features;
  std::vector<LoopKeyframe> keyframes;
  Smoother smoother{SmootherConfig{}};
  EstimatorDiagnostics diag;
  RevisitCloser closer;
  std::vector<Pose3> truths;

  SecondPass(const test::Scene& scene, const std::vector<Pose3>& truth, const std::vector<Pose3>& estimates,
             const EstimatorConfig& config = defaults())
      : closer(config), truths(truth) {
    LidarModel model;
    FeatureExtractor extractor(model, FeatureConfig{});
    const std::vector<Pose3> old_poses = {poseXYZYaw(-2, 0, 0, 0), poseXYZYaw(-1, 0.1, 0, 2), poseXYZYaw(0, 0, 0, 0),
                                          poseXYZYaw(1, -0.1, 0, -2), poseXYZYaw(2, 0, 0, 0)};
    features.reserve(old_poses.size() + truth.size());  // keyframes point into it
    for (const Pose3& T : old_poses) features.push_back(extractor.extract(test::scanScene(scene, model, T)));
    for (const Pose3& T : truth) features.push_back(extractor.extract(test::scanScene(scene, model, T)));
    for (size_t i = 0; i < old_poses.size(); ++i) {
      keyframes.push_back({double(i), old_poses[i], double(i), &features[i]});
      smoother.addKeyframe(double(i), old_poses[i], Eigen::Vector3d::Zero(), ImuBias{});
    }
    for (size_t i = 0; i < estimates.size(); ++i) {
      keyframes.push_back({45.0 + i, estimates[i], 100.0 + i, &features[old_poses.size() + i]});
    }
  }
  static EstimatorConfig defaults() {
    EstimatorConfig c;
    c.extrinsics.base_lidar = Pose3::identity();
    return c;
  }
  /// The next keyframe of the second pass arrives: what the closer adds.
  std::vector<Revisit> next() {
    const size_t n = static_cast<size_t>(smoother.numKeyframes()) + 1;
    smoother.addKeyframe(keyframes[n - 1].t, keyframes[n - 1].T_world_base, Eigen::Vector3d::Zero(), ImuBias{});
    return closer.tryAt(smoother, std::vector<LoopKeyframe>(keyframes.begin(), keyframes.begin() + n), diag);
  }
};

/// The same drift (0.8 m and 2 deg) on every estimate of the second pass.
std::vector<Pose3> drifted(const std::vector<Pose3>& truths) {
  const Pose3 drift = poseXYZYaw(0.6, -0.5, 0.2, 2);
  std::vector<Pose3> out;
  for (const Pose3& T : truths) out.push_back(drift * T);
  return out;
}

TEST(RevisitCloser, TwoConsistentRegistrationsBecomeFactorsToTheOldPass) {
  const std::vector<Pose3> truths = {poseXYZYaw(0.3, 0.2, 0.0, 8), poseXYZYaw(1.3, 0.25, 0.0, 6)};
  SecondPass pass(test::roomWithBoxes(), truths, drifted(truths));
  EXPECT_TRUE(pass.next().empty()) << "the first registration waits for a second one";
  EXPECT_EQ(pass.diag.revisit_registered, 1u);
  const std::vector<Revisit> added = pass.next();
  ASSERT_EQ(added.size(), 2u) << "both, once they agree";
  EXPECT_EQ(pass.diag.revisit_factors, 2u);
  EXPECT_EQ(pass.smoother.numFactors(), 2u);
  for (size_t i = 0; i < added.size(); ++i) {
    const Revisit& r = added[i];
    EXPECT_EQ(r.to, 5 + static_cast<int>(i));
    const Pose3 expected = pass.keyframes[static_cast<size_t>(r.from)].T_world_base.inverse() * truths[i];
    EXPECT_LT((r.T_from_to.t - expected.t).norm(), 0.03) << i;
    EXPECT_LT(so3::log(r.T_from_to.q.conjugate() * expected.q).norm(), 0.3 * M_PI / 180) << i;
  }
}

TEST(RevisitCloser, ARegistrationThatDisagreesWithTheOdometryAddsNothing) {
  const std::vector<Pose3> truths = {poseXYZYaw(0.3, 0.2, 0.0, 8), poseXYZYaw(1.3, 0.25, 0.0, 6)};
  std::vector<Pose3> estimates = drifted(truths);
  estimates[1].t.y() += 0.3;  // the odometry between the two is 0.3 m off: one of the two registrations is wrong
  SecondPass pass(test::roomWithBoxes(), truths, estimates);
  EXPECT_TRUE(pass.next().empty());
  EXPECT_TRUE(pass.next().empty());
  EXPECT_EQ(pass.diag.revisit_registered, 2u);
  EXPECT_EQ(pass.diag.revisit_inconsistent, 1u);
  EXPECT_EQ(pass.smoother.numFactors(), 0u);
}

TEST(RevisitCloser, TheStretchJustWalkedIsNoRevisit) {
  const std::vector<Pose3> truths = {poseXYZYaw(0.3, 0.2, 0.0, 8)};
  SecondPass pass(test::roomWithBoxes(), truths, truths);
  pass.keyframes.back().path_length = 4.0 + 30.0;  // 30 m after the old keyframes: less than min_path_gap
  EXPECT_TRUE(pass.next().empty());
  EXPECT_EQ(pass.diag.revisit_candidates, 0u);
}

TEST(RevisitCloser, InAHallOfPillarsTheFalseAlignmentGivesWayToTheOneTheOldMapExplains) {
  // The second pass is really at x = 0.3 and 1.3, but its estimates have drifted 3.5 m along the hall:
  // registration snaps to the pillars one spacing ahead, which the ambiguity test refuses. The true
  // alignment, its rival, explains more than twice as much (the far pillars the old map holds only there),
  // so it is checked in its place, passes, and becomes the factors; the false one never does.
  const std::vector<Pose3> truths = {poseXYZYaw(0.3, 0.2, 0.0, 0), poseXYZYaw(1.3, 0.2, 0.0, 0)};
  std::vector<Pose3> estimates;
  for (const Pose3& T : truths) estimates.push_back(poseXYZYaw(T.t.x() + 3.5, T.t.y(), 0.0, 0));
  SecondPass pass(test::pillarHall(), truths, estimates);
  size_t added = 0;
  for (int k = 0; k < 2; ++k) {
    for (const Revisit& r : pass.next()) {
      const Pose3 expected = pass.keyframes[static_cast<size_t>(r.from)].T_world_base.inverse() * truths[r.to - 5];
      EXPECT_LT((r.T_from_to.t - expected.t).norm(), 0.05) << "keyframe " << r.to << ": a factor at the truth only";
      ++added;
    }
  }
  EXPECT_EQ(added, 2u) << "both keyframes, at the true alignment";
  EXPECT_EQ(pass.diag.revisit_factors, added);
}

TEST(RevisitCloser, UnderWayTheFullSearchReturnsBeforeAFalseAlignmentCarriesThePassAway) {
  // A repetitive street, walked again: two keyframes at their true estimates start the revisit, then the
  // estimate jumps 4 m along the street, one pillar spacing. One fine registration from the estimate settles on
  // the pillars there (it corrects almost nothing, and the jump is the odometry's too, so consecutive false
  // registrations agree with each other); the full search's ambiguity test, which the lamp posts and cars
  // decide, refuses that alignment. Old keyframes at x = -2..2; the second pass at x = 0.3..0.65.
  std::vector<Pose3> truths, estimates;
  for (int i = 0; i < 8; ++i) {
    truths.push_back(poseXYZYaw(0.3 + 0.05 * i, 0.2, 0.0, 0));
    estimates.push_back(poseXYZYaw(0.3 + 0.05 * i + (i >= 2 ? 4.0 : 0.0), 0.2, 0.0, 0));
  }
  const auto falseFactors = [&](int reverify_every) {
    EstimatorConfig c = SecondPass::defaults();
    c.revisit.reverify_every = reverify_every;
    SecondPass pass(test::repetitiveStreet(), truths, estimates, c);
    int n = 0, true_factors = 0;
    for (size_t i = 0; i < truths.size(); ++i) {
      for (const Revisit& r : pass.next()) {
        const Pose3 expected = pass.keyframes[static_cast<size_t>(r.from)].T_world_base.inverse() * truths[r.to - 5];
        ((r.T_from_to.t - expected.t).norm() > 3.0 ? n : true_factors)++;
      }
    }
    // The two before the jump; after it the full search may check the true alignment in the false one's place.
    EXPECT_GE(true_factors, 2) << "reverify_every " << reverify_every << ": the two before the jump";
    return n;
  };
  EXPECT_EQ(falseFactors(1), 0) << "every registration through the full search";
  const int every4 = falseFactors(4);
  EXPECT_LE(every4, 3) << "three tracked registrations at most: the fourth takes the full search, which refuses";
  EXPECT_EQ(falseFactors(1000), 6) << "tracking alone follows the false alignment to the end";
}

}  // namespace
}  // namespace legslam
