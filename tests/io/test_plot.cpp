// Report figures: tick values, the elevation colour map, and the pixels of written PNGs (read back with
// libpng, an independent decoder) at the places layoutPanels says the data are.
#include <gtest/gtest.h>
#include <png.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "legslam/core/error.hpp"
#include "legslam/io/plot.hpp"

namespace fs = std::filesystem;
using namespace legslam;

namespace {

struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgba;
  io::Rgb at(const Eigen::Vector2d& px) const {
    const int x = static_cast<int>(px.x()), y = static_cast<int>(px.y());
    const uint8_t* p = &rgba[4 * (static_cast<size_t>(y) * width + x)];
    return {p[0] / 255.0, p[1] / 255.0, p[2] / 255.0};
  }
};

Image readPng(const std::string& path) {
  png_image im{};
  im.version = PNG_IMAGE_VERSION;
  Image out;
  if (!png_image_begin_read_from_file(&im, path.c_str())) return out;
  im.format = PNG_FORMAT_RGBA;
  out.rgba.resize(PNG_IMAGE_SIZE(im));
  if (!png_image_finish_read(&im, nullptr, out.rgba.data(), 0, nullptr)) return out;
  out.width = static_cast<int>(im.width);
  out.height = static_cast<int>(im.height);
  return out;
}

void expectColor(const io::Rgb& got, const io::Rgb& want, double tol, const std::string& what) {
  EXPECT_NEAR(got.r, want.r, tol) << what;
  EXPECT_NEAR(got.g, want.g, tol) << what;
  EXPECT_NEAR(got.b, want.b, tol) << what;
}

fs::path tempFile(const std::string& name) { return fs::temp_directory_path() / (std::to_string(::getpid()) + name); }

}  // namespace

TEST(NiceTicks, RoundStepsCoverTheRange) {
  EXPECT_EQ(io::niceTicks(0, 10, 5), (std::vector<double>{0, 2, 4, 6, 8, 10}));
  const std::vector<double> t = io::niceTicks(-0.45, 1.5, 8);
  ASSERT_EQ(t.size(), 4u);  // step 0.5: the first 1-2-5 step not below 1.95 / 8
  EXPECT_NEAR(t[0], 0.0, 1e-12);
  EXPECT_NEAR(t[3], 1.5, 1e-12);
  EXPECT_TRUE(io::niceTicks(1, 1, 5).empty());
  EXPECT_TRUE(io::niceTicks(0, std::numeric_limits<double>::quiet_NaN(), 5).empty());
}

TEST(ElevationColor, GreenLowYellowMiddleRedHigh) {
  const io::Rgb lo = io::elevationColor(0), mid = io::elevationColor(0.5), hi = io::elevationColor(1);
  EXPECT_GT(lo.g, lo.r);
  EXPECT_GT(lo.g, lo.b);
  EXPECT_GT(mid.r, 0.8);
  EXPECT_GT(mid.g, 0.8);
  EXPECT_LT(mid.b, 0.2);
  EXPECT_GT(hi.r, 0.8);
  EXPECT_LT(hi.g, 0.2);
  expectColor(io::elevationColor(-3), lo, 1e-12, "clamped below");
  expectColor(io::elevationColor(7), hi, 1e-12, "clamped above");
}

TEST(WriteFigurePng, SeriesIsDrawnWhereTheFrameMapsIt) {
  io::Panel p;
  p.title = "diagonal";
  io::Series s;
  s.x = {0, 10};
  s.y = {0, 10};
  s.color = {1, 0, 0};
  s.line_width = 8;
  p.series.push_back(s);
  const int w = 500, h = 400;
  const fs::path file = tempFile("_plot_line.png");
  io::writeFigurePng(file.string(), {p}, w, h);
  const Image im = readPng(file.string());
  ASSERT_EQ(im.width, w);
  ASSERT_EQ(im.height, h);
  const io::PanelFrame f = io::layoutPanels({p}, w, h).at(0);
  EXPECT_LE(f.x_min, 0.0);
  EXPECT_GE(f.x_max, 10.0);
  expectColor(im.at(f.toPixel(5, 5)), {1, 0, 0}, 0.1, "on the line");
  expectColor(im.at(f.toPixel(2.5, 2.5)), {1, 0, 0}, 0.1, "on the line");
  expectColor(im.at(f.toPixel(9, 1)), {1, 1, 1}, 0.05, "far from the line: background");
  fs::remove(file);
}

TEST(WriteFigurePng, ElevationImageCellsTakeTheirColours) {
  io::ElevationImage e;
  e.x0 = 0;
  e.y0 = 0;
  e.cell = 5;
  e.nx = 2;
  e.ny = 1;
  e.value = {0.0f, 2.0f};
  e.value_min = 0;
  e.value_max = 2;
  io::Panel p;
  p.equal_aspect = true;
  p.image = &e;
  io::Series s;  // the frame follows the series and the image
  s.x = {0, 10};
  s.y = {0, 5};
  s.dots = true;
  p.series.push_back(s);
  const int w = 600, h = 400;
  const fs::path file = tempFile("_plot_map.png");
  io::writeFigurePng(file.string(), {p}, w, h);
  const Image im = readPng(file.string());
  ASSERT_EQ(im.width, w);
  const io::PanelFrame f = io::layoutPanels({p}, w, h).at(0);
  // Equal aspect: a metre is as many pixels across as up.
  EXPECT_NEAR(f.width / (f.x_max - f.x_min), f.height / (f.y_max - f.y_min), 1e-6);
  expectColor(im.at(f.toPixel(2.5, 2.5)), io::elevationColor(0), 0.06, "low cell: green");
  expectColor(im.at(f.toPixel(7.5, 2.5)), io::elevationColor(1), 0.06, "high cell: red");
  fs::remove(file);
}

TEST(WriteFigurePng, ErrorsNameThePath) {
  io::Panel empty;
  try {
    io::writeFigurePng("/tmp/legslam_empty_panel.png", {empty}, 300, 200);
    FAIL() << "an empty panel must be refused";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/tmp/legslam_empty_panel.png"), std::string::npos) << e.what();
  }
  io::Panel p;
  io::Series s;
  s.x = {0, 1};
  s.y = {0, 1};
  p.series.push_back(s);
  try {
    io::writeFigurePng("/nonexistent_dir/fig.png", {p}, 300, 200);
    FAIL() << "an unwritable path must be refused";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_dir/fig.png"), std::string::npos) << e.what();
  }
}
