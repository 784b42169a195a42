#include "solver/learning/learn.h"

#include "model/error.h"
#include "solver/learning/gmr.h"

#include <algorithm>
#include <cmath>

namespace motif::learning {
namespace {

void CheckOptions(const LearnOptions& o) {
  if (o.steps < 2) throw InputError("--steps: expected at least 2, got " + std::to_string(o.steps));
  if (o.components < 0) throw InputError("--components: expected ≥ 1 (or 0 for BIC), got " + std::to_string(o.components));
  if (o.components == 0 && o.max_components < 1)
    throw InputError("--max-components: expected ≥ 1, got " + std::to_string(o.max_components));
  if (o.max_samples < 2) throw InputError("max_samples: expected ≥ 2");
  if (!(o.align.band > 0.0)) throw InputError("--band: expected a positive fraction");
}

// The trajectory resampled uniformly in its own time to `samples` rows.
Eigen::MatrixXd Uniform(const TaskTrajectory& tr, int samples) {
  Eigen::MatrixXd out(samples, tr.x.cols());
  const double t0 = tr.t.front(), span = tr.t.back() - tr.t.front();
  for (int i = 0; i < samples; ++i)
    out.row(i) = Interpolate(tr.t, tr.x, t0 + span * i / (samples - 1)).transpose();
  return out;
}

}  // namespace

Eigen::VectorXd GroupWeights(const std::vector<Eigen::MatrixXd>& series, const TaskSpace& space) {
  const int d = space.dim();
  Eigen::VectorXd w = Eigen::VectorXd::Ones(d);
  auto pooled = [&](int first, int count) {
    double sq = 0.0, n = 0.0;
    Eigen::VectorXd mean = Eigen::VectorXd::Zero(count);
    for (const Eigen::MatrixXd& s : series) {
      mean += s.middleCols(first, count).colwise().sum().transpose();
      n += static_cast<double>(s.rows());
    }
    mean /= n;
    for (const Eigen::MatrixXd& s : series) sq += (s.middleCols(first, count).rowwise() - mean.transpose()).squaredNorm();
    const double sd = std::sqrt(sq / (n * count));
    w.segment(first, count).setConstant(sd > 1e-12 ? 1.0 / sd : 1.0);
  };
  pooled(0, 3);
  if (space.polar) pooled(3, 2);
  return w;
}

std::vector<Demonstration> PrepareDemonstrations(const DemonstrationSet& set, const TaskSpace& space,
                                                 const LearnOptions& options, bool* segmented) {
  set.RequireObject(space.l1, "--l1");
  if (!space.l2.empty()) set.RequireObject(space.l2, "--l2");
  if (!space.l2.empty() && space.l1 == space.l2)
    throw InputError("--l2: '" + space.l2 + "' is L1 as well; expected two different objects");
  std::vector<Demonstration> demos = set.demos;
  const bool continuous = !set.has_demo_column || set.demos.size() == 1;
  if (segmented) *segmented = continuous;
  if (continuous) {
    std::vector<std::string> objects = {space.l1};
    if (!space.l2.empty()) objects.push_back(space.l2);
    demos = SegmentRecording(set.demos.front(), objects, options.segmentation);
  }
  if (static_cast<int>(demos.size()) < options.min_demos) {
    std::string what;
    if (!continuous) {
      what = "found " + std::to_string(demos.size()) + " demonstration(s)";
    } else {
      what = set.has_demo_column ? "the single demo '" + set.demos.front().label + "'" : std::string("the recording");
      what += " holds " + std::to_string(demos.size()) + " movement(s) of '" + space.l1 + "'";
    }
    throw InputError(set.source + ": " + what + "; learning needs at least " + std::to_string(options.min_demos) +
                     " demonstrations");
  }
  return demos;
}

LearnResult LearnFromTrajectories(std::vector<TaskTrajectory> projected, const TaskSpace& space,
                                  const LearnOptions& options, const std::string& source) {
  CheckOptions(options);
  const int m = static_cast<int>(projected.size());
  if (m < options.min_demos)
    throw InputError(source + ": found " + std::to_string(m) + " demonstration(s); learning needs at least " +
                     std::to_string(options.min_demos));
  const int d = space.dim();
  LearnResult result;
  std::vector<Eigen::MatrixXd> series;
  series.reserve(m);
  double duration = 0.0;
  for (const TaskTrajectory& tr : projected) {
    if (tr.size() < 2 || tr.x.cols() != d)
      throw InputError(source + ": demo '" + tr.label + "' has " + std::to_string(tr.size()) +
                       " samples; expected at least 2");
    series.push_back(Uniform(tr, std::min(tr.size(), options.max_samples)));
    duration += tr.duration();
  }
  AlignOptions align = options.align;
  if (align.weights.size() == 0) align.weights = GroupWeights(series, space);
  const Alignment alignment = AlignSeries(series, align);
  result.medoid = alignment.medoid;
  result.aligned = Resample(alignment, options.steps);

  const int n = options.steps;
  Primitive& p = result.primitive;
  p.name = options.name;
  p.task = space;
  p.duration = duration / m;
  p.demos = m;
  p.time.resize(n);
  for (int k = 0; k < n; ++k) p.time[k] = static_cast<double>(k) / (n - 1);

  Eigen::MatrixXd data(m * n, d + 1);
  for (int j = 0; j < m; ++j)
    for (int k = 0; k < n; ++k) {
      data(j * n + k, 0) = p.time[k];
      data.block(j * n + k, 1, 1, d) = result.aligned[j].row(k);
    }
  GmmOptions gmm_options = options.gmm;
  if (gmm_options.kmeans_scale.size() == 0) {
    gmm_options.kmeans_scale = Eigen::VectorXd::Ones(d + 1);
    gmm_options.kmeans_scale[0] = options.kmeans_time_scale;
  }
  if (options.components > 0) {
    if (options.components > data.rows())
      throw InputError("--components: " + std::to_string(options.components) + " is more than the " +
                       std::to_string(data.rows()) + " data points");
    p.gmm = FitGmm(data, options.components, gmm_options).gmm;
  } else {
    GmmSelection sel = SelectGmm(data, 1, options.max_components, gmm_options);
    p.gmm = std::move(sel.best.gmm);
    p.bic_components = sel.tried;
    p.bic_values = sel.bic;
  }
  const GmrTrajectory g = Regress(p.gmm, p.time);
  p.mean = g.mean;
  p.covariance = g.covariance;
  result.projected = std::move(projected);
  return result;
}

LearnResult Learn(const DemonstrationSet& set, const TaskSpace& space, const LearnOptions& options) {
  CheckOptions(options);
  bool segmented = false;
  const std::vector<Demonstration> demos = PrepareDemonstrations(set, space, options, &segmented);
  LearnResult r = LearnFromTrajectories(ProjectDemonstrations(demos, space, set.source), space, options, set.source);
  r.segmented = segmented;
  return r;
}

}  // namespace motif::learning
