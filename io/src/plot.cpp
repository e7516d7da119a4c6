// Figures for `legslam report`, drawn with Cairo (antialiased lines, text through fontconfig).
#include "legslam/io/plot.hpp"

#include <cairo/cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>

#include "legslam/core/error.hpp"

namespace legslam::io {

namespace {
// Margins around each panel's plot area, px.
constexpr double kLeft = 78, kRight = 24, kColorBar = 92, kTop = 34, kBottom = 50;
constexpr double kFont = 13;

struct Range {
  double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool valid() const { return lo <= hi; }
};

// Pads a range by 3 % (at least +-1 when it is a single value).
void pad(double& lo, double& hi) {
  if (hi - lo < 1e-9) {
    lo -= 1;
    hi += 1;
    return;
  }
  const double p = 0.03 * (hi - lo);
  lo -= p;
  hi += p;
}

std::string tickLabel(double v, double step) {
  char buf[32];
  const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, std::abs(v) < step * 1e-6 ? 0.0 : v);
  return buf;
}

void setColor(cairo_t* cr, const Rgb& c) { cairo_set_source_rgb(cr, c.r, c.g, c.b); }

// Text anchored at (x, y): ax/ay in [0, 1] pick the anchor within the text's box (0 = left/top).
void text(cairo_t* cr, const std::string& s, double x, double y, double ax, double ay, double angle = 0) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  cairo_save(cr);
  cairo_translate(cr, x, y);
  cairo_rotate(cr, angle);
  cairo_move_to(cr, -e.x_bearing - ax * e.width, -e.y_bearing - ay * e.height);
  cairo_show_text(cr, s.c_str());
  cairo_restore(cr);
}

void drawImage(cairo_t* cr, const ElevationImage& im, const PanelFrame& f) {
  if (im.nx <= 0 || im.ny <= 0) return;
  cairo_surface_t* s = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, im.nx, im.ny);
  unsigned char* data = cairo_image_surface_get_data(s);
  const int stride = cairo_image_surface_get_stride(s);
  const double span = std::max(im.value_max - im.value_min, 1e-9);
  for (int j = 0; j < im.ny; ++j) {
    // Row 0 of the surface is the top of the image: the largest y.
    auto* row = reinterpret_cast<uint32_t*>(data + stride * (im.ny - 1 - j));
    for (int i = 0; i < im.nx; ++i) {
      const float v = im.value[static_cast<size_t>(i) + static_cast<size_t>(im.nx) * j];
      if (!std::isfinite(v)) {
        row[i] = 0;  // transparent
        continue;
      }
      const Rgb c = elevationColor((v - im.value_min) / span);
      row[i] = 0xff000000u | (static_cast<uint32_t>(c.r * 255) << 16) | (static_cast<uint32_t>(c.g * 255) << 8) |
               static_cast<uint32_t>(c.b * 255);
    }
  }
  cairo_surface_mark_dirty(s);
  const Eigen::Vector2d top_left = f.toPixel(im.x0, im.y0 + im.cell * im.ny);
  const Eigen::Vector2d bottom_right = f.toPixel(im.x0 + im.cell * im.nx, im.y0);
  cairo_save(cr);
  cairo_translate(cr, top_left.x(), top_left.y());
  cairo_scale(cr, (bottom_right.x() - top_left.x()) / im.nx, (bottom_right.y() - top_left.y()) / im.ny);
  cairo_set_source_surface(cr, s, 0, 0);
  cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_NEAREST);
  cairo_paint(cr);
  cairo_restore(cr);
  cairo_surface_destroy(s);
}

void drawColorBar(cairo_t* cr, const ElevationImage& im, const PanelFrame& f) {
  const double x = f.left + f.width + 18, w = 16, top = f.top, h = f.height;
  for (int k = 0; k < static_cast<int>(h); ++k) {
    setColor(cr, elevationColor(1.0 - k / h));
    cairo_rectangle(cr, x, top + k, w, 1.5);
    cairo_fill(cr);
  }
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1);
  cairo_rectangle(cr, x, top, w, h);
  cairo_stroke(cr);
  const double span = std::max(im.value_max - im.value_min, 1e-9);
  const std::vector<double> ticks = niceTicks(im.value_min, im.value_max, 8);
  const double step = ticks.size() > 1 ? ticks[1] - ticks[0] : 1;
  for (double v : ticks) {
    const double y = top + (1.0 - (v - im.value_min) / span) * h;
    cairo_move_to(cr, x + w, y);
    cairo_line_to(cr, x + w + 4, y);
    cairo_stroke(cr);
    text(cr, tickLabel(v, step), x + w + 6, y, 0, 0.5);
  }
  text(cr, im.value_label, x + w + 52, top + h / 2, 0.5, 0.5, -M_PI / 2);
}
}  // namespace

