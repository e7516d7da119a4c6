#include "legslam/core/estimator/loop_closer.hpp"

#include "legslam/core/timing.hpp"

namespace legslam {

bool LoopCloser::tryClose(Smoother& smoother, const std::vector<LoopKeyframe>& keyframes, EstimatorDiagnostics& diag) {
  const int k = static_cast<int>(keyframes.size()) - 1;
  const int c = detector_.findCandidate(keyframes);
  if (c < 0) return false;
  ++diag.loop_candidates;
  last_attempt_t_ = keyframes[k].t;
  const auto t0 = Clock::now();
  const LoopAttempt a = detector_.verify(keyframes, c);
  diag.loop_ms += msSince(t0);
  LoopRecord& r = attempts_.emplace_back(LoopRecord{keyframes[c].t, keyframes[k].t, k, "", a});
  const LoopTest failed = failedTest(a, config_.max_rmse);
  if (failed == LoopTest::kRegistration) {
    r.outcome = outcomeOf(failed);
    return false;
  }
  ++diag.loop_registered;
  if (failed == LoopTest::kFitness || failed == LoopTest::kGate) {
    ++(failed == LoopTest::kFitness ? diag.loop_rejected_fitness : diag.loop_rejected_gate);
    r.outcome = outcomeOf(failed);
    return false;
  }
  // Compared with the registration before it, ambiguous or not, then remembered for the next one.
  const RegisteredKeyframe now{k, c, a.T_candidate_newest};
  const bool previous = last_registration_ &&
                        keyframes[k].t - keyframes[last_registration_->keyframe].t <= config_.consistency_window;
  const bool agrees = previous && registrationsAgree(*last_registration_, now, keyframes, config_.consistency_trans,
                                                     config_.consistency_rot);
  last_registration_ = now;
  if (failed == LoopTest::kAmbiguity) {
    ++diag.loop_rejected_ambiguous;
    r.outcome = outcomeOf(failed);
    return false;
  }
  if (config_.consistency_window > 0 && !agrees) {
    ++(previous ? diag.loop_rejected_inconsistent : diag.loop_pending);
    r.outcome = previous ? "inconsistent" : "pending";
    return false;
  }
  r.outcome = "accepted";
  smoother.addLoopClosure(c, k, a.T_candidate_newest, config_.sigmas, config_.robust_scale);
  ++diag.loop_closures;
  last_loop_t_ = keyframes[k].t;
  last_ = a;
  return true;
}

}  // namespace legslam
