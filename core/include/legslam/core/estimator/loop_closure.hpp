#pragma once
// Loop closure for the LiDAR lane (as LIO-SAM does it): when the newest keyframe comes back within a radius
// of a keyframe seen long enough ago, its features are registered against a submap around that old
// keyframe; a registration that fits well and moves the pose by no more than the drift the odometry can
// plausibly have accumulated becomes a relative pose factor (with a robust kernel) between the two.
//
// Three tests guard against false loops. The ambiguity test rejects a false candidate in a repetitive scene:
// a row of identical pillars registers just as well one spacing off, so the registration is repeated from
// starts shifted ahead, behind and sideways, and a second alignment within the drift gate that is about as
// well supported means the match is not unique. Support counts only the features one alignment explains and
// the other moves off their surface: along a street the ground and the facades fit every shift, so a plain
// inlier count calls every repetitive street ambiguous, while its lamp posts, cars and alleys tell the true
// alignment apart. The drift gate rejects a correction larger than what the path since the old keyframe could
// plausibly have drifted (and so rules out alternatives that are further off). Pairwise consistency
// (LoopCloser) accepts a loop only when the registration before it agrees.
#include <optional>
#include <vector>

#include "legslam/core/lidar/feature_extractor.hpp"
#include "legslam/core/lidar/local_map.hpp"
#include "legslam/core/lidar/scan_matcher.hpp"
#include "legslam/core/math/pose3.hpp"

