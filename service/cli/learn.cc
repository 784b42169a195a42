// motif learn: a movement primitive (GMM/GMR statistics in L1-in-L2 task space) from demonstrations.
#include "model/error.h"
#include "service/cli/command.h"
#include "service/plot/svg_plot.h"
#include "solver/learning/learn.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

namespace motif::cli {
namespace {

using namespace motif::learning;

struct LearnCliOptions {
  std::string demos;
  std::string l1, l2;
  std::string output;
  std::string plot;
  std::string name;
  std::string polar = "auto";
  std::string axis = "auto";
  std::string scene;           // declares L2's symmetry (task frame)
  std::string l2_symmetry;     // overrides the scene's
  int components = 0;
  int max_components = 20;
  int steps = 100;
};

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

plot::Figure PrimitiveFigure(const LearnResult& r) {
  const Primitive& p = r.primitive;
  plot::Figure fig;
  const std::string frame = p.task.l2.empty() ? "world" : p.task.l2;
  fig.title = "primitive '" + p.name + "': " + p.task.l1 + " in " + frame + ", " + std::to_string(p.demos) +
              " demonstrations, " + std::to_string(p.gmm.components()) + " Gaussians";
  fig.columns = 3;
  fig.panel_width = 400;
  fig.panel_height = 290;
  const Eigen::MatrixXd sd = p.StandardDeviation();
  const std::vector<std::string> names = p.task.ComponentNames();
  for (int c = 0; c < p.dim(); ++c) {
    plot::Panel& panel = fig.panels.emplace_back();
    const bool angle = c >= 3;
    panel.title = names[c] + (angle ? " (polar, " + p.task.AxisName() + " axis of " + p.task.l1 + ")" : "");
    char duration[64];
    std::snprintf(duration, sizeof duration, "normalised time s (mean duration %.2f s)", p.duration);
    panel.x_label = duration;
    panel.y_label = angle ? "rad" : "m";
    plot::Band band;
    band.x = p.time;
    for (int k = 0; k < p.steps(); ++k) {
      band.lower.push_back(p.mean(k, c) - 2.0 * sd(k, c));
      band.upper.push_back(p.mean(k, c) + 2.0 * sd(k, c));
    }
    band.color = "#1f77b4";
    band.opacity = 0.25;
    band.label = "mu +/- 2 sigma";
    panel.bands.push_back(band);
    for (std::size_t m = 0; m < r.aligned.size(); ++m) {
      plot::Line demo;
      demo.x = p.time;
      for (int k = 0; k < p.steps(); ++k) demo.y.push_back(r.aligned[m](k, c));
      demo.color = "#555555";
      demo.width = 0.8;
      demo.opacity = 0.55;
      if (m == 0) demo.label = "aligned demos";
      panel.lines.push_back(demo);
    }
    plot::Line mean;
    mean.x = p.time;
    for (int k = 0; k < p.steps(); ++k) mean.y.push_back(p.mean(k, c));
    mean.color = "#d62728";
    mean.width = 2.0;
    mean.label = "mu (GMR)";
    panel.lines.push_back(mean);
  }
  return fig;
}

int RunLearn(const LearnCliOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!o.plot.empty() && !EndsWith(o.plot, ".svg"))
    throw InputError("--plot: expected a file name ending in .svg, got '" + o.plot + "'");
  if (o.polar != "auto" && o.polar != "on" && o.polar != "off")
    throw InputError("--polar: expected auto, on or off, got '" + o.polar + "'");
  if (o.axis != "auto" && o.axis != "x" && o.axis != "y" && o.axis != "z")
    throw InputError("--axis: expected auto, x, y or z, got '" + o.axis + "'");

  const DemonstrationSet set = LoadDemonstrations(o.demos);
  LearnOptions options;
  options.steps = o.steps;
  options.components = o.components;
  options.max_components = o.max_components;
  options.name = o.name.empty() ? std::filesystem::path(o.output).stem().string() : o.name;

