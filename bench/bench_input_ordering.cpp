// Micro benchmark of the input ordering (io/input_ordering.hpp) every message passes on its way to the
// estimator: one second of a quadruped's inputs (IMU 400 Hz, joint states and contacts 500 Hz, leg odometry
// 200 Hz, 10 scans) pushed as a bag holds them and popped in stamp order. Scans carry no points here: the
// figure is the ordering's own cost per message, to set against the ~3 ms a scan costs the estimator.
#include <benchmark/benchmark.h>

#include "legslam/io/input_ordering.hpp"

namespace legslam::io {
namespace {

void BM_InputOrdering(benchmark::State& state) {
  size_t messages = 0;
  for (auto _ : state) {
    InputOrdering o(waitedKinds(true, true, true), 2.0);
    size_t popped = 0;
    for (int ms = 0; ms < 1000; ++ms) {  // the bag's order: by the millisecond each message was recorded
      const double t = 1e-3 * ms;
      if (ms % 5 == 2) { ImuSample s; s.t = t; o.push(s); }
      if (ms % 2 == 0) { JointState j; j.t = t; o.pushFootContacts(j); o.pushJointState(j); }
      if (ms % 5 == 0) { LegOdometry l; l.t = t; o.push(l); }
      if (ms % 100 == 99) {  // published after its sweep
        Scan s;
        s.stamp = t - 0.099;
        o.push(std::move(s));
      }
      while (auto item = o.pop()) ++popped;
    }
    o.finish();
    while (auto item = o.pop()) ++popped;
    benchmark::DoNotOptimize(popped);
    messages += popped;
  }
  state.SetItemsProcessed(static_cast<int64_t>(messages));
}
BENCHMARK(BM_InputOrdering)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace legslam::io