namespace legslam {

struct LoopClosureConfig {
  bool enabled = false;
  double search_radius = 15.0;  ///< m, candidates this close to the newest keyframe (LIO-SAM: 15 m)
  double min_time_gap = 30.0;   ///< s, and at least this much older (LIO-SAM: 30 s)
  double min_path_gap = 0.0;    ///< m, and at least this much walked since (0 = no such test)
  int submap_keyframes = 25;    ///< the candidate's submap: this many keyframes on each side (LIO-SAM: 25)
  double min_interval = 5.0;    ///< s between two accepted loop closures
  double attempt_interval = 1.0;  ///< s between two attempts (LIO-SAM checks at 1 Hz)
  double max_rmse = 0.1;        ///< m, fitness: weighted RMS point-to-feature distance after registration
  double coarse_search = 3.0;   ///< m, neighbour distance of the first, coarse registration pass
  /// Gate: the correction may not exceed max(gate_min, gate_fraction * path since the candidate).
  double gate_min = 1.0;        ///< m
  double gate_fraction = 0.05;  ///< of the path length
  /// Ambiguity test: registrations started from shifted poses that converge elsewhere (more than half of
  /// ambiguity_shift away) and lie within the drift gate too are the best alignment's rivals. The starts lie
  /// ambiguity_shift (m) apart along the robot's heading, ahead and behind, as far as the gate allows up to
  /// ambiguity_reach (m), and one ambiguity_shift to either side. The best alignment and each rival are
  /// compared by their support: the features (within inlier_distance of the map) that one explains and that
  /// the other moves off their line or plane. The loop is ambiguous when the best alignment's support is below
  /// ambiguity_min_support or a rival's reaches ambiguity_ratio of it. ambiguity_shift 0 = no test.
  double ambiguity_shift = 3.0;
  double ambiguity_reach = 9.0;
  double ambiguity_ratio = 0.5;
  int ambiguity_min_support = 30;
  double inlier_distance = 0.1;  ///< m
  /// Pairwise consistency: a loop is accepted only when a registration at most consistency_window seconds
  /// before it (accepted or not, to any old keyframe) agrees with it: their relative pose against the
  /// odometry's, m and rad. 0 = no such test.
  double consistency_window = 6.0;
  double consistency_trans = 0.1;
  double consistency_rot = 0.02;
  /// Loop factor sigmas [rot rad x3; trans m x3] and the Cauchy kernel scale on the whitened residual.
  Vector6d sigmas = (Vector6d() << 0.01, 0.01, 0.01, 0.05, 0.05, 0.05).finished();
  double robust_scale = 3.0;  ///< 1 refuses a true loop that the serial design's overconfident odometry disagrees with
};

/// Revisits: while the robot walks where it has been before, every keyframe is registered against the old
/// visit's keyframes (as a loop closure is, with its tests) and becomes a relative pose factor to the old
/// keyframe. The fixed-lag window holds the old keyframe fixed, so the old map pulls the pose back without a
/// whole-graph solve; the final solve spreads the corrections over the path in between.
struct RevisitConfig {
  bool enabled = true;
  double search_radius = 10.0;  ///< m, the old keyframe nearest to the newest one, within this
  double min_path_gap = 50.0;   ///< m walked since it: an earlier pass, not the stretch just mapped
  /// Pairwise consistency: a registration becomes a factor only when the one of a keyframe at most
  /// max_keyframe_gap before agrees with it (their relative pose against the odometry's, m and rad).
  double consistency_trans = 0.1;
  double consistency_rot = 0.02;
  int max_keyframe_gap = 3;
  /// m: once under way (a registration at most max_keyframe_gap before became a factor and corrected its
  /// estimate by no more than this), a registration is one fine pass from the estimate and may correct it by
  /// at most this much.
  double tracking_gate = 0.3;
  /// Keyframes: while under way, every this many registrations take the full search and tests again, so that a
  /// tracked registration that slid into a false alignment (each step within the gate and consistent with the
  /// one before) cannot pull the estimate along with it for the rest of the pass. 1 = always the full search.
  int reverify_every = 4;
  /// Factor sigmas [rot rad x3; trans m x3] and the Huber kernel scale on the whitened residual (Huber, not
  /// Cauchy: the first revisits of a drifted run are many sigmas off and must still pull).
  Vector6d sigmas = (Vector6d() << 0.01, 0.01, 0.01, 0.05, 0.05, 0.05).finished();
  double robust_scale = 3.0;
};

/// One keyframe as loop closure sees it.
struct LoopKeyframe {
  double t;
  Pose3 T_world_base;    ///< current estimate
  double path_length;    ///< m travelled from the start to this keyframe
  const FeatureCloud* features;  ///< lidar frame; null once retired (keyframe_retirement.hpp)
};

/// A registration of keyframe `keyframe` to the old keyframe `old`: the relative pose between them.
struct RegisteredKeyframe {
  int keyframe = -1, old = -1;
  Pose3 T_old_keyframe;
};
/// Whether two registrations agree: the old map moves the keyframe the way the odometry does between them
/// (both read from the keyframes' current estimates, so a solve in between changes neither), within trans (m)
/// and rot (rad). Two right registrations do, whichever old keyframes they were registered to; a false one is
/// off by what made it false.
bool registrationsAgree(const RegisteredKeyframe& a, const RegisteredKeyframe& b,
                        const std::vector<LoopKeyframe>& keyframes, double trans, double rot);

/// What one attempt found (for the summary and for tests).
struct LoopAttempt {
  int candidate = -1;     ///< the old keyframe, -1 when none was in range
  bool registered = false;
  double rmse = 0;
  double correction = 0;  ///< m, how far registration moved the newest keyframe
  double gate = 0;        ///< m, the largest correction allowed
  bool ambiguous = false; ///< another alignment fits about as well
  int inliers = 0;              ///< features within inlier_distance at the registered pose (ambiguity test)
  int alternative_inliers = 0;  ///< of the strongest rival alignment (0 when none converged elsewhere)
  int support = 0;              ///< features the registered alignment explains and that rival does not
  int alternative_support = 0;  ///< features the rival explains and the registered alignment does not
  bool accepted = false;
  Pose3 T_candidate_newest;  ///< the relative pose the factor will hold (when accepted)
};

/// The first test an attempt failed, in the order they run (the closers' own consistency test comes after).
enum class LoopTest { kNone, kRegistration, kFitness, kGate, kAmbiguity };
LoopTest failedTest(const LoopAttempt& a, double max_rmse);
/// The outcome loops.csv and revisits.csv write for it: unregistered, fitness, gate, ambiguous ("" for kNone).
const char* outcomeOf(LoopTest failed);

/// One loop-closure attempt as the run's loops.csv lists it.
struct LoopRecord {
  double t_candidate = 0, t_newest = 0;  ///< keyframe stamps (s)
  int newest = -1;                       ///< keyframe index (the candidate's is attempt.candidate)
  /// accepted, unregistered (registration did not converge), fitness, gate, ambiguous, inconsistent (the
  /// refusing test) or pending (passed every test, waiting for a registration to agree with)
  const char* outcome = "";
  LoopAttempt attempt;
};

class LoopDetector {
 public:
  LoopDetector(const LoopClosureConfig& config, const MatcherConfig& matcher, const Pose3& T_base_lidar,
               double edge_leaf, double surf_leaf);

