// `legslam report DIR... --out REPORT`: figures (PNG) and an index.html from run and compare directories.
// Runs of the same bag share one set of figures: top view, elevation against distance, error against
// distance (with ground truth), and one elevation-coloured top view per run that has a map.pcd. Every
// trajectory is start-aligned (translation + yaw, as the metrics are) onto the ground truth when there is one.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "commands.hpp"
#include "legslam/eval/percentile.hpp"
#include "legslam/core/error.hpp"
#include "legslam/eval/alignment.hpp"
#include "legslam/eval/metrics.hpp"
#include "legslam/io/atomic_file.hpp"
#include "legslam/io/bag_reader.hpp"
#include "legslam/io/plot.hpp"
#include "legslam/io/point_cloud_files.hpp"
#include "legslam/io/trajectory_io.hpp"
#include "nlohmann/json.hpp"

namespace legslam::apps {

namespace {
namespace fs = std::filesystem;
using io::Rgb;

constexpr int kWidth = 1100, kHeight = 800;
const Rgb kGroundTruthColor{0, 0, 0};
const std::vector<Rgb> kPalette = {{0.12, 0.47, 0.71}, {0.84, 0.15, 0.16}, {0.17, 0.63, 0.17}, {1.0, 0.5, 0.05},
                                   {0.58, 0.40, 0.74}, {0.55, 0.34, 0.29}, {0.89, 0.47, 0.76}, {0.5, 0.5, 0.5}};

struct Run {
  fs::path dir;
  std::string label;
  nlohmann::json summary;
  Trajectory trajectory;
  // Filled per group: the trajectory as plotted (start-aligned onto the ground truth when there is one).
  Pose3 alignment;
  std::vector<double> x, y, z, distance, horizontal_error, elevation_error;
};

struct Group {
  std::string name, bag;
  std::vector<Run> runs;
  Trajectory ground_truth;
  std::string ground_truth_source;  ///< where it came from, for the page; empty: none
};

nlohmann::json readSummary(const fs::path& dir) {
  const fs::path path = dir / "summary.json";
  std::ifstream in(path);
  if (!in) throw Error(path.string() + ": cannot be opened (expected a legslam run directory)");
  nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object()) throw Error(path.string() + ": not valid JSON");
  for (const char* key : {"mode", "bag"}) {
    if (!j.contains(key) || !j[key].is_string()) {
      throw Error(path.string() + ": key '" + key + "' missing or not a string (not written by legslam run?)");
    }
  }
  return j;
}

std::string modeLabel(const std::string& mode) { return mode == "off" ? "baseline (off)" : mode; }

Run loadRun(const fs::path& dir, const std::string& label) {
  Run r;
  r.dir = dir;
  r.summary = readSummary(dir);
  r.label = label.empty() ? dir.filename().string() + " (" + modeLabel(r.summary["mode"]) + ")" : label;
  const fs::path traj = dir / "trajectory.tum";
  if (!fs::exists(traj)) throw Error(traj.string() + ": missing (every legslam run writes it)");
  r.trajectory = io::readTum(traj.string());
  if (r.trajectory.size() < 2) throw Error(traj.string() + ": fewer than 2 poses, nothing to plot");
  return r;
}

// A run directory (summary.json) is one run; a compare directory (compare.json) is its modes' runs.
std::vector<Run> loadDirectory(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw Error(dir.string() + ": not a directory");
  if (fs::exists(dir / "summary.json")) return {loadRun(dir, "")};
  const fs::path compare = dir / "compare.json";
  if (!fs::exists(compare)) {
    throw Error(dir.string() + ": neither a run directory (summary.json) nor a compare directory (compare.json)");
  }
  std::ifstream in(compare);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.contains("rows") || !j["rows"].is_array()) {
    throw Error(compare.string() + ": not a compare.json written by legslam compare (no 'rows' array)");
  }
  std::vector<Run> runs;
  for (const auto& row : j["rows"]) {
    if (!row.contains("method") || !row["method"].is_string()) throw Error(compare.string() + ": a row without 'method'");
    const std::string mode = row["method"];
    runs.push_back(loadRun(dir / mode, modeLabel(mode)));
  }
  return runs;
}

std::string datasetName(const std::string& bag) {
  if (bag.empty() || bag.front() == '(') return "online";  // legslam_node writes "(online: MASTER_URI)"
  const fs::path p(bag);
  return p.stem() == "data" ? p.parent_path().filename().string() : p.stem().string();
}

