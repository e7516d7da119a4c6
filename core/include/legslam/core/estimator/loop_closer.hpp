#pragma once
// When and whether a loop closes: the estimator asks at every keyframe; at most one attempt per
// attempt_interval and one accepted loop per min_interval; the LoopDetector's tests decide, a registration
// that passes them must agree with the one before it (pairwise consistency), and an accepted loop becomes a
// robust relative pose factor between the two keyframes. Every outcome is counted.
#include <optional>
#include <vector>

#include "legslam/core/backend/smoother.hpp"
#include "legslam/core/estimator/estimator.hpp"

namespace legslam {

class LoopCloser {
 public:
  explicit LoopCloser(const EstimatorConfig& c)
      : config_(c.loop), detector_(c.loop, c.matcher, c.extrinsics.base_lidar, c.map.edge_leaf, c.map.surf_leaf) {}

  /// Whether an attempt is due at keyframe time t (loop closure on, intervals passed).
  bool due(double t) const {
    return config_.enabled && t - last_loop_t_ >= config_.min_interval &&
           t - last_attempt_t_ >= config_.attempt_interval;
  }
  /// Tries to close a loop from the newest keyframe (the last element, index in the smoother = its position);
  /// true when a loop factor was added.
  bool tryClose(Smoother& smoother, const std::vector<LoopKeyframe>& keyframes, EstimatorDiagnostics& diag);
  /// The last accepted loop (candidate, T_candidate_newest).
  const LoopAttempt& lastAccepted() const { return last_; }
  /// Every attempt with a candidate, in order, accepted or not.
  const std::vector<LoopRecord>& attempts() const { return attempts_; }

 private:
  LoopClosureConfig config_;
  LoopDetector detector_;
  double last_loop_t_ = -1e300, last_attempt_t_ = -1e300;
  LoopAttempt last_;
  std::vector<LoopRecord> attempts_;
  /// The last registration that passed fitness and gate (ambiguous or not), for pairwise consistency.
  std::optional<RegisteredKeyframe> last_registration_;
};

}  // namespace legslam