Rgb elevationColor(double t) {
  t = std::isfinite(t) ? std::clamp(t, 0.0, 1.0) : 0.0;
  // green (0.1, 0.65, 0.2) -> yellow (0.95, 0.85, 0.1) -> red (0.85, 0.1, 0.1)
  if (t < 0.5) {
    const double u = t / 0.5;
    return {0.1 + 0.85 * u, 0.65 + 0.2 * u, 0.2 - 0.1 * u};
  }
  const double u = (t - 0.5) / 0.5;
  return {0.95 - 0.1 * u, 0.85 - 0.75 * u, 0.1};
}

std::vector<double> niceTicks(double lo, double hi, int target) {
  std::vector<double> ticks;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return ticks;
  const double raw = (hi - lo) / std::max(target, 1);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) break;
  }
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step) ticks.push_back(v);
  return ticks;
}

std::vector<PanelFrame> layoutPanels(const std::vector<Panel>& panels, int width, int height) {
  std::vector<PanelFrame> frames;
  const double panel_h = static_cast<double>(height) / std::max<size_t>(panels.size(), 1);
  for (size_t k = 0; k < panels.size(); ++k) {
    const Panel& p = panels[k];
    PanelFrame f;
    f.left = kLeft;
    f.top = k * panel_h + kTop;
    f.width = width - kLeft - (p.image ? kColorBar : kRight);
    f.height = panel_h - kTop - kBottom;
    Range rx, ry;
    for (const Series& s : p.series) {
      for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
        if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) {
          rx.add(s.x[i]);
          ry.add(s.y[i]);
        }
      }
    }
    if (p.image && p.image->nx > 0 && p.image->ny > 0) {
      rx.add(p.image->x0);
      rx.add(p.image->x0 + p.image->cell * p.image->nx);
      ry.add(p.image->y0);
      ry.add(p.image->y0 + p.image->cell * p.image->ny);
    }
    if (p.zero_line) ry.add(0.0);
    if (!rx.valid()) rx = Range{0, 1};
    if (!ry.valid()) ry = Range{0, 1};
    f.x_min = rx.lo;
    f.x_max = rx.hi;
    f.y_min = ry.lo;
    f.y_max = ry.hi;
    pad(f.x_min, f.x_max);
    pad(f.y_min, f.y_max);
    if (p.equal_aspect) {  // widen the tighter axis so one metre has the same length on both
      const double scale = std::min(f.width / (f.x_max - f.x_min), f.height / (f.y_max - f.y_min));
      const double cx = 0.5 * (f.x_min + f.x_max), cy = 0.5 * (f.y_min + f.y_max);
      const double hx = 0.5 * f.width / scale, hy = 0.5 * f.height / scale;
      f.x_min = cx - hx;
      f.x_max = cx + hx;
      f.y_min = cy - hy;
      f.y_max = cy + hy;
    }
    frames.push_back(f);
  }
  return frames;
}