  TaskSpace space;
  space.l1 = o.l1;
  space.l2 = o.l2;
  bool segmented = false;
  const std::vector<Demonstration> demos = PrepareDemonstrations(set, space, options, &segmented);
  if (o.polar == "auto" && o.axis == "auto") {
    space = ChooseTaskSpace(demos, o.l1, o.l2, set.source);
  } else {
    space.polar = o.polar == "on" || (o.polar == "auto" && o.axis != "auto");
    if (space.polar) {
      if (o.axis == "auto") space.axis = ChooseTaskSpace(demos, o.l1, o.l2, set.source, -1.0).axis;
      else space.axis = o.axis == "x" ? 0 : o.axis == "y" ? 1 : 2;
    }
  }
  // L2's task frame follows its declared symmetry (solver/learning/task_space.h).
  if (!o.scene.empty() && !o.l2.empty()) {
    const Scene scene = LoadScene(o.scene);
    const auto it = std::find_if(scene.objects.begin(), scene.objects.end(), [&](const SceneObject& so) { return so.name == o.l2; });
    if (it == scene.objects.end()) throw InputError("--scene: '" + o.scene + "' has no object '" + o.l2 + "' (--l2)");
    space.l2_symmetry = it->symmetry;
  }
  if (!o.l2_symmetry.empty()) space.l2_symmetry = ParseSymmetry(o.l2_symmetry, "--l2-symmetry");
  LearnResult r = LearnFromTrajectories(ProjectDemonstrations(demos, space, set.source), space, options, set.source);
  r.segmented = segmented;
  SavePrimitive(r.primitive, o.output);
  if (!o.plot.empty()) plot::WriteSvg(PrimitiveFigure(r), o.plot);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

  const Primitive& p = r.primitive;
  std::string comps;
  for (const std::string& c : p.task.ComponentNames()) comps += (comps.empty() ? "" : ", ") + c;
  std::printf("learnt primitive '%s' from %d demonstration%s%s of '%s' in %s\n", p.name.c_str(), p.demos,
              p.demos == 1 ? "" : "s", segmented ? " (segmented from one recording)" : "", p.task.l1.c_str(),
              p.task.l2.empty() ? "world coordinates" : ("the frame of '" + p.task.l2 + "'").c_str());
  std::printf("  task components: %s%s\n", comps.c_str(),
              p.task.polar ? (" (polar angles of the " + p.task.AxisName() + " axis)").c_str() : "");
  std::printf("  duration %.3f s (mean), %d steps, %d Gaussians%s\n", p.duration, p.steps(), p.gmm.components(),
              p.bic_components.empty() ? " (given)" : " (by BIC)");
  const Eigen::MatrixXd sd = p.StandardDeviation();
  std::printf("  sigma per component: min / max over time:");
  for (int c = 0; c < p.dim(); ++c) std::printf(" %s %.4g/%.4g", p.task.ComponentNames()[c].c_str(), sd.col(c).minCoeff(),
                                                sd.col(c).maxCoeff());
  std::printf("\n  wrote %s%s%s (%.0f ms)\n", o.output.c_str(), o.plot.empty() ? "" : " and ", o.plot.c_str(), ms);
  return 0;
}

Runner Setup(CLI::App& app) {
  auto o = std::make_shared<LearnCliOptions>();
  app.add_option("demos", o->demos, "demonstration CSV: demo,t,object,px,py,pz,qw,qx,qy,qz (header required)")
      ->required();
  app.add_option("--l1", o->l1, "linked object L1: the moved object")->required();
  app.add_option("--l2", o->l2, "linked object L2: the reference object (omit for world coordinates)");
  app.add_option("-o,--output", o->output, "primitive JSON file to write")->required();
  app.add_option("--components", o->components, "number of Gaussians (default: chosen by BIC)")
      ->check(CLI::PositiveNumber);
  app.add_option("--max-components", o->max_components, "upper end of the BIC search (default 20)")
      ->check(CLI::PositiveNumber);
  app.add_option("--steps", o->steps, "time steps N of the primitive (default 100)")->check(CLI::Range(2, 100000));
  app.add_option("--plot", o->plot, "also write an SVG plot of the aligned demonstrations and the mu +/- 2 sigma tube");
  app.add_option("--name", o->name, "primitive name (default: the output file's stem)");
  app.add_option("--polar", o->polar,
                 "polar angles of an axis of L1 as extra task components: auto (if L1 turns by > 20 deg), on, off");
  app.add_option("--axis", o->axis, "axis of L1 for the polar angles: auto, x, y or z");
  app.add_option("--scene", o->scene, "scene of the demonstrations: L2's declared symmetry sets the task frame");
  app.add_option("--l2-symmetry", o->l2_symmetry, "task frame of L2: none, axial or spherical (overrides --scene)");
  return [o] { return RunLearn(*o); };
}

MOTIF_COMMAND("learn", "learn a movement primitive (DTW, GMM, GMR) from demonstrations of object movements", Setup);

}  // namespace
}  // namespace motif::cli
