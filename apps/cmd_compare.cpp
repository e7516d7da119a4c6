// `legslam compare BAG --config FILE --out DIR [--gt FILE]`: the three fusion designs on one bag, as the
// paper's table (dataset, method, dz, dxy) plus ATE, maximum elevation error and divergence.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "commands.hpp"
#include "legslam/core/error.hpp"
#include "run_pipeline.hpp"

namespace legslam::apps {

namespace {
std::string cell(const nlohmann::json& summary, const char* key) {
  if (summary["diverged"].get<bool>()) return "diverged";
  const auto& m = summary.contains("metrics") ? summary["metrics"] : nlohmann::json::object();
  if (!m.contains(key) || m[key].is_null()) return "-";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3f", m[key].get<double>());
  return buf;
}
}  // namespace

nlohmann::json compareModes(const CompareOptions& o, std::string* markdown) {
  namespace fs = std::filesystem;
  const std::vector<std::string> modes = o.modes.empty() ? std::vector<std::string>{"off", "serial", "parallel"} : o.modes;
  std::string dataset = o.name;
  if (dataset.empty()) {
    const fs::path bag(o.bag);
    dataset = bag.stem() == "data" ? bag.parent_path().filename().string() : bag.stem().string();
  }
  nlohmann::json rows = nlohmann::json::array();
  std::ostringstream md;
  md << "| dataset | method | dz (m) | dxy (m) | ATE (m) | max abs dz (m) | diverged |\n"
     << "|---|---|---|---|---|---|---|\n";
  for (const std::string& mode : modes) {
    RunRequest req;
    req.bag = o.bag;
    req.config = loadRunConfig(o.config, mode, o.coupling_frame, o.overrides, o.loop_closure);
    // Revisits pull a loop's end back onto its start, as a loop closure does: the paper's comparison has
    // neither, so that the drift the kinematic lane removes shows.
    if (!o.revisits) req.config.estimator.revisit.enabled = false;
    req.out_dir = (fs::path(o.out) / mode).string();
    req.ground_truth_file = o.ground_truth;
    req.quiet = o.quiet;
    req.write_map = !o.no_map;
    req.threads = o.threads;
    req.label = dataset + " " + mode;
    nlohmann::json s;
    try {
      s = runPipeline(req);
    } catch (const Error& e) {
      // A mode that fails on bad data is reported as diverged; the others still run.
      std::ifstream in(fs::path(req.out_dir) / "summary.json");
      if (!(in >> s)) throw;
      s["diverged"] = true;
    }
    const std::string label = mode == "off" ? "baseline (off)" : mode;
    md << "| " << dataset << " | " << label << " | " << cell(s, "dz") << " | " << cell(s, "dxy") << " | "
       << cell(s, "ate_rmse") << " | " << cell(s, "max_abs_dz") << " | " << (s["diverged"].get<bool>() ? "yes" : "no")
       << " |\n";
    nlohmann::json row = {{"dataset", dataset}, {"method", mode}, {"diverged", s["diverged"]},
                          {"completed", s["completed"]}, {"timing", s["timing"]}};
    row["metrics"] = s.contains("metrics") ? s["metrics"] : nlohmann::json(nullptr);
    rows.push_back(row);
    if (interrupted()) break;
  }
  if (markdown) *markdown = md.str();
  return {{"dataset", dataset}, {"rows", rows}};
}

int runCompare(const CompareOptions& o) {
  installInterruptHandler();
  std::string md;
  const nlohmann::json table = compareModes(o, &md);
  namespace fs = std::filesystem;
  std::ofstream(fs::path(o.out) / "compare.json") << table.dump(2) << "\n";
  std::ofstream(fs::path(o.out) / "compare.md") << md;
  std::printf("%s", md.c_str());
  return 0;
}

}  // namespace legslam::apps
