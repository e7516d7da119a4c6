// Reading a recording end to end (open, decompress, decode every message of the config's topics into
// measurements, no estimator): the same 20 s simulated bag as ROS 1 bag (uncompressed, lz4) and as ROS 2
// recordings written by scripts/ros2-fixtures (MCAP with uncompressed, lz4 and zstd chunks; SQLite) and by
// `legslam sim --format mcap` (zstd). Bytes/s is the file size over the time; items/s the messages delivered. Made once per process in a temporary folder (needs the
// fixture writer's npm packages: scripts/setup); compare the formats' ratios within one run.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "legslam/io/bag_reader.hpp"
#include "legslam/io/config_loader.hpp"

namespace legslam::io {
namespace {

namespace fs = std::filesystem;

const fs::path& recordings() {
  static const fs::path& dir = *new fs::path([] {  // never destroyed: the atexit clean-up below uses it
    const fs::path d = fs::temp_directory_path() / ("legslam_bench_read_" + std::to_string(::getpid()));
    fs::create_directories(d);
    const std::string writer = std::string("node ") + LEGSLAM_SOURCE_DIR + "/scripts/ros2-fixtures/write.mjs " +
                               (d / "sim" / "data.bag").string() + " ";
    const std::string cmds[] = {
        std::string(LEGSLAM_BINARY) + " sim --world factory --seed 1 --duration-s 20 --out " + (d / "sim").string(),
        std::string(LEGSLAM_BINARY) + " sim --world factory --seed 1 --duration-s 20 --lz4 --out " +
            (d / "sim_lz4").string(),
        writer + (d / "none.mcap").string() + " --compression none",
        writer + (d / "lz4.mcap").string() + " --compression lz4",
        writer + (d / "zstd.mcap").string() + " --compression zstd",
        writer + (d / "db3").string() + " --format rosbag2-sqlite",
        std::string(LEGSLAM_BINARY) + " sim --world factory --seed 1 --duration-s 20 --format mcap --lz4 --out " +
            (d / "sim_mcap").string()};
    for (const std::string& c : cmds)
      if (std::system((c + " > /dev/null 2>&1").c_str()) != 0) std::fprintf(stderr, "bench_read: failed: %s\n", c.c_str());
    return d;
  }());
  static const bool cleanup = std::atexit([] { fs::remove_all(recordings()); }) == 0;
  (void)cleanup;
  return dir;
}

uint64_t sizeOf(const fs::path& p) {
  if (!fs::is_directory(p)) return fs::file_size(p);
  uint64_t n = 0;
  for (const auto& e : fs::directory_iterator(p)) n += e.is_regular_file() ? e.file_size() : 0;
  return n;
}

void BM_ReadRecording(benchmark::State& state, const std::string& name) {
  const fs::path path = recordings() / name;
  if (!fs::exists(path)) {
    state.SkipWithError(("no " + path.string() + " (scripts/setup installs the fixture writer)").c_str());
    return;
  }
  const RunConfig config = loadConfig((recordings() / "sim" / "config.yaml").string());
  size_t messages = 0;
  MeasurementSink sink;
  sink.on_scan = [&](Scan&& s) { benchmark::DoNotOptimize(s.points.data()); };
  for (auto _ : state) {
    const BagReadStats s = readBag(path.string(), config.topics, sink);
    messages = s.scans + s.imu + s.leg_odometry + s.joint_states + s.foot_contacts;
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * sizeOf(path)));
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * messages));
}
BENCHMARK_CAPTURE(BM_ReadRecording, ros1_bag, std::string("sim/data.bag"))->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_ReadRecording, ros1_bag_lz4, std::string("sim_lz4/data.bag"))->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_ReadRecording, mcap_uncompressed, std::string("none.mcap"))->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_ReadRecording, mcap_lz4, std::string("lz4.mcap"))->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_ReadRecording, mcap_zstd, std::string("zstd.mcap"))->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_ReadRecording, legslam_mcap_zstd, std::string("sim_mcap/data.mcap"))->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_ReadRecording, rosbag2_sqlite, std::string("db3"))->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace legslam::io