// The ground truth a run was evaluated against: --gt, else what its summary.json records.
void findGroundTruth(Group& g, const std::string& gt_option) {
  if (!gt_option.empty()) {
    g.ground_truth = io::readTrajectory(gt_option);
    g.ground_truth_source = gt_option;
    return;
  }
  for (const Run& r : g.runs) {
    const auto& s = r.summary;
    if (!s.contains("ground_truth") || !s["ground_truth"].is_object()) continue;
    const auto& gt = s["ground_truth"];
    if (gt.value("source", "") == "file" && fs::exists(gt.value("path", ""))) {
      g.ground_truth = io::readTrajectory(gt["path"]);
      g.ground_truth_source = gt["path"];
      return;
    }
    if (gt.value("source", "") == "bag" && fs::exists(g.bag)) {
      g.ground_truth = io::readPoseTopic(g.bag, gt.value("topic", ""));
      g.ground_truth_source = g.bag + " topic " + gt.value("topic", "");
      return;
    }
  }
}

std::vector<double> pathDistance(const Trajectory& t) {
  std::vector<double> d(t.size(), 0.0);
  for (size_t i = 1; i < t.size(); ++i) d[i] = d[i - 1] + (t[i].pose.t - t[i - 1].pose.t).norm();
  return d;
}

void prepareSeries(Group& g) {
  for (Run& r : g.runs) {
    if (g.ground_truth.empty()) {
      r.distance = pathDistance(r.trajectory);
      for (const StampedPose& p : r.trajectory) {
        r.x.push_back(p.pose.t.x());
        r.y.push_back(p.pose.t.y());
        r.z.push_back(p.pose.t.z());
      }
      continue;
    }
    const eval::Association a = eval::associate(r.trajectory, g.ground_truth);
    if (a.estimate.size() < 2) {
      throw Error(r.dir.string() + ": trajectory.tum does not overlap the ground truth (" + g.ground_truth_source +
                  ") in time");
    }
    r.alignment = eval::startAlignment(a.estimate.front().pose, a.ground_truth.front().pose);
    r.distance = a.gt_distance;
    for (size_t i = 0; i < a.estimate.size(); ++i) {
      const Eigen::Vector3d p = r.alignment * a.estimate[i].pose.t, q = a.ground_truth[i].pose.t;
      r.x.push_back(p.x());
      r.y.push_back(p.y());
      r.z.push_back(p.z());
      r.horizontal_error.push_back((p - q).head<2>().norm());
      r.elevation_error.push_back(p.z() - q.z());
    }
  }
}

io::Series series(const std::string& label, std::vector<double> x, std::vector<double> y, const Rgb& color) {
  io::Series s;
  s.label = label;
  s.x = std::move(x);
  s.y = std::move(y);
  s.color = color;
  return s;
}

io::Series groundTruthSeries(const Group& g, bool elevation) {
  std::vector<double> a, b;
  const std::vector<double> d = pathDistance(g.ground_truth);
  for (size_t i = 0; i < g.ground_truth.size(); ++i) {
    const Eigen::Vector3d& p = g.ground_truth[i].pose.t;
    a.push_back(elevation ? d[i] : p.x());
    b.push_back(elevation ? p.z() : p.y());
  }
  io::Series s = series("ground truth", a, b, kGroundTruthColor);
  s.dashed = true;
  s.line_width = 1.2;
  return s;
}

// The lowest point of each cell (the ground, under roofs and canopies), in the plotted frame. The extent is
// where the points are (0.5th to 99.5th percentile, plus a margin), so a few far returns do not shrink the map.
io::ElevationImage mapImage(const Scan& map, const Pose3& alignment) {
  io::ElevationImage im;
  if (map.points.empty()) return im;
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(map.points.size());
  std::vector<double> xs, ys;
  for (const LidarPoint& p : map.points) {
    pts.push_back(alignment * Eigen::Vector3d(p.x, p.y, p.z));
    xs.push_back(pts.back().x());
    ys.push_back(pts.back().y());
  }
  Eigen::Vector3d lo(eval::percentileOf(xs, 0.005), eval::percentileOf(ys, 0.005), 0);
  Eigen::Vector3d hi(eval::percentileOf(xs, 0.995), eval::percentileOf(ys, 0.995), 0);
  const Eigen::Vector3d margin = 0.03 * (hi - lo);
  lo -= margin;
  hi += margin;
  im.cell = std::max({(hi.x() - lo.x()) / 350.0, (hi.y() - lo.y()) / 270.0, 0.1});  // ~3 px per cell
  im.x0 = lo.x();
  im.y0 = lo.y();
  im.nx = static_cast<int>((hi.x() - lo.x()) / im.cell) + 1;
  im.ny = static_cast<int>((hi.y() - lo.y()) / im.cell) + 1;
  im.value.assign(static_cast<size_t>(im.nx) * im.ny, std::numeric_limits<float>::quiet_NaN());
  for (const Eigen::Vector3d& p : pts) {
    if (p.x() < lo.x() || p.y() < lo.y() || p.x() > hi.x() || p.y() > hi.y()) continue;
    const int i = std::min(static_cast<int>((p.x() - im.x0) / im.cell), im.nx - 1);
    const int j = std::min(static_cast<int>((p.y() - im.y0) / im.cell), im.ny - 1);
    float& v = im.value[static_cast<size_t>(i) + static_cast<size_t>(im.nx) * j];
    if (!(v <= p.z())) v = static_cast<float>(p.z());
  }
  // Colour range: 2nd to 98th percentile of the cells, so a few stray points do not wash the colours out.
  std::vector<float> filled;
  for (float v : im.value) {
    if (std::isfinite(v)) filled.push_back(v);
  }
  std::sort(filled.begin(), filled.end());
  im.value_min = filled[filled.size() * 2 / 100];
  im.value_max = filled[std::min(filled.size() - 1, filled.size() * 98 / 100)];
  if (im.value_max - im.value_min < 0.1) im.value_max = im.value_min + 0.1;
  return im;
}

