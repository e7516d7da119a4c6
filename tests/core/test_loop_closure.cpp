// Loop closure verification on ray-cast scenes: a drifted revisit of a distinctive room is registered back to
// the truth; the same revisit with a tighter drift gate is refused; and in a hall of identical pillars a
// revisit that registers one pillar spacing off (a false loop that fits perfectly) is refused as ambiguous.
// The same hall as a street (lamp posts and parked cars beside the pillars): the true loop is accepted,
// although its rival one pillar spacing off fits as many features, and a registration that fell on the false
// one gives way to the true one, which explains more than twice as much.
#include <gtest/gtest.h>

#include <cmath>

#include "core/test_lidar_scene.hpp"
#include "legslam/core/estimator/loop_closure.hpp"

namespace legslam {
namespace {

using test::poseXYZYaw;

/// The old visit: keyframes along x at the true poses (their estimates), 40 s before the revisit; then the
/// revisit at `truth`, whose estimate is `estimate` (the drift). The LiDAR sits at the base origin.
struct Revisit {
  std::vector<FeatureCloud> features;
  std::vector<LoopKeyframe> keyframes;
};

std::vector<Pose3> fiveOldPoses() {
  return {poseXYZYaw(-2, 0, 0, 0), poseXYZYaw(-1, 0.1, 0, 2), poseXYZYaw(0, 0, 0, 0), poseXYZYaw(1, -0.1, 0, -2),
          poseXYZYaw(2, 0, 0, 0)};
}

Revisit makeRevisit(const test::Scene& scene, const Pose3& truth, const Pose3& estimate,
                    const std::vector<Pose3>& old_poses = fiveOldPoses()) {
  LidarModel model;
  FeatureExtractor extractor(model, FeatureConfig{});
  Revisit r;
  for (const Pose3& T : old_poses) r.features.push_back(extractor.extract(test::scanScene(scene, model, T)));
  r.features.push_back(extractor.extract(test::scanScene(scene, model, truth)));
  for (size_t i = 0; i < old_poses.size(); ++i) {
    r.keyframes.push_back({double(i), old_poses[i], double(i), &r.features[i]});
  }
  r.keyframes.push_back({45.0, estimate, 100.0, &r.features.back()});  // 100 m since the old visit: 5 m gate
  return r;
}

LoopDetector detector(LoopClosureConfig config = {}) {
  config.enabled = true;
  return LoopDetector(config, MatcherConfig{}, Pose3::identity(), 0.2, 0.4);
}

TEST(LoopClosure, DriftedRevisitIsRegisteredBackToTheTruth) {
  const Pose3 truth = poseXYZYaw(0.5, 0.3, 0.0, 8);
  const Pose3 estimate = poseXYZYaw(1.2, -0.2, 0.4, 10);  // 0.95 m and 2 deg of drift
  const Revisit r = makeRevisit(test::roomWithBoxes(), truth, estimate);
  const LoopAttempt a = detector().tryClose(r.keyframes);
  ASSERT_EQ(a.candidate, 3);  // the old keyframe nearest to the estimate (x = 1)
  EXPECT_TRUE(a.registered);
  EXPECT_FALSE(a.ambiguous);
  EXPECT_TRUE(a.accepted);
  EXPECT_NEAR(a.correction, (truth.t - estimate.t).norm(), 0.03);
  // The factor's relative pose against the truth's.
  const Pose3 expected = r.keyframes[3].T_world_base.inverse() * truth;
  EXPECT_LT((a.T_candidate_newest.t - expected.t).norm(), 0.03);
  EXPECT_LT(so3::log(a.T_candidate_newest.q.conjugate() * expected.q).norm(), 0.2 * M_PI / 180);
}

TEST(LoopClosure, CorrectionBeyondTheDriftGateIsRefused) {
  const Pose3 truth = poseXYZYaw(0.5, 0.3, 0.0, 8);
  const Pose3 estimate = poseXYZYaw(1.2, -0.2, 0.4, 10);
  const Revisit r = makeRevisit(test::roomWithBoxes(), truth, estimate);
  LoopClosureConfig tight;
  tight.gate_min = 0.5;
  tight.gate_fraction = 0.005;  // 0.5 m over the 100 m travelled: less than the 0.95 m correction
  const LoopAttempt a = detector(tight).tryClose(r.keyframes);
  EXPECT_TRUE(a.registered);
  EXPECT_GT(a.correction, a.gate);
  EXPECT_FALSE(a.accepted);
  EXPECT_EQ(failedTest(a, tight.max_rmse), LoopTest::kGate);
}

TEST(LoopClosure, RepetitiveSceneStillClosesWhenTheDriftIsSmall) {
  // The same hall, 0.4 m of drift after 20 m: the alignments one pillar spacing away need a 4 m correction,
  // which 20 m of odometry cannot have drifted, so the match near the estimate is the only plausible one.
  const Pose3 truth = poseXYZYaw(0.3, 0.2, 0.0, 0);
  const Pose3 estimate = poseXYZYaw(0.6, 0.0, 0.15, 1);
  Revisit r = makeRevisit(test::pillarHall(), truth, estimate);
  r.keyframes.back().path_length = r.keyframes[3].path_length + 20.0;
  const LoopAttempt a = detector().tryClose(r.keyframes);
  EXPECT_TRUE(a.registered);
  EXPECT_FALSE(a.ambiguous);
  EXPECT_TRUE(a.accepted);
  const Pose3 expected = r.keyframes[a.candidate].T_world_base.inverse() * truth;
  EXPECT_LT((a.T_candidate_newest.t - expected.t).norm(), 0.05);
}

TEST(LoopClosure, NoCandidateWithinTheTimeGapOrRadius) {
  const Pose3 truth = poseXYZYaw(0.5, 0.3, 0.0, 8);
  Revisit r = makeRevisit(test::roomWithBoxes(), truth, truth);
  r.keyframes.back().t = 10.0;  // too recent
  EXPECT_EQ(detector().findCandidate(r.keyframes), -1);
  r.keyframes.back().t = 45.0;
  r.keyframes.back().T_world_base.t = Eigen::Vector3d(30, 0, 0);  // too far
  EXPECT_EQ(detector().findCandidate(r.keyframes), -1);
}

TEST(LoopClosure, FalseLoopInARepetitiveHallIsRefusedAsAmbiguous) {
  // The revisit is really at x = 0.3, but the estimate has drifted 3.5 m along the hall (within the 5 m that
  // 100 m of odometry may drift): registration snaps to the pillars one spacing (4 m) ahead, a perfect but
  // false fit, and the true alignment is just as plausible (the old visit mapped the hall from x = -8 to 12,
  // so the old map holds all that either alignment sees).
  const Pose3 truth = poseXYZYaw(0.3, 0.2, 0.0, 0);
  const Pose3 estimate = poseXYZYaw(3.8, 0.2, 0.0, 0);
  std::vector<Pose3> old_poses;
  for (int x = -8; x <= 12; x += 2) old_poses.push_back(poseXYZYaw(x, 0.1 * (x % 4 ? 1 : -1), 0, 0));
  const Revisit r = makeRevisit(test::pillarHall(), truth, estimate, old_poses);
  LoopClosureConfig no_ambiguity_test;
  no_ambiguity_test.ambiguity_shift = 0.0;
  const LoopAttempt naive = detector(no_ambiguity_test).tryClose(r.keyframes);
  ASSERT_TRUE(naive.registered);
  EXPECT_TRUE(naive.accepted) << "without the ambiguity test the false loop passes fitness and gate";
  const Pose3 expected = r.keyframes[naive.candidate].T_world_base.inverse() * truth;
  EXPECT_GT((naive.T_candidate_newest.t - expected.t).norm(), 3.0) << "and it is 4 m wrong";

  const LoopAttempt a = detector().tryClose(r.keyframes);
  EXPECT_TRUE(a.registered);
  EXPECT_TRUE(a.ambiguous);
  EXPECT_FALSE(a.accepted);
}

TEST(LoopClosure, RepetitiveStreetClosesAlthoughARivalFitsAsManyFeatures) {
  // 1.6 m of drift after 100 m (5 m gate). The registration one pillar spacing back fits about as many
  // features (ground, walls and pillars fit both), which an inlier count cannot tell apart; the lamp posts
  // and cars, which only the true alignment explains, can.
  const Pose3 truth = poseXYZYaw(0.3, 0.2, 0.0, 0);
  const Pose3 estimate = poseXYZYaw(1.8, -0.3, 0.2, 1);
  const Revisit r = makeRevisit(test::repetitiveStreet(), truth, estimate);
  const LoopAttempt a = detector().tryClose(r.keyframes);
  ASSERT_TRUE(a.registered);
  EXPECT_FALSE(a.ambiguous) << "support " << a.support << " against " << a.alternative_support;
  EXPECT_TRUE(a.accepted);
  const Pose3 expected = r.keyframes[a.candidate].T_world_base.inverse() * truth;
  EXPECT_LT((a.T_candidate_newest.t - expected.t).norm(), 0.05);
  ASSERT_GT(a.alternative_inliers, 0) << "a rival alignment was found";
  // More than 0.8 of the inliers: the inlier-count test loop closure had before (stop 33) refused this loop.
  EXPECT_GT(a.alternative_inliers, 0.8 * a.inliers) << "it fits nearly as many features";
  EXPECT_GT(a.support, 2 * a.alternative_support + detector().config().ambiguity_min_support);
}

TEST(LoopClosure, ARegistrationOnePillarOffInAStreetGivesWayToTheTrueLoop) {
  // Drifted 3.5 m along the street: registration from the estimate snaps to the pillars 4 m ahead, and the true
  // alignment, which the lamp posts and cars support, makes it ambiguous. That rival explains more than twice
  // as much, so it is tested in its place (the first alignment among its rivals) and closes the loop.
  const Pose3 truth = poseXYZYaw(0.3, 0.2, 0.0, 0);
  const Pose3 estimate = poseXYZYaw(3.8, 0.2, 0.0, 0);
  const Revisit r = makeRevisit(test::repetitiveStreet(), truth, estimate);
  LoopClosureConfig config;
  const LoopAttempt a = detector(config).tryClose(r.keyframes);
  ASSERT_TRUE(a.registered);
  EXPECT_FALSE(a.ambiguous);
  EXPECT_TRUE(a.accepted);
  const Pose3 expected = r.keyframes[a.candidate].T_world_base.inverse() * truth;
  EXPECT_LT((a.T_candidate_newest.t - expected.t).norm(), 0.05) << "the true loop, not the one 4 m off";
  EXPECT_NEAR(a.correction, 3.5, 0.05);
  EXPECT_LT(a.alternative_support, config.ambiguity_ratio * a.support) << "and it passes against its rivals";
}

TEST(LoopClosure, AfterDriftBeyondTheCoarsePassTheTrueLoopIsFoundStepByStep) {
  // Drifted 7.5 m along the street after 200 m (10 m gate): registration from the estimate snaps to the pillars
  // 8 m ahead, its dominant rival can be the pillars 4 m ahead, and only that one's rival is the true loop.
  // Each alignment that explains twice as much as the one before is tested in its place, the ones before among
  // its rivals, until one passes.
  const Pose3 truth = poseXYZYaw(0.3, 0.2, 0.0, 0);
  const Pose3 estimate = poseXYZYaw(7.8, 0.2, 0.0, 0);
  Revisit r = makeRevisit(test::repetitiveStreet(), truth, estimate);
  r.keyframes.back().path_length = r.keyframes[3].path_length + 200.0;
  LoopClosureConfig config;
  const LoopAttempt a = detector(config).tryClose(r.keyframes);
  ASSERT_TRUE(a.registered);
  EXPECT_TRUE(a.accepted) << "support " << a.support << " against " << a.alternative_support;
  const Pose3 expected = r.keyframes[a.candidate].T_world_base.inverse() * truth;
  EXPECT_LT((a.T_candidate_newest.t - expected.t).norm(), 0.05) << "the true loop";
  EXPECT_NEAR(a.correction, 7.5, 0.05);
}

TEST(LoopClosure, RivalsAreSoughtAsFarAsTheDriftGateAllows) {
  // Pillars 8 m apart and 7.5 m of drift after 200 m (10 m gate): registration snaps to the pillars 8 m
  // ahead. Rivals sought only one 3 m shift away converge back to that false alignment and find none; the
  // starts 6 and 9 m behind reach the true one, which the old map (x = -2..2) supports at its far pillars more
  // than the false one, so it replaces it.
  const Pose3 truth = poseXYZYaw(0.3, 0.2, 0.0, 0);
  const Pose3 estimate = poseXYZYaw(7.8, 0.2, 0.0, 0);
  Revisit r = makeRevisit(test::pillarHall(8.0), truth, estimate);
  r.keyframes.back().path_length = r.keyframes[3].path_length + 200.0;
  LoopClosureConfig near_only;
  near_only.ambiguity_reach = near_only.ambiguity_shift;
  const LoopAttempt naive = detector(near_only).tryClose(r.keyframes);
  ASSERT_TRUE(naive.registered);
  const Pose3 expected = r.keyframes[naive.candidate].T_world_base.inverse() * truth;
  ASSERT_GT((naive.T_candidate_newest.t - expected.t).norm(), 6.0) << "registered one pillar spacing off";
  EXPECT_TRUE(naive.accepted) << "no rival within one shift: the false loop passes";
  const LoopAttempt a = detector().tryClose(r.keyframes);
  EXPECT_TRUE(a.accepted);
  const Pose3 expected_a = r.keyframes[a.candidate].T_world_base.inverse() * truth;
  EXPECT_LT((a.T_candidate_newest.t - expected_a.t).norm(), 0.05) << "the true loop, found 8 m behind";
}

TEST(LoopClosure, FailedTestNamesTheFirstTestAnAttemptFailed) {
  LoopAttempt a;
  EXPECT_EQ(failedTest(a, 0.1), LoopTest::kRegistration);
  a.registered = true;
  a.rmse = 0.05;
  a.correction = 1.0;
  a.gate = 2.0;
  EXPECT_EQ(failedTest(a, 0.1), LoopTest::kNone);
  a.ambiguous = true;
  EXPECT_EQ(failedTest(a, 0.1), LoopTest::kAmbiguity);
  a.correction = 3.0;  // the gate runs before the ambiguity test
  EXPECT_EQ(failedTest(a, 0.1), LoopTest::kGate);
  a.rmse = std::nan("");  // a fit that is not a number fails the fitness test
  EXPECT_EQ(failedTest(a, 0.1), LoopTest::kFitness);
  EXPECT_STREQ(outcomeOf(LoopTest::kFitness), "fitness");
  EXPECT_STREQ(outcomeOf(LoopTest::kRegistration), "unregistered");
  EXPECT_STREQ(outcomeOf(LoopTest::kAmbiguity), "ambiguous");
}

}  // namespace
}  // namespace legslam
