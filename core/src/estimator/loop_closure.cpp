#include "legslam/core/estimator/loop_closure.hpp"

#include <algorithm>
#include <limits>
#include <optional>

#include "legslam/core/lidar/local_map.hpp"
#include "legslam/core/lidar/voxel_grid.hpp"

namespace legslam {

namespace {
int matchedCount(const std::vector<FeatureMatch>& m) {
  return static_cast<int>(std::count_if(m.begin(), m.end(), [](const FeatureMatch& f) { return f.matched; }));
}
}  // namespace

bool registrationsAgree(const RegisteredKeyframe& a, const RegisteredKeyframe& b,
                        const std::vector<LoopKeyframe>& keyframes, double trans, double rot) {
  const auto at = [&](int i) { return keyframes[static_cast<size_t>(i)].T_world_base; };
  const Pose3 odometry = at(a.keyframe).inverse() * at(b.keyframe);
  const Pose3 registered = (at(a.old) * a.T_old_keyframe).inverse() * (at(b.old) * b.T_old_keyframe);
  const Pose3 e = odometry.inverse() * registered;
  return e.t.norm() <= trans && so3::log(e.q).norm() <= rot;
}

LoopDetector::LoopDetector(const LoopClosureConfig& config, const MatcherConfig& matcher, const Pose3& T_base_lidar,
                           double edge_leaf, double surf_leaf)
    : config_(config), matcher_(matcher), T_base_lidar_(T_base_lidar), edge_leaf_(edge_leaf), surf_leaf_(surf_leaf) {}

int LoopDetector::findCandidate(const std::vector<LoopKeyframe>& keyframes) const {
  if (keyframes.size() < 2) return -1;
  const LoopKeyframe& now = keyframes.back();
  int best = -1;
  double best_d = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i + 1 < keyframes.size(); ++i) {
    if (now.t - keyframes[i].t < config_.min_time_gap) break;  // keyframes are in time order
    if (now.path_length - keyframes[i].path_length < config_.min_path_gap) break;
    if (!keyframes[i].features) continue;  // retired: a newer pass of that place holds its clouds
    const double d = (keyframes[i].T_world_base.t - now.T_world_base.t).norm();
    if (d <= config_.search_radius && d < best_d) {
      best_d = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

LocalMap LoopDetector::candidateSubmap(const std::vector<LoopKeyframe>& keyframes, int candidate) const {
  // The candidate's neighbours in time, placed by their current estimates.
  const LoopKeyframe& now = keyframes.back();
  const int n = static_cast<int>(keyframes.size()) - 1;
  const int lo = std::max(0, candidate - config_.submap_keyframes);
  const int hi = std::min(n - 1, candidate + config_.submap_keyframes);
  std::vector<Eigen::Vector3f> edges, planes;
  for (int i = lo; i <= hi; ++i) {
    const LoopKeyframe& kf = keyframes[static_cast<size_t>(i)];
    // Only the old visit.
    if (now.t - kf.t < config_.min_time_gap || now.path_length - kf.path_length < config_.min_path_gap) continue;
    if (!kf.features) continue;
    const Pose3 T = kf.T_world_base * T_base_lidar_;
    const Eigen::Matrix3f R = T.R().cast<float>();
    const Eigen::Vector3f t = T.t.cast<float>();
    for (const auto& p : kf.features->edges) edges.push_back(R * p + t);
    for (const auto& p : kf.features->planes) planes.push_back(R * p + t);
  }
  LocalMap map;
  map.build(voxelDownsample(edges, edge_leaf_), voxelDownsample(planes, surf_leaf_));
  return map;
}

LoopAttempt LoopDetector::measure(const std::vector<LoopKeyframe>& keyframes, int candidate, const MatchResult& m,
                                  double gate) const {
  LoopAttempt a;
  a.candidate = candidate;
  a.gate = gate;
  if (!m.ok || m.degenerate) return a;
  const LoopKeyframe& now = keyframes.back();
  a.registered = true;
  a.rmse = m.rmse;
  const Pose3 corrected = m.pose * T_base_lidar_.inverse();
  a.correction = (corrected.t - now.T_world_base.t).norm();
  a.T_candidate_newest = keyframes[static_cast<size_t>(candidate)].T_world_base.inverse() * corrected;
  return a;
}

LoopTest failedTest(const LoopAttempt& a, double max_rmse) {
  if (!a.registered) return LoopTest::kRegistration;
  if (!(a.rmse <= max_rmse)) return LoopTest::kFitness;  // a NaN fit fails too
  if (a.correction > a.gate) return LoopTest::kGate;
  return a.ambiguous ? LoopTest::kAmbiguity : LoopTest::kNone;
}

const char* outcomeOf(LoopTest failed) {
  switch (failed) {
    case LoopTest::kNone: return "";
    case LoopTest::kRegistration: return "unregistered";
    case LoopTest::kFitness: return "fitness";
    case LoopTest::kGate: return "gate";
    case LoopTest::kAmbiguity: return "ambiguous";
  }
  return "";
}

LoopAttempt LoopDetector::track(const std::vector<LoopKeyframe>& keyframes, int candidate, double gate) const {
  const MatchResult m = fineRegistration(*keyframes.back().features, candidateSubmap(keyframes, candidate),
                                         keyframes.back().T_world_base * T_base_lidar_);
  LoopAttempt a = measure(keyframes, candidate, m, gate);
  a.accepted = a.registered && a.rmse <= config_.max_rmse && a.correction <= a.gate;
  return a;
}

LoopAttempt LoopDetector::verify(const std::vector<LoopKeyframe>& keyframes, int candidate) const {
  const LoopKeyframe& now = keyframes.back();
  const LocalMap map = candidateSubmap(keyframes, candidate);
  const MatchResult m = registerFrom(*now.features, map, now.T_world_base * T_base_lidar_);
  const double gate = std::max(config_.gate_min, config_.gate_fraction * (now.path_length - keyframes[candidate].path_length));
  std::optional<MatchResult> dominant;
  const LoopAttempt a = checkAlignment(keyframes, candidate, map, m, gate, {}, &dominant);
  // The registration from the estimate fell into a weaker alignment (metres of drift land it on a wrong local
  // fit): the rival that explains far more is checked in its place, with every alignment tried before among
  // its rivals, so that a scene that repeats still refuses them all. After more drift than the coarse pass
  // reaches, that rival can be one more step on the way (a 1 km city block, 9 m off at its end: 4.5 m, then
  // 5.2 m, then the alignment that explains ten times as much), hence up to kDominantSteps of them.
  constexpr int kDominantSteps = 3;
  std::vector<MatchResult> tried{m};
  for (int step = 0; dominant && step < kDominantSteps; ++step) {
    const MatchResult next = *dominant;
    dominant.reset();
    const LoopAttempt b = checkAlignment(keyframes, candidate, map, next, gate, tried, &dominant);
    if (b.accepted) return b;
    tried.push_back(next);
  }
  return a;
}

LoopAttempt LoopDetector::checkAlignment(const std::vector<LoopKeyframe>& keyframes, int candidate, const LocalMap& map,
                                         const MatchResult& m, double gate,
                                         const std::vector<MatchResult>& earlier,
                                         std::optional<MatchResult>* dominant) const {
  const LoopKeyframe& now = keyframes.back();
  LoopAttempt a = measure(keyframes, candidate, m, gate);
  if (!a.registered || a.rmse > config_.max_rmse || a.correction > a.gate) return a;
  if (config_.ambiguity_shift > 0) {
    // Alignments are compared by their support, the features only one of them explains, and only by
    // features the other alignment moves off the surface or line they lie on: the ground and the facades along
    // a street fit every alignment shifted along it, and whether such a feature finds map neighbours depends on
    // how sparsely the old scans sampled it, not on the alignment. Lamp posts, cars and alleys decide.
    const std::vector<FeatureMatch> best = matches(*now.features, map, m.pose);
    a.inliers = matchedCount(best);
    const double s = config_.ambiguity_shift;
    bool rival_seen = false;
    // An alignment passes against a rival when it explains enough that the rival does not, and the rival
    // explains less than ambiguity_ratio of that: one bar, for the registered alignment and for a dominant rival.
    const auto passes = [&](int only_this, int only_rival) {
      return only_this >= config_.ambiguity_min_support && only_rival < config_.ambiguity_ratio * only_this;
    };
    // Whether the alternative alignment `alt` makes this one ambiguous (and, if it would itself pass against
    // this one and was not tried before, keeps it as the dominant rival).
    const auto rivals = [&](const MatchResult& alt, bool tried_before) {
      if (!alt.ok || alt.degenerate || (alt.pose.t - m.pose.t).norm() < 0.5 * s) return false;
      // An alternative the odometry's drift could not explain is no rival.
      const double alt_correction = ((alt.pose * T_base_lidar_.inverse()).t - now.T_world_base.t).norm();
      if (alt_correction > a.gate) return false;
      const std::vector<FeatureMatch> other = matches(*now.features, map, alt.pose);
      const int only_best = support(*now.features, best, other, m.pose, alt.pose);
      const int only_other = support(*now.features, other, best, alt.pose, m.pose);
      if (!rival_seen || only_other - only_best > a.alternative_support - a.support) {  // the strongest, for loops.csv
        rival_seen = true;
        a.alternative_inliers = matchedCount(other);
        a.support = only_best;
        a.alternative_support = only_other;
      }
      if (passes(only_best, only_other)) return false;
      if (dominant && !tried_before && passes(only_other, only_best)) *dominant = alt;
      return true;
    };
    for (const MatchResult& e : earlier) {
      if (rivals(e, true)) {
        a.ambiguous = true;
        return a;
      }
    }
    for (const Eigen::Vector3d& shift : rivalStarts(now.T_world_base, a.gate)) {
      Pose3 start = m.pose;
      start.t += shift;
      if (rivals(registerFrom(*now.features, map, start), false)) {
        a.ambiguous = true;
        return a;
      }
    }
  }
  a.accepted = true;
  return a;
}

std::vector<Eigen::Vector3d> LoopDetector::rivalStarts(const Pose3& T_world_base, double gate) const {
  // Streets run along the way the robot walks: a repetitive street's rivals lie ahead and behind, one period
  // or several, up to what the drift gate allows (and ambiguity_reach); across it, one shift each way.
  const Eigen::Vector3d heading = T_world_base.R().col(0);
  const Eigen::Vector3d along = Eigen::Vector3d(heading.x(), heading.y(), 0).normalized();
  const Eigen::Vector3d across(-along.y(), along.x(), 0);
  const double s = config_.ambiguity_shift;
  std::vector<Eigen::Vector3d> starts;
  for (double d = s; d <= std::max(s, std::min(gate, config_.ambiguity_reach)) + 1e-9; d += s) {
    starts.push_back(d * along);
    starts.push_back(-d * along);
  }
  starts.push_back(s * across);
  starts.push_back(-s * across);
  return starts;
}

std::vector<FeatureMatch> LoopDetector::matches(const FeatureCloud& features, const LocalMap& map,
                                                const Pose3& T_world_lidar) const {
  MatcherConfig c = matcher_;
  c.max_residual = config_.inlier_distance;
  return matchFeatures(features, map, T_world_lidar, c);
}

int LoopDetector::support(const FeatureCloud& features, const std::vector<FeatureMatch>& at_a,
                          const std::vector<FeatureMatch>& at_b, const Pose3& T_a, const Pose3& T_b) const {
  const double off = 3.0 * config_.inlier_distance;  // moved this far off its line or plane by B
  const Eigen::Matrix3d R_ab = T_b.R() - T_a.R();
  const Eigen::Vector3d t_ab = T_b.t - T_a.t;
  const size_t ne = features.edges.size();
  int n = 0;
  for (size_t i = 0; i < at_a.size(); ++i) {
    if (!at_a[i].matched || at_b[i].matched) continue;
    const Eigen::Vector3d p = (i < ne ? features.edges[i] : features.planes[i - ne]).cast<double>();
    const Eigen::Vector3d moved = R_ab * p + t_ab;  // where B puts the feature, less where A does
    const Eigen::Vector3d d = at_a[i].direction.cast<double>();
    const double away = i < ne ? (moved - d * d.dot(moved)).norm() : std::abs(d.dot(moved));
    // Mostly across the feature's line or plane, not along it: a plane fitted to a few sparse neighbours has a
    // normal a few degrees off, which a shift of metres along the ground or a facade would turn into "away".
    n += away > std::max(off, 0.5 * moved.norm());
  }
  return n;
}

MatchResult LoopDetector::registerFrom(const FeatureCloud& features, const LocalMap& map, const Pose3& start) const {
  // Coarse pass with a wide neighbour search (the drift can be metres), then the usual fine pass.
  MatcherConfig coarse = matcher_;
  coarse.use_map_surfels = false;
  coarse.max_neighbor_dist = config_.coarse_search;
  coarse.max_residual = config_.coarse_search;
  coarse.robust_scale = std::max(matcher_.robust_scale, 0.3 * config_.coarse_search);
  const MatchResult m1 = ScanMatcher(coarse).match(features, map, start);
  if (!m1.ok) return m1;
  return fineRegistration(features, map, m1.pose);
}

MatchResult LoopDetector::fineRegistration(const FeatureCloud& features, const LocalMap& map, const Pose3& start) const {
  MatcherConfig fine = matcher_;
  fine.use_map_surfels = false;
  return ScanMatcher(fine).match(features, map, start);
}

LoopAttempt LoopDetector::tryClose(const std::vector<LoopKeyframe>& keyframes) const {
  const int c = findCandidate(keyframes);
  if (c < 0) return {};
  return verify(keyframes, c);
}

}  // namespace legslam