std::string html(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else if (c == '"') o += "&quot;";
    else o += c;
  }
  return o;
}

std::string number(const nlohmann::json& j, const char* key, int decimals = 3) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number()) return "-";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, j[key].get<double>());
  return buf;
}

std::string fileSafe(std::string s) {
  for (char& c : s) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_') c = '_';
  }
  return s;
}

// Writes one group's figures into out/; returns the HTML section that shows them.
std::string writeGroup(Group& g, const fs::path& out, bool quiet) {
  std::ostringstream section;
  const bool gt = !g.ground_truth.empty();
  const std::string base = fileSafe(g.name);
  std::vector<std::string> figures;
  auto write = [&](const std::string& file, const std::vector<io::Panel>& panels, int height) {
    io::writeFigurePng((out / file).string(), panels, kWidth, height);
    figures.push_back(file);
    if (!quiet) std::fprintf(stderr, "report: wrote %s\n", (out / file).string().c_str());
  };
  const std::string suffix = gt ? " (start-aligned onto the ground truth)" : " (no ground truth)";
  {
    io::Panel p{"Top view: " + g.name + suffix, "x (m)", "y (m)", true, {}, nullptr, false};
    if (gt) p.series.push_back(groundTruthSeries(g, false));
    for (size_t k = 0; k < g.runs.size(); ++k) {
      p.series.push_back(series(g.runs[k].label, g.runs[k].x, g.runs[k].y, kPalette[k % kPalette.size()]));
    }
    write(base + "_top_view.png", {p}, kHeight);
  }
  {
    io::Panel p{"Elevation: " + g.name, gt ? "distance travelled, ground truth (m)" : "distance travelled (m)",
                "z (m)", false, {}, nullptr, false};
    if (gt) p.series.push_back(groundTruthSeries(g, true));
    for (size_t k = 0; k < g.runs.size(); ++k) {
      p.series.push_back(series(g.runs[k].label, g.runs[k].distance, g.runs[k].z, kPalette[k % kPalette.size()]));
    }
    write(base + "_elevation.png", {p}, 560);
  }
  if (gt) {
    io::Panel h{"Horizontal error: " + g.name, "distance travelled (m)", "|xy error| (m)", false, {}, nullptr, true};
    io::Panel v{"Elevation error: " + g.name, "distance travelled (m)", "z error (m)", false, {}, nullptr, true};
    for (size_t k = 0; k < g.runs.size(); ++k) {
      const Rgb& c = kPalette[k % kPalette.size()];
      h.series.push_back(series(g.runs[k].label, g.runs[k].distance, g.runs[k].horizontal_error, c));
      v.series.push_back(series(g.runs[k].label, g.runs[k].distance, g.runs[k].elevation_error, c));
    }
    write(base + "_error.png", {h, v}, kHeight);
  }
  // The maps of one bag share one colour scale, so that a tilted map and a level one look different.
  std::vector<std::pair<const Run*, io::ElevationImage>> maps;
  for (const Run& r : g.runs) {
    const fs::path map_file = r.dir / "map.pcd";
    if (!fs::exists(map_file)) continue;
    io::ElevationImage im = mapImage(io::readPcd(map_file.string()), r.alignment);
    if (im.nx > 0) maps.emplace_back(&r, std::move(im));
  }
  double lo = 1e300, hi = -1e300;
  for (const auto& [r, im] : maps) lo = std::min(lo, im.value_min), hi = std::max(hi, im.value_max);
  for (auto& [r, im] : maps) {
    im.value_min = lo;
    im.value_max = hi;
    io::Panel p{"Map, lowest point per " + number(nlohmann::json{{"c", im.cell}}, "c", 2) + " m cell: " + r->label,
                "x (m)", "y (m)", true, {}, &im, false};
    io::Series path = series("trajectory", r->x, r->y, {0, 0, 0});
    path.line_width = 1.0;
    p.series.push_back(path);
    write(base + "_map_" + fileSafe(r->label) + ".png", {p}, kHeight);
  }

  section << "<h2>" << html(g.name) << "</h2>\n<p>Bag: <code>" << html(g.bag) << "</code><br>Ground truth: "
          << (gt ? "<code>" + html(g.ground_truth_source) + "</code>" : std::string("none (metrics without ground truth)"))
          << "</p>\n<table>\n<tr><th>run</th><th>mode</th><th>dz (m)</th><th>dxy (m)</th><th>max |dz| (m)</th>"
             "<th>ATE (m)</th><th>RPE (%)</th><th>path (m)</th><th>keyframes</th><th>real-time factor</th>"
             "<th>completed</th><th>diverged</th><th>directory</th></tr>\n";
  for (const Run& r : g.runs) {
    const auto& s = r.summary;
    const nlohmann::json m = s.value("metrics", nlohmann::json::object());
    const nlohmann::json counts = s.value("counts", nlohmann::json::object());
    const nlohmann::json timing = s.value("timing", nlohmann::json::object());
    section << "<tr><td>" << html(r.label) << "</td><td>" << html(s["mode"].get<std::string>()) << "</td><td>"
            << number(m, "dz") << "</td><td>" << number(m, "dxy") << "</td><td>" << number(m, "max_abs_dz")
            << "</td><td>" << number(m, "ate_rmse") << "</td><td>" << number(m, "rpe_per_100m") << "</td><td>"
            << number(m, "path_length_m", 1) << "</td><td>" << number(counts, "keyframes", 0) << "</td><td>"
            << number(timing, "realtime_factor", 1) << "</td><td>" << (s.value("completed", false) ? "yes" : "no")
            << "</td><td>" << (s.value("diverged", false) ? "<b>yes</b>" : "no") << "</td><td><code>"
            << html(r.dir.string()) << "</code></td></tr>\n";
  }
  section << "</table>\n";
  for (const std::string& f : figures) section << "<p><img src=\"" << html(f) << "\" alt=\"" << html(f) << "\"></p>\n";
  return section.str();
}
}  // namespace