  /// Tries to close a loop from the newest keyframe (the last element) to an older one.
  LoopAttempt tryClose(const std::vector<LoopKeyframe>& keyframes) const;

  /// Nearest keyframe within the radius and older than the time gap, or -1.
  int findCandidate(const std::vector<LoopKeyframe>& keyframes) const;
  /// Registers the newest keyframe against the candidate's submap and applies the fitness and gate tests.
  LoopAttempt verify(const std::vector<LoopKeyframe>& keyframes, int candidate) const;
  /// The same registration where the estimate is known to be close (a revisit under way): fine pass only from
  /// the estimate, fitness and a fixed `gate` (m), no ambiguity test.
  LoopAttempt track(const std::vector<LoopKeyframe>& keyframes, int candidate, double gate) const;

  const LoopClosureConfig& config() const { return config_; }

 private:
  /// Coarse then fine registration of the newest keyframe's features from a start pose (T_world_lidar).
  MatchResult registerFrom(const FeatureCloud& features, const LocalMap& map, const Pose3& start) const;
  /// The fine pass alone (the usual neighbour search; the map's points, not its surfels).
  MatchResult fineRegistration(const FeatureCloud& features, const LocalMap& map, const Pose3& start) const;
  /// Where the ambiguity test starts its rival registrations, as shifts from the registered pose (world frame).
  std::vector<Eigen::Vector3d> rivalStarts(const Pose3& T_world_base, double gate) const;
  /// Each feature's match within inlier_distance at a pose (matchFeatures).
  std::vector<FeatureMatch> matches(const FeatureCloud& features, const LocalMap& map, const Pose3& T_world_lidar) const;
  /// Alignment A's support against B: features that match at A, not at B, and that B moves more than
  /// 3 inlier_distance off the line or plane they match at A.
  int support(const FeatureCloud& features, const std::vector<FeatureMatch>& at_a,
              const std::vector<FeatureMatch>& at_b, const Pose3& T_a, const Pose3& T_b) const;
  /// The fitness, gate and ambiguity tests of registration `m` against the candidate's `map`; `earlier` are
  /// alignments tried before it, tested as more rivals, and `dominant` receives a rival that makes `m`
  /// ambiguous while it would itself pass against `m` (it explains twice as much or more).
  LoopAttempt checkAlignment(const std::vector<LoopKeyframe>& keyframes, int candidate, const LocalMap& map,
                             const MatchResult& m, double gate, const std::vector<MatchResult>& earlier,
                             std::optional<MatchResult>* dominant) const;
  /// What registration `m` of the newest keyframe says (fit, correction, relative pose), before the tests.
  LoopAttempt measure(const std::vector<LoopKeyframe>& keyframes, int candidate, const MatchResult& m,
                      double gate) const;
  /// The candidate's neighbours in time from the old visit, placed by their current estimates.
  LocalMap candidateSubmap(const std::vector<LoopKeyframe>& keyframes, int candidate) const;

  LoopClosureConfig config_;
  MatcherConfig matcher_;
  Pose3 T_base_lidar_;
  double edge_leaf_, surf_leaf_;
};

}  // namespace legslam
