#pragma once
// Revisits (RevisitConfig in loop_closure.hpp): where the robot walks over ground it mapped on an earlier pass,
// the newest keyframe is registered against that pass's keyframes at every keyframe, and each registration
// that passes loop closure's tests and agrees with the previous one (pairwise consistency against the
// odometry) becomes a robust relative pose factor to the old keyframe. The fixed-lag window holds the old
// keyframe where it is, so the old map pulls the pose back over a few keyframes without a whole-graph solve.
#include <optional>
#include <vector>

#include "legslam/core/backend/smoother.hpp"
#include "legslam/core/estimator/estimator.hpp"

namespace legslam {

/// A revisit factor: the old keyframe, the newest, and the registered relative pose between them.
struct Revisit {
  int from = -1, to = -1;
  Pose3 T_from_to;
};

class RevisitCloser {
 public:
  explicit RevisitCloser(const EstimatorConfig& c);

  /// Registers the newest keyframe (the last element) against the old visit near it; adds the factors that
  /// became consistent (this one and possibly the previous, still pending one) and returns them.
  std::vector<Revisit> tryAt(Smoother& smoother, const std::vector<LoopKeyframe>& keyframes,
                             EstimatorDiagnostics& diag);
  /// Whether keyframe k got revisit factors (the window was pulled towards the old map when it was solved).
  bool pulled(int k) const { return last_ && last_->committed && last_->revisit.to == k; }
  /// Every registration tried, as the run's revisits.csv lists them. Outcomes: factor, unregistered,
  /// fitness, gate, ambiguous (loop closure's tests), inconsistent (disagrees with the registration before
  /// it), pending (no recent registration to compare with; a factor once the next one agrees).
  const std::vector<LoopRecord>& attempts() const { return attempts_; }

 private:
  /// A registration that passed the tests, waiting for a consistent neighbour or already a factor.
  struct Registration {
    Revisit revisit;  ///< `to` is the registered keyframe
    double correction = 0;  ///< m, how far that is from the estimate
    bool committed = false;
    int tracked = 0;  ///< registrations tracked (one fine pass) since the last full search, this one included
    size_t record = 0;  ///< its entry in attempts_
  };

  RevisitConfig config_;
  LoopDetector detector_;
  std::optional<Registration> last_;
  std::vector<LoopRecord> attempts_;
};

}  // namespace legslam