void writeFigurePng(const std::string& path, const std::vector<Panel>& panels, int width, int height) {
  for (const Panel& p : panels) {
    bool any = p.image != nullptr;
    for (const Series& s : p.series) any = any || !s.x.empty();
    if (!any) throw Error(path + ": figure panel '" + p.title + "' has no data to plot");
  }
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> surface(
      cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height), &cairo_surface_destroy);
  std::unique_ptr<cairo_t, decltype(&cairo_destroy)> context(cairo_create(surface.get()), &cairo_destroy);
  cairo_t* cr = context.get();
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, kFont);
  const std::vector<PanelFrame> frames = layoutPanels(panels, width, height);
  for (size_t k = 0; k < panels.size(); ++k) {
    const Panel& p = panels[k];
    const PanelFrame& f = frames[k];
    // Grid and ticks.
    const std::vector<double> xt = niceTicks(f.x_min, f.x_max, 8), yt = niceTicks(f.y_min, f.y_max, 6);
    const double xstep = xt.size() > 1 ? xt[1] - xt[0] : 1, ystep = yt.size() > 1 ? yt[1] - yt[0] : 1;
    cairo_set_line_width(cr, 1);
    cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
    for (double v : xt) {
      const double x = f.toPixel(v, 0).x();
      cairo_move_to(cr, x, f.top);
      cairo_line_to(cr, x, f.top + f.height);
    }
    for (double v : yt) {
      const double y = f.toPixel(0, v).y();
      cairo_move_to(cr, f.left, y);
      cairo_line_to(cr, f.left + f.width, y);
    }
    cairo_stroke(cr);
    // Data, clipped to the plot area.
    cairo_save(cr);
    cairo_rectangle(cr, f.left, f.top, f.width, f.height);
    cairo_clip(cr);
    if (p.image) drawImage(cr, *p.image, f);
    if (p.zero_line) {
      cairo_set_source_rgb(cr, 0.4, 0.4, 0.4);
      const double y = f.toPixel(0, 0).y();
      cairo_move_to(cr, f.left, y);
      cairo_line_to(cr, f.left + f.width, y);
      cairo_stroke(cr);
    }
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    for (const Series& s : p.series) {
      setColor(cr, s.color);
      cairo_set_line_width(cr, s.line_width);
      const double dash[] = {6, 4};
      cairo_set_dash(cr, dash, s.dashed ? 2 : 0, 0);
      bool pen_down = false;
      for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
          pen_down = false;  // a gap in the data is a gap in the line
          continue;
        }
        const Eigen::Vector2d q = f.toPixel(s.x[i], s.y[i]);
        if (s.dots) {
          cairo_new_sub_path(cr);
          cairo_arc(cr, q.x(), q.y(), s.line_width, 0, 2 * M_PI);
        } else if (pen_down) {
          cairo_line_to(cr, q.x(), q.y());
        } else {
          cairo_move_to(cr, q.x(), q.y());
          pen_down = true;
        }
      }
      if (s.dots) {
        cairo_fill(cr);
      } else {
        cairo_stroke(cr);
      }
    }
    cairo_set_dash(cr, nullptr, 0, 0);
    cairo_restore(cr);
    // Frame, tick labels, axis labels, title.
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1);
    cairo_rectangle(cr, f.left, f.top, f.width, f.height);
    cairo_stroke(cr);
    for (double v : xt) {
      const double x = f.toPixel(v, 0).x();
      cairo_move_to(cr, x, f.top + f.height);
      cairo_line_to(cr, x, f.top + f.height + 4);
      cairo_stroke(cr);
      text(cr, tickLabel(v, xstep), x, f.top + f.height + 7, 0.5, 0);
    }
    for (double v : yt) {
      const double y = f.toPixel(0, v).y();
      cairo_move_to(cr, f.left - 4, y);
      cairo_line_to(cr, f.left, y);
      cairo_stroke(cr);
      text(cr, tickLabel(v, ystep), f.left - 7, y, 1, 0.5);
    }
    text(cr, p.x_label, f.left + f.width / 2, f.top + f.height + 28, 0.5, 0);
    text(cr, p.y_label, 16, f.top + f.height / 2, 0.5, 0, -M_PI / 2);
    cairo_set_font_size(cr, kFont + 2);
    text(cr, p.title, f.left + f.width / 2, f.top - 10, 0.5, 1);
    cairo_set_font_size(cr, kFont);
    if (p.image) drawColorBar(cr, *p.image, f);
    // Legend, top left inside the plot area, on white.
    std::vector<const Series*> entries;
    for (const Series& s : p.series) {
      if (!s.label.empty()) entries.push_back(&s);
    }
    if (!entries.empty()) {
      double w = 0;
      for (const Series* s : entries) {
        cairo_text_extents_t e;
        cairo_text_extents(cr, s->label.c_str(), &e);
        w = std::max(w, e.x_advance);
      }
      const double row = kFont + 6, x0 = f.left + 8, y0 = f.top + 8;
      cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
      cairo_rectangle(cr, x0, y0, w + 44, row * entries.size() + 8);
      cairo_fill_preserve(cr);
      cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
      cairo_stroke(cr);
      for (size_t i = 0; i < entries.size(); ++i) {
        const double y = y0 + 4 + row * (i + 0.5);
        setColor(cr, entries[i]->color);
        cairo_set_line_width(cr, std::max(entries[i]->line_width, 2.0));
        const double dash[] = {6, 4};
        cairo_set_dash(cr, dash, entries[i]->dashed ? 2 : 0, 0);
        cairo_move_to(cr, x0 + 6, y);
        cairo_line_to(cr, x0 + 30, y);
        cairo_stroke(cr);
        cairo_set_dash(cr, nullptr, 0, 0);
        cairo_set_source_rgb(cr, 0, 0, 0);
        text(cr, entries[i]->label, x0 + 36, y, 0, 0.5);
      }
    }
  }
  cairo_surface_flush(surface.get());
  const cairo_status_t status = cairo_surface_write_to_png(surface.get(), path.c_str());
  if (status != CAIRO_STATUS_SUCCESS) {
    throw Error(path + ": cannot write PNG (" + cairo_status_to_string(status) + ")");
  }
}

}  // namespace legslam::io
