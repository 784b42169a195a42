// The SVG plot writer used by motif learn --plot (service/plot/svg_plot.h).
#include "model/error.h"
#include "service/plot/svg_plot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace motif::plot {
namespace {

Line MakeLine(std::vector<double> x, std::vector<double> y, std::string label = "") {
  Line l;
  l.x = std::move(x);
  l.y = std::move(y);
  l.label = std::move(label);
  return l;
}

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

TEST(SvgPlot, NiceTicksCoverTheRangeWithRoundSteps) {
  const std::vector<double> t = NiceTicks(0.013, 0.87, 5);
  ASSERT_GE(t.size(), 3u);
  EXPECT_LE(t.front(), 0.013);
  EXPECT_GE(t.back(), 0.87);
  const double step = t[1] - t[0];
  EXPECT_NEAR(step, 0.2, 1e-12);
  for (std::size_t i = 1; i < t.size(); ++i) EXPECT_NEAR(t[i] - t[i - 1], step, 1e-12);
  EXPECT_EQ(NiceTicks(-1.0, 1.0, 4), (std::vector<double>{-1.0, -0.5, 0.0, 0.5, 1.0}));
  EXPECT_GE(NiceTicks(3.0, 3.0).size(), 2u);
}

TEST(SvgPlot, RendersPanelsBandsLinesLegendAndGaps) {
  Figure fig;
  fig.title = "demo & test <1>";
  fig.columns = 2;
  Panel& a = fig.panels.emplace_back();
  a.title = "position";
  a.x_label = "time (s)";
  a.y_label = "m";
  std::vector<double> x, y, lo, hi;
  for (int i = 0; i <= 50; ++i) {
    x.push_back(i / 50.0);
    y.push_back(std::sin(6.0 * i / 50.0));
    lo.push_back(y.back() - 0.2);
    hi.push_back(y.back() + 0.2);
  }
  a.bands.push_back({x, lo, hi, "", 0.3, "band"});
  a.lines.push_back(MakeLine(x, y, "mean"));
  std::vector<double> gappy = y;
  gappy[25] = std::numeric_limits<double>::quiet_NaN();
  Line dashed = MakeLine(x, gappy);
  dashed.color = "#00ff00";
  dashed.dash = "4 2";
  dashed.markers = true;
  a.lines.push_back(dashed);
  a.hlines = {0.5};
  Panel& b = fig.panels.emplace_back();
  b.title = "cost";
  b.log_y = true;
  b.lines.push_back(MakeLine({0, 1, 2, 3}, {100.0, 10.0, 0.5, -1.0}, "cost"));
  const std::string svg = RenderSvg(fig);
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_NE(svg.find("demo &amp; test &lt;1&gt;"), std::string::npos);
  EXPECT_EQ(Count(svg, "<g>"), 2);
  EXPECT_EQ(Count(svg, "<g"), Count(svg, "</g>"));
  EXPECT_EQ(Count(svg, "<polygon"), 1);
  // mean + the gappy line split in two + the log panel's line (the y ≤ 0 point dropped).
  EXPECT_EQ(Count(svg, "<polyline"), 4);
  EXPECT_EQ(Count(svg, "<circle"), 50);
  EXPECT_NE(svg.find("stroke-dasharray=\"4 2\""), std::string::npos);
  EXPECT_NE(svg.find(">band</text>"), std::string::npos);
  EXPECT_NE(svg.find(">mean</text>"), std::string::npos);
  EXPECT_NE(svg.find(">1e2</text>"), std::string::npos);
  EXPECT_NE(svg.find(">time (s)</text>"), std::string::npos);
  EXPECT_NE(svg.find("width=\"840.00\""), std::string::npos);  // two 420 px panels side by side
}

TEST(SvgPlot, FixedRangesAndErrors) {
  Figure fig;
  Panel& p = fig.panels.emplace_back();
  p.x_range = std::make_pair(0.0, 10.0);
  p.y_range = std::make_pair(-1.0, 1.0);
  p.lines.push_back(MakeLine({0, 5, 10}, {0, 2, 0}));
  const std::string svg = RenderSvg(fig);
  EXPECT_NE(svg.find(">10</text>"), std::string::npos);
  EXPECT_EQ(svg.find(">2.0</text>"), std::string::npos);  // the range is not widened to the data
  p.lines.push_back(MakeLine({0, 1}, {0}));
  EXPECT_THROW(RenderSvg(fig), std::invalid_argument);
  fig.panels[0].lines.pop_back();
  EXPECT_THROW(WriteSvg(fig, "/nonexistent/dir/plot.svg"), motif::InputError);
}

}  // namespace
}  // namespace motif::plot
