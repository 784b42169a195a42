#include "service/plot/svg_plot.h"

#include "model/error.h"
#include "model/safe_io.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <stdexcept>

namespace motif::plot {
namespace {

// Panel layout (px, inside a panel cell).
constexpr double kLeft = 62, kRight = 14, kTop = 28, kBottom = 44;
constexpr double kFigureTitle = 30;
constexpr double kFont = 11, kTitleFont = 13;

std::string Escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

// Tick label text: just enough decimals for the tick step.
std::string TickLabel(double v, double step) {
  if (std::abs(v) < step * 1e-9) v = 0.0;
  char buf[32];
  const double a = std::abs(v);
  if (a != 0.0 && (a >= 1e5 || a < 1e-3)) {
    std::snprintf(buf, sizeof buf, "%.3g", v);
  } else {
    const int decimals = std::clamp(static_cast<int>(std::ceil(-std::log10(step) - 1e-9)), 0, 6);
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  }
  return buf;
}

bool Finite(double v) { return std::isfinite(v); }

struct Axis {
  double lo = 0.0, hi = 1.0;
  bool log = false;
  std::vector<double> ticks;  // in data units
  double step = 1.0;          // linear tick step (for labels)
};

// Extent of all finite values in a set of arrays (log: positive values only).
void Extend(const std::vector<double>& v, bool log, double& lo, double& hi) {
  for (double x : v) {
    if (!Finite(x) || (log && x <= 0.0)) continue;
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
}

Axis MakeAxis(double lo, double hi, bool log, const std::optional<std::pair<double, double>>& fixed) {
  Axis a;
  a.log = log;
  if (fixed) {
    lo = fixed->first;
    hi = fixed->second;
  } else if (!(lo <= hi)) {
    lo = log ? 1.0 : 0.0;
    hi = log ? 10.0 : 1.0;
  }
  if (log) {
    lo = std::max(lo, 1e-300);
    hi = std::max(hi, lo);
    double l0 = std::floor(std::log10(lo)), l1 = std::ceil(std::log10(hi));
    if (fixed) {
      l0 = std::log10(lo);
      l1 = std::log10(hi);
    }
    if (l1 <= l0) l1 = l0 + 1.0;
    a.lo = l0;
    a.hi = l1;
    const int every = std::max(1, static_cast<int>(std::ceil((l1 - l0) / 8.0)));
    for (double e = std::ceil(l0); e <= l1 + 1e-9; e += every) a.ticks.push_back(e);
    a.step = 1.0;
    return a;
  }
  if (!fixed) {
    const double pad = hi > lo ? 0.04 * (hi - lo) : std::max(std::abs(lo) * 0.1, 1e-9);
    lo -= pad;
    hi += pad;
  }
  std::vector<double> t = NiceTicks(lo, hi, 5);
  a.step = t.size() > 1 ? t[1] - t[0] : 1.0;
  a.lo = lo;
  a.hi = hi > lo ? hi : lo + 1.0;
  // Widen to the enclosing ticks only where that costs little room (≤ 8% of the span per side).
  if (!fixed) {
    const double span = a.hi - a.lo;
    if (a.lo - t.front() <= 0.08 * span) a.lo = t.front();
    if (t.back() - a.hi <= 0.08 * span) a.hi = t.back();
  }
  for (double v : t)
    if (v >= a.lo - 1e-9 * a.step && v <= a.hi + 1e-9 * a.step) a.ticks.push_back(v);
  return a;
}

// Data value → axis coordinate (log10 for log axes); NaN if not drawable.
double AxisValue(const Axis& a, double v) {
  if (!Finite(v)) return std::numeric_limits<double>::quiet_NaN();
  if (a.log) return v > 0.0 ? std::log10(v) : std::numeric_limits<double>::quiet_NaN();
  return v;
}

class Canvas {
 public:
  Canvas(double x0, double y0, double w, double h, const Axis& ax, const Axis& ay)
      : x0_(x0), y0_(y0), w_(w), h_(h), ax_(ax), ay_(ay) {}
  double X(double v) const { return x0_ + (AxisValue(ax_, v) - ax_.lo) / (ax_.hi - ax_.lo) * w_; }
  double Y(double v) const { return y0_ + h_ - (AxisValue(ay_, v) - ay_.lo) / (ay_.hi - ay_.lo) * h_; }
  // Axis-coordinate versions (ticks are already in axis coordinates for log axes).
  double XA(double a) const { return x0_ + (a - ax_.lo) / (ax_.hi - ax_.lo) * w_; }
  double YA(double a) const { return y0_ + h_ - (a - ay_.lo) / (ay_.hi - ay_.lo) * h_; }

 private:
  double x0_, y0_, w_, h_;
  const Axis& ax_;
  const Axis& ay_;
};

void CheckSizes(const Panel& p) {
  for (const Line& l : p.lines)
    if (l.x.size() != l.y.size()) throw std::invalid_argument("svg_plot: line '" + l.label + "': x and y differ in length");
  for (const Band& b : p.bands)
    if (b.x.size() != b.lower.size() || b.x.size() != b.upper.size())
      throw std::invalid_argument("svg_plot: band '" + b.label + "': x, lower and upper differ in length");
}

void RenderPanel(const Panel& p, double cx, double cy, double cw, double ch, int clip_id, std::string& out) {
  CheckSizes(p);
  double xlo = std::numeric_limits<double>::infinity(), xhi = -xlo, ylo = xlo, yhi = -xlo;
  for (const Line& l : p.lines) {
    Extend(l.x, false, xlo, xhi);
    Extend(l.y, p.log_y, ylo, yhi);
  }
  for (const Band& b : p.bands) {
    Extend(b.x, false, xlo, xhi);
    Extend(b.lower, p.log_y, ylo, yhi);
    Extend(b.upper, p.log_y, ylo, yhi);
  }
  Extend(p.vlines, false, xlo, xhi);
  Extend(p.hlines, p.log_y, ylo, yhi);
  const Axis ax = MakeAxis(xlo, xhi, false, p.x_range);
  const Axis ay = MakeAxis(ylo, yhi, p.log_y, p.y_range);

  const double px = cx + kLeft, py = cy + kTop;
  const double pw = std::max(10.0, cw - kLeft - kRight), ph = std::max(10.0, ch - kTop - kBottom);
  const Canvas c(px, py, pw, ph, ax, ay);

  out += "<g>\n";
  out += "<clipPath id=\"clip" + std::to_string(clip_id) + "\"><rect x=\"" + Num(px) + "\" y=\"" + Num(py) +
         "\" width=\"" + Num(pw) + "\" height=\"" + Num(ph) + "\"/></clipPath>\n";
  out += "<rect x=\"" + Num(px) + "\" y=\"" + Num(py) + "\" width=\"" + Num(pw) + "\" height=\"" + Num(ph) +
         "\" fill=\"white\" stroke=\"none\"/>\n";
  // Grid and ticks.
  for (double t : ax.ticks) {
    const double x = c.XA(t);
    if (p.grid)
      out += "<line x1=\"" + Num(x) + "\" y1=\"" + Num(py) + "\" x2=\"" + Num(x) + "\" y2=\"" + Num(py + ph) +
             "\" stroke=\"#e4e4e4\" stroke-width=\"1\"/>\n";
    out += "<line x1=\"" + Num(x) + "\" y1=\"" + Num(py + ph) + "\" x2=\"" + Num(x) + "\" y2=\"" + Num(py + ph + 4) +
           "\" stroke=\"#333\" stroke-width=\"1\"/>\n";
    out += "<text x=\"" + Num(x) + "\" y=\"" + Num(py + ph + 16) + "\" font-size=\"" + Num(kFont) +
           "\" text-anchor=\"middle\">" + Escape(TickLabel(t, ax.step)) + "</text>\n";
  }
  for (double t : ay.ticks) {
    const double y = c.YA(t);
    if (p.grid)
      out += "<line x1=\"" + Num(px) + "\" y1=\"" + Num(y) + "\" x2=\"" + Num(px + pw) + "\" y2=\"" + Num(y) +
             "\" stroke=\"#e4e4e4\" stroke-width=\"1\"/>\n";
    out += "<line x1=\"" + Num(px - 4) + "\" y1=\"" + Num(y) + "\" x2=\"" + Num(px) + "\" y2=\"" + Num(y) +
           "\" stroke=\"#333\" stroke-width=\"1\"/>\n";
    const std::string label = ay.log ? "1e" + TickLabel(t, 1.0) : TickLabel(t, ay.step);
    out += "<text x=\"" + Num(px - 7) + "\" y=\"" + Num(y + 4) + "\" font-size=\"" + Num(kFont) +
           "\" text-anchor=\"end\">" + Escape(label) + "</text>\n";
  }

  // Data, clipped to the plot area.
  out += "<g clip-path=\"url(#clip" + std::to_string(clip_id) + ")\">\n";
  const std::vector<std::string>& palette = Palette();
  for (std::size_t i = 0; i < p.bands.size(); ++i) {
    const Band& b = p.bands[i];
    const std::string color = b.color.empty() ? palette[i % palette.size()] : b.color;
    // One polygon per run of drawable samples.
    std::size_t k = 0;
    while (k < b.x.size()) {
      std::vector<std::size_t> run;
      for (; k < b.x.size(); ++k) {
        const bool ok = Finite(c.X(b.x[k])) && Finite(c.Y(b.lower[k])) && Finite(c.Y(b.upper[k]));
        if (!ok) break;
        run.push_back(k);
      }
      ++k;
      if (run.size() < 2) continue;
      std::string pts;
      for (std::size_t r : run) pts += Num(c.X(b.x[r])) + "," + Num(c.Y(b.upper[r])) + " ";
      for (auto it = run.rbegin(); it != run.rend(); ++it) pts += Num(c.X(b.x[*it])) + "," + Num(c.Y(b.lower[*it])) + " ";
      out += "<polygon points=\"" + pts + "\" fill=\"" + Escape(color) + "\" fill-opacity=\"" + Num(b.opacity) +
             "\" stroke=\"none\"/>\n";
    }
  }
  for (std::size_t i = 0; i < p.lines.size(); ++i) {
    const Line& l = p.lines[i];
    const std::string color = l.color.empty() ? palette[i % palette.size()] : l.color;
    std::string style = "fill=\"none\" stroke=\"" + Escape(color) + "\" stroke-width=\"" + Num(l.width) +
                        "\" stroke-opacity=\"" + Num(l.opacity) + "\" stroke-linejoin=\"round\"";
    if (!l.dash.empty()) style += " stroke-dasharray=\"" + Escape(l.dash) + "\"";
    std::string pts;
    int count = 0;
    auto flush = [&] {
      if (count >= 2) out += "<polyline points=\"" + pts + "\" " + style + "/>\n";
      pts.clear();
      count = 0;
    };
    for (std::size_t k = 0; k < l.x.size(); ++k) {
      const double x = c.X(l.x[k]), y = c.Y(l.y[k]);
      if (!Finite(x) || !Finite(y)) {
        flush();
        continue;
      }
      pts += Num(x) + "," + Num(y) + " ";
      ++count;
    }
    flush();
    if (l.markers)
      for (std::size_t k = 0; k < l.x.size(); ++k) {
        const double x = c.X(l.x[k]), y = c.Y(l.y[k]);
        if (Finite(x) && Finite(y))
          out += "<circle cx=\"" + Num(x) + "\" cy=\"" + Num(y) + "\" r=\"" + Num(l.marker_radius) + "\" fill=\"" +
                 Escape(color) + "\" fill-opacity=\"" + Num(l.opacity) + "\"/>\n";
      }
  }
  for (double h : p.hlines) {
    const double y = c.Y(h);
    if (Finite(y))
      out += "<line x1=\"" + Num(px) + "\" y1=\"" + Num(y) + "\" x2=\"" + Num(px + pw) + "\" y2=\"" + Num(y) +
             "\" stroke=\"#777\" stroke-width=\"1\" stroke-dasharray=\"5 3\"/>\n";
  }
  for (double v : p.vlines) {
    const double x = c.X(v);
    if (Finite(x))
      out += "<line x1=\"" + Num(x) + "\" y1=\"" + Num(py) + "\" x2=\"" + Num(x) + "\" y2=\"" + Num(py + ph) +
             "\" stroke=\"#777\" stroke-width=\"1\" stroke-dasharray=\"5 3\"/>\n";
  }
  out += "</g>\n";

  // Frame, labels, title.
  out += "<rect x=\"" + Num(px) + "\" y=\"" + Num(py) + "\" width=\"" + Num(pw) + "\" height=\"" + Num(ph) +
         "\" fill=\"none\" stroke=\"#333\" stroke-width=\"1\"/>\n";
  if (!p.title.empty())
    out += "<text x=\"" + Num(px + pw / 2) + "\" y=\"" + Num(cy + 18) + "\" font-size=\"" + Num(kTitleFont) +
           "\" font-weight=\"bold\" text-anchor=\"middle\">" + Escape(p.title) + "</text>\n";
  if (!p.x_label.empty())
    out += "<text x=\"" + Num(px + pw / 2) + "\" y=\"" + Num(py + ph + 34) + "\" font-size=\"" + Num(kFont + 1) +
           "\" text-anchor=\"middle\">" + Escape(p.x_label) + "</text>\n";
  if (!p.y_label.empty()) {
    const double x = cx + 14, y = py + ph / 2;
    out += "<text x=\"" + Num(x) + "\" y=\"" + Num(y) + "\" font-size=\"" + Num(kFont + 1) +
           "\" text-anchor=\"middle\" transform=\"rotate(-90 " + Num(x) + " " + Num(y) + ")\">" + Escape(p.y_label) +
           "</text>\n";
  }

  // Legend.
  struct Entry {
    std::string label, color;
    bool band;
    std::string dash;
    double opacity;
  };
  std::vector<Entry> entries;
  for (std::size_t i = 0; i < p.bands.size(); ++i)
    if (!p.bands[i].label.empty())
      entries.push_back({p.bands[i].label, p.bands[i].color.empty() ? palette[i % palette.size()] : p.bands[i].color,
                         true, "", p.bands[i].opacity});
  for (std::size_t i = 0; i < p.lines.size(); ++i)
    if (!p.lines[i].label.empty())
      entries.push_back({p.lines[i].label, p.lines[i].color.empty() ? palette[i % palette.size()] : p.lines[i].color,
                         false, p.lines[i].dash, p.lines[i].opacity});
  if (p.legend && !entries.empty()) {
    std::size_t longest = 0;
    for (const Entry& e : entries) longest = std::max(longest, e.label.size());
    const double row = 15, w = 34 + 6.2 * static_cast<double>(longest), h = 8 + row * entries.size();
    auto origin = [&](Corner corner, double& lx, double& ly) {
      const bool right = corner == Corner::kTopRight || corner == Corner::kBottomRight;
      const bool top = corner == Corner::kTopRight || corner == Corner::kTopLeft;
      lx = right ? px + pw - w - 6 : px + 6;
      ly = top ? py + 6 : py + ph - h - 6;
    };
    Corner corner = p.legend_position;
    if (corner == Corner::kAuto) {
      // Count the line points and band spans the legend box would hide in each corner.
      std::size_t fewest = std::numeric_limits<std::size_t>::max();
      for (Corner candidate : {Corner::kTopRight, Corner::kTopLeft, Corner::kBottomRight, Corner::kBottomLeft}) {
        double lx = 0.0, ly = 0.0;
        origin(candidate, lx, ly);
        std::size_t hidden = 0;
        for (const Line& l : p.lines)
          for (std::size_t k = 0; k < l.x.size(); ++k) {
            const double x = c.X(l.x[k]), y = c.Y(l.y[k]);
            hidden += x >= lx && x <= lx + w && y >= ly && y <= ly + h;
          }
        for (const Band& b : p.bands)
          for (std::size_t k = 0; k < b.x.size(); ++k) {
            const double x = c.X(b.x[k]), y0 = c.Y(b.upper[k]), y1 = c.Y(b.lower[k]);
            hidden += 3 * (x >= lx && x <= lx + w && std::max(y0, y1) >= ly && std::min(y0, y1) <= ly + h);
          }
        if (hidden < fewest) {
          fewest = hidden;
          corner = candidate;
        }
      }
    }
    double lx = 0.0, ly = 0.0;
    origin(corner, lx, ly);
    out += "<rect x=\"" + Num(lx) + "\" y=\"" + Num(ly) + "\" width=\"" + Num(w) + "\" height=\"" + Num(h) +
           "\" fill=\"white\" fill-opacity=\"0.85\" stroke=\"#bbb\" stroke-width=\"1\"/>\n";
    for (std::size_t i = 0; i < entries.size(); ++i) {
      const Entry& e = entries[i];
      const double y = ly + 4 + row * (i + 0.5);
      if (e.band) {
        out += "<rect x=\"" + Num(lx + 6) + "\" y=\"" + Num(y - 5) + "\" width=\"20\" height=\"10\" fill=\"" +
               Escape(e.color) + "\" fill-opacity=\"" + Num(std::max(e.opacity, 0.2)) + "\"/>\n";
      } else {
        out += "<line x1=\"" + Num(lx + 6) + "\" y1=\"" + Num(y) + "\" x2=\"" + Num(lx + 26) + "\" y2=\"" + Num(y) +
               "\" stroke=\"" + Escape(e.color) + "\" stroke-width=\"2\" stroke-opacity=\"" +
               Num(std::max(e.opacity, 0.4)) + "\"" + (e.dash.empty() ? "" : " stroke-dasharray=\"" + Escape(e.dash) + "\"") +
               "/>\n";
      }
      out += "<text x=\"" + Num(lx + 31) + "\" y=\"" + Num(y + 4) + "\" font-size=\"" + Num(kFont) + "\">" +
             Escape(e.label) + "</text>\n";
    }
  }
  out += "</g>\n";
}

}  // namespace

const std::vector<std::string>& Palette() {
  static const std::vector<std::string> colors = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                                                  "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
  return colors;
}

std::vector<double> NiceTicks(double lo, double hi, int target) {
  if (!Finite(lo) || !Finite(hi)) return {0.0, 1.0};
  if (hi < lo) std::swap(lo, hi);
  if (hi == lo) {
    const double d = lo == 0.0 ? 1.0 : std::abs(lo) * 0.1;
    lo -= d;
    hi += d;
  }
  target = std::max(target, 2);
  const double raw = (hi - lo) / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double f : {1.0, 2.0, 5.0, 10.0}) {
    step = f * mag;
    if (step >= raw) break;
  }
  std::vector<double> ticks;
  const double first = std::floor(lo / step + 1e-9) * step;
  for (double v = first; v < hi + step * (1.0 - 1e-9); v += step) {
    ticks.push_back(std::abs(v) < step * 1e-9 ? 0.0 : v);
    if (ticks.size() > 1000) break;
  }
  if (ticks.size() < 2) ticks.push_back(first + step);
  return ticks;
}

std::string RenderSvg(const Figure& figure) {
  const int columns = std::max(1, figure.columns);
  const int n = static_cast<int>(figure.panels.size());
  const int rows = std::max(1, (n + columns - 1) / columns);
  const double top = figure.title.empty() ? 0.0 : kFigureTitle;
  const double width = columns * figure.panel_width, height = top + rows * figure.panel_height;
  std::string out;
  out += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  out += "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" + Num(width) + "\" height=\"" +
         Num(height) + "\" viewBox=\"0 0 " + Num(width) + " " + Num(height) +
         "\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">\n";
  out += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  if (!figure.title.empty())
    out += "<text x=\"" + Num(width / 2) + "\" y=\"21\" font-size=\"15\" font-weight=\"bold\" text-anchor=\"middle\">" +
           Escape(figure.title) + "</text>\n";
  for (int i = 0; i < n; ++i) {
    const int r = i / columns, c = i % columns;
    RenderPanel(figure.panels[i], c * figure.panel_width, top + r * figure.panel_height, figure.panel_width,
                figure.panel_height, i, out);
  }
  out += "</svg>\n";
  return out;
}

void WriteSvg(const Figure& figure, const std::string& path) {
  WriteFileAtomic(path, RenderSvg(figure), "plot file");
}

}  // namespace motif::plot
