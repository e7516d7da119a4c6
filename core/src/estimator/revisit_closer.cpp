#include "legslam/core/estimator/revisit_closer.hpp"

#include "legslam/core/timing.hpp"

namespace legslam {

namespace {
/// Loop closure's tests and registration, on the revisit's candidates: the nearest old keyframe an earlier
/// pass left, however recent in time.
LoopClosureConfig revisitSearch(const EstimatorConfig& c) {
  LoopClosureConfig l = c.loop;
  l.search_radius = c.revisit.search_radius;
  l.min_path_gap = c.revisit.min_path_gap;
  l.min_time_gap = 0.0;
  return l;
}
}  // namespace

RevisitCloser::RevisitCloser(const EstimatorConfig& c)
    : config_(c.revisit),
      detector_(revisitSearch(c), c.matcher, c.extrinsics.base_lidar, c.map.edge_leaf, c.map.surf_leaf) {}

std::vector<Revisit> RevisitCloser::tryAt(Smoother& smoother, const std::vector<LoopKeyframe>& keyframes,
                                          EstimatorDiagnostics& diag) {
  if (!config_.enabled) return {};
  const int k = static_cast<int>(keyframes.size()) - 1;
  const int c = detector_.findCandidate(keyframes);
  if (c < 0) return {};
  ++diag.revisit_candidates;
  const auto t0 = Clock::now();
  // Under way (a recent registration became a factor and had little to correct) the estimate is near the old
  // map: one fine registration from it and a tight gate. Otherwise (the first revisits of a drifted run, which
  // the window pulls in over a few keyframes), and every reverify_every registrations under way (one fine pass
  // trusts the estimate it starts from, which its own factors moved), loop closure's search and tests,
  // ambiguity included.
  const bool recent = last_ && k - last_->revisit.to <= config_.max_keyframe_gap;  // a neighbour to check against
  const bool under_way = recent && last_->committed && last_->correction <= config_.tracking_gate &&
                         last_->tracked + 1 < config_.reverify_every;
  const LoopAttempt a = under_way ? detector_.track(keyframes, c, config_.tracking_gate) : detector_.verify(keyframes, c);
  diag.revisit_ms += msSince(t0);
  attempts_.push_back(LoopRecord{keyframes[c].t, keyframes[k].t, k, "pending", a});
  const LoopTest failed = failedTest(a, detector_.config().max_rmse);
  if (failed != LoopTest::kNone) {
    if (failed != LoopTest::kRegistration) {
      ++diag.revisit_registered;
      ++diag.revisit_rejected;
    }
    attempts_.back().outcome = outcomeOf(failed);
    return {};
  }
  ++diag.revisit_registered;
  Registration now{{c, k, a.T_candidate_newest}, a.correction, false, under_way ? last_->tracked + 1 : 0,
                   attempts_.size() - 1};
  std::vector<Revisit> added;
  if (recent) {
    const auto registration = [](const Revisit& r) { return RegisteredKeyframe{r.to, r.from, r.T_from_to}; };
    if (registrationsAgree(registration(last_->revisit), registration(now.revisit), keyframes,
                           config_.consistency_trans, config_.consistency_rot)) {
      if (!last_->committed) added.push_back(last_->revisit);
      added.push_back(now.revisit);
      now.committed = true;
      attempts_[last_->record].outcome = attempts_[now.record].outcome = "factor";
    } else {
      ++diag.revisit_inconsistent;
      attempts_.back().outcome = "inconsistent";
    }
  }
  for (const Revisit& r : added) smoother.addRevisit(r.from, r.to, r.T_from_to, config_.sigmas, config_.robust_scale);
  diag.revisit_factors += added.size();
  last_ = now;
  return added;
}

}  // namespace legslam