int runReport(const ReportOptions& o) {
  if (o.dirs.empty()) throw Error("report: no run or compare directory given");
  // Load everything first: a bad directory fails before any figure is written.
  std::vector<Group> groups;
  for (const std::string& d : o.dirs) {
    for (Run& r : loadDirectory(d)) {
      const std::string bag = r.summary["bag"];
      auto it = std::find_if(groups.begin(), groups.end(), [&](const Group& g) { return g.bag == bag; });
      if (it == groups.end()) {
        groups.push_back(Group{datasetName(bag), bag, {}, {}, {}});
        it = groups.end() - 1;
      }
      it->runs.push_back(std::move(r));
    }
  }
  // Two bags with the same dataset name (e.g. two sim/data.bag) get numbered names.
  std::map<std::string, int> seen;
  for (Group& g : groups) {
    if (seen[g.name]++ > 0) g.name.append("_").append(std::to_string(seen[g.name]));
  }
  for (Group& g : groups) {
    findGroundTruth(g, o.ground_truth);
    prepareSeries(g);
  }
  const fs::path out(o.out);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (!fs::is_directory(out)) throw Error(o.out + ": cannot create the report directory");
  std::ostringstream page;
  page << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>legslam report</title>\n<style>"
          "body{font-family:sans-serif;margin:2em;max-width:1200px}table{border-collapse:collapse;margin:1em 0}"
          "td,th{border:1px solid #ccc;padding:4px 8px;text-align:right}td:first-child,th:first-child{text-align:left}"
          "img{max-width:100%;border:1px solid #eee}</style></head><body>\n<h1>legslam report</h1>\n"
          "<p>dz, dxy: end-point error after start alignment (translation + yaw); max |dz|: largest elevation error "
          "along the run; ATE: RMSE after SE(3) alignment; RPE: drift per 100 m of path. Definitions: "
          "docs/results.md and eval/metrics.hpp.</p>\n";
  for (Group& g : groups) page << writeGroup(g, out, o.quiet);
  page << "</body></html>\n";
  const std::string index = (out / "index.html").string();
  io::writeFileAtomically(index, [&](std::ostream& f) { f << page.str(); });
  if (!o.quiet) std::fprintf(stderr, "report: wrote %s\n", index.c_str());
  return 0;
}

}  // namespace legslam::apps
