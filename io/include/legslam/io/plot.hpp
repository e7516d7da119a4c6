#pragma once
// Line and map figures written as PNG (Cairo), for `legslam report`. A figure is one or more panels
// stacked vertically; each panel has axes with round-number ticks, labels, a legend, and optionally an
// elevation image (a top view of the map, coloured green low -> red high) with its colour bar.
// Header compiles as C++17.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace legslam::io {

struct Rgb {
  double r = 0, g = 0, b = 0;  ///< 0..1
};

/// Colour of an elevation fraction t in [0, 1] (clamped): green (low) -> yellow -> red (high).
Rgb elevationColor(double t);

/// A polyline (or dots) in data coordinates.
struct Series {
  std::string label;  ///< legend entry; empty: not in the legend
  std::vector<double> x, y;
  Rgb color;
  double line_width = 1.5;  ///< px
  bool dashed = false;
  bool dots = false;        ///< draw each point as a dot instead of joining them
};

/// A raster in data coordinates: cell (i, j) covers [x0 + i*cell, x0 + (i+1)*cell) x [y0 + j*cell, ...);
/// value NaN = empty. Values are mapped with elevationColor between value_min and value_max.
struct ElevationImage {
  double x0 = 0, y0 = 0, cell = 1;
  int nx = 0, ny = 0;
  std::vector<float> value;  ///< nx * ny, index i + nx * j
  double value_min = 0, value_max = 1;
  std::string value_label = "elevation (m)";
};

struct Panel {
  std::string title, x_label, y_label;
  bool equal_aspect = false;  ///< one metre is as long on both axes (top views)
  std::vector<Series> series;
  const ElevationImage* image = nullptr;  ///< drawn below the series, with a colour bar at the right
  bool zero_line = false;                 ///< a thin line at y = 0 (error plots)
};

/// The data -> pixel mapping of one panel, as render() draws it (exposed so tests can check pixels).
struct PanelFrame {
  double left = 0, top = 0, width = 0, height = 0;  ///< plot area in pixels
  double x_min = 0, x_max = 1, y_min = 0, y_max = 1;  ///< data range shown
  Eigen::Vector2d toPixel(double x, double y) const {
    return {left + (x - x_min) / (x_max - x_min) * width, top + (y_max - y) / (y_max - y_min) * height};
  }
};

/// The frames of panels stacked in a width x height figure (data ranges padded, equal aspect honoured).
std::vector<PanelFrame> layoutPanels(const std::vector<Panel>& panels, int width, int height);

/// Draws the panels and writes a PNG. Throws legslam::Error naming the path when it cannot be written or
/// when a panel has no finite data.
void writeFigurePng(const std::string& path, const std::vector<Panel>& panels, int width, int height);

/// Round tick values covering [lo, hi] with about `target` ticks (steps 1, 2, 5 x 10^k).
std::vector<double> niceTicks(double lo, double hi, int target = 6);

}  // namespace legslam::io
