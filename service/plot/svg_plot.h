#pragma once
/// A small, self-contained SVG line-plot writer (no dependencies beyond the standard library).
///
/// A Figure is a grid of Panels (`columns` per row, filled row by row). Each panel has its own
/// axes, ticks, labels, title and legend, and draws, in this order:
///   - bands:  shaded areas between lower(x) and upper(x) (e.g. μ ± 2σ tubes),
///   - lines:  polylines y(x), optionally dashed and/or with point markers,
///   - hlines / vlines: thin reference lines across the panel (e.g. a limit, a time mark).
///
/// Axis ranges default to the extent of everything drawn, padded by 4% and widened to the
/// enclosing "nice" ticks (1, 2, 5 × 10^k); set x_range / y_range to fix them. log_y gives a
/// base-10 y axis with decade ticks (points with y ≤ 0 are left out). NaN or infinite values
/// split a line (or band) into separate pieces, so gaps in data show as gaps.
///
/// Colours are any SVG colour ("#1f77b4", "crimson"); an empty colour takes the next entry
/// of Palette() for that panel (lines and bands count separately, so a band and a line with
/// the same index match). Entries with a non-empty label appear in the legend, drawn in the
/// corner of the panel that hides the fewest data points (or the one legend_position names).
///
/// Example:
///
///     motif::plot::Figure fig;
///     fig.title = "stack: aligned demonstrations";
///     fig.columns = 3;
///     motif::plot::Panel& p = fig.panels.emplace_back();
///     p.title = "x"; p.x_label = "normalised time"; p.y_label = "m";
///     p.bands.push_back({t, lo, hi, "", 0.25, "mu +/- 2 sigma"});   // x, lower, upper, colour, opacity, label
///     motif::plot::Line& mean = p.lines.emplace_back();
///     mean.x = t; mean.y = mu; mean.label = "mu";
///     motif::plot::WriteSvg(fig, "plot.svg");
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace motif::plot {

struct Line {
  std::vector<double> x, y;   ///< same length
  std::string color;          ///< empty: palette
  double width = 1.5;         ///< stroke width, px
  double opacity = 1.0;
  std::string dash;           ///< SVG dash array, e.g. "4 3"; empty: solid
  std::string label;          ///< legend text; empty: not in the legend
  bool markers = false;       ///< also draw a dot at every point
  double marker_radius = 2.5; ///< px
};

struct Band {
  std::vector<double> x, lower, upper;  ///< same length
  std::string color;                    ///< empty: palette
  double opacity = 0.25;                ///< fill opacity
  std::string label;                    ///< legend text; empty: not in the legend
};

/// Where the legend goes; kAuto picks the corner that covers the fewest drawn points.
enum class Corner { kAuto, kTopRight, kTopLeft, kBottomRight, kBottomLeft };

struct Panel {
  std::string title, x_label, y_label;
  std::vector<Band> bands;
  std::vector<Line> lines;
  std::vector<double> hlines, vlines;  ///< reference lines (grey, dashed) at these y / x
  std::optional<std::pair<double, double>> x_range, y_range;  ///< fixed axis ranges
  bool log_y = false;
  bool grid = true;                    ///< light grid lines at the ticks
  bool legend = true;
  Corner legend_position = Corner::kAuto;
};

struct Figure {
  std::string title;          ///< drawn above all panels (empty: none)
  int columns = 1;            ///< panels per row, ≥ 1
  double panel_width = 420;   ///< px, per panel including its axes and labels
  double panel_height = 280;  ///< px
  std::vector<Panel> panels;
};

/// Default colours (ten well-separated hues).
const std::vector<std::string>& Palette();

/// Ticks covering [lo, hi] at a step of 1, 2 or 5 × 10^k, about `target` of them; the first
/// tick ≤ lo and the last ≥ hi. lo == hi gives the ticks around that single value.
std::vector<double> NiceTicks(double lo, double hi, int target = 5);

/// The SVG document of a figure (UTF-8 text). Throws std::invalid_argument if a line's or
/// band's arrays differ in length.
std::string RenderSvg(const Figure& figure);

/// Writes RenderSvg(figure) to `path`; throws motif::InputError if the file cannot be written.
void WriteSvg(const Figure& figure, const std::string& path);

}  // namespace motif::plot
