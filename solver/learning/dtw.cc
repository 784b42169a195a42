#include "solver/learning/dtw.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace motif::learning {

DtwResult Dtw(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double band, const Eigen::VectorXd& weights,
              double step_penalty) {
  const int ta = static_cast<int>(a.rows()), tb = static_cast<int>(b.rows());
  const int d = static_cast<int>(a.cols());
  if (ta < 1 || tb < 1 || b.cols() != d || (weights.size() != 0 && weights.size() != d))
    throw std::invalid_argument("Dtw: series must be non-empty with equal column counts (and matching weights)");
  const Eigen::VectorXd w = weights.size() ? Eigen::VectorXd(weights.array().square()) : Eigen::VectorXd::Ones(d);

  // Band: row i may use columns [lo[i], hi[i]].
  const double slope = ta > 1 ? static_cast<double>(tb - 1) / (ta - 1) : 0.0;
  const double half = std::max(band * std::max(ta, tb), slope + 1.0);
  std::vector<int> lo(ta), hi(ta), offset(ta + 1, 0);
  for (int i = 0; i < ta; ++i) {
    const double c = ta > 1 ? i * slope : 0.0;
    lo[i] = std::max(0, static_cast<int>(std::ceil(c - half)));
    hi[i] = std::min(tb - 1, static_cast<int>(std::floor(c + half)));
    if (i == 0) lo[i] = 0;
    if (i == ta - 1) hi[i] = tb - 1;
    offset[i + 1] = offset[i] + (hi[i] - lo[i] + 1);
  }
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> D(offset[ta], kInf);
  auto at = [&](int i, int j) -> double {
    if (i < 0 || j < 0 || j < lo[i] || j > hi[i]) return kInf;
    return D[offset[i] + j - lo[i]];
  };
  // Transposed copies make the inner distance loop contiguous.
  const Eigen::MatrixXd at_ = a.transpose(), bt = b.transpose();
  for (int i = 0; i < ta; ++i) {
    for (int j = lo[i]; j <= hi[i]; ++j) {
      double c = 0.0;
      for (int k = 0; k < d; ++k) {
        const double e = at_(k, i) - bt(k, j);
        c += w[k] * e * e;
      }
      double best = 0.0;
      if (i > 0 || j > 0) best = std::min({at(i - 1, j) + step_penalty, at(i, j - 1) + step_penalty, at(i - 1, j - 1)});
      D[offset[i] + j - lo[i]] = c + best;
    }
  }
  DtwResult result;
  result.cost = at(ta - 1, tb - 1);
  // Backtrack from the end, preferring the diagonal on ties.
  int i = ta - 1, j = tb - 1;
  result.path.emplace_back(i, j);
  while (i > 0 || j > 0) {
    const double diag = at(i - 1, j - 1), up = at(i - 1, j) + step_penalty, left = at(i, j - 1) + step_penalty;
    if (diag <= up && diag <= left) {
      --i;
      --j;
    } else if (up <= left) {
      --i;
    } else {
      --j;
    }
    result.path.emplace_back(i, j);
  }
  std::reverse(result.path.begin(), result.path.end());
  return result;
}

namespace {

// Series m warped onto the reference: mean of matched samples per reference index, and the
// mean normalised time of those samples.
void Warp(const Eigen::MatrixXd& s, const DtwResult& r, int length, Eigen::MatrixXd& out, Eigen::VectorXd& phase) {
  out = Eigen::MatrixXd::Zero(length, s.cols());
  phase = Eigen::VectorXd::Zero(length);
  Eigen::VectorXd count = Eigen::VectorXd::Zero(length);
  const double scale = s.rows() > 1 ? 1.0 / static_cast<double>(s.rows() - 1) : 0.0;
  for (const auto& [i, j] : r.path) {
    out.row(j) += s.row(i);
    phase[j] += i * scale;
    count[j] += 1.0;
  }
  for (int j = 0; j < length; ++j) {
    out.row(j) /= count[j];
    phase[j] /= count[j];
  }
}

}  // namespace

Alignment AlignSeries(const std::vector<Eigen::MatrixXd>& series, const AlignOptions& options) {
  if (series.empty()) throw std::invalid_argument("AlignSeries: no series");
  const int m = static_cast<int>(series.size());
  const int d = static_cast<int>(series.front().cols());
  for (const Eigen::MatrixXd& s : series)
    if (s.cols() != d || s.rows() < 2) throw std::invalid_argument("AlignSeries: series need ≥ 2 rows and equal columns");

  Eigen::VectorXd weights = options.weights;
  if (weights.size() == 0) {
    Eigen::VectorXd sum = Eigen::VectorXd::Zero(d), sq = Eigen::VectorXd::Zero(d);
    double n = 0.0;
    for (const Eigen::MatrixXd& s : series) {
      sum += s.colwise().sum().transpose();
      sq += s.array().square().colwise().sum().matrix().transpose();
      n += static_cast<double>(s.rows());
    }
    weights.resize(d);
    for (int k = 0; k < d; ++k) {
      const double var = std::max(0.0, sq[k] / n - (sum[k] / n) * (sum[k] / n));
      weights[k] = var > 1e-24 ? 1.0 / std::sqrt(var) : 1.0;
    }
  }

  Alignment out;
  // Medoid: least total DTW cost to all others.
  Eigen::MatrixXd cost = Eigen::MatrixXd::Zero(m, m);
  for (int a = 0; a < m; ++a)
    for (int b = a + 1; b < m; ++b) cost(a, b) = cost(b, a) = Dtw(series[a], series[b], options.band, weights, options.step_penalty).cost;
  Eigen::VectorXd total = cost.rowwise().sum();
  total.minCoeff(&out.medoid);
  out.reference = series[out.medoid];

  const int length = static_cast<int>(out.reference.rows());
  std::vector<DtwResult> paths(m);
  std::vector<Eigen::VectorXd> phases(m);
  out.aligned.resize(m);
  for (int round = 0;; ++round) {
    for (int k = 0; k < m; ++k) {
      paths[k] = Dtw(series[k], out.reference, options.band, weights, options.step_penalty);
      Warp(series[k], paths[k], length, out.aligned[k], phases[k]);
    }
    if (round >= options.average_iterations) break;
    Eigen::MatrixXd average = Eigen::MatrixXd::Zero(length, d);
    for (const Eigen::MatrixXd& a : out.aligned) average += a;
    out.reference = average / m;
  }
  out.cost.resize(m);
  for (int k = 0; k < m; ++k) out.cost[k] = paths[k].cost;
  out.phase = Eigen::VectorXd::Zero(length);
  for (const Eigen::VectorXd& p : phases) out.phase += p;
  out.phase /= m;
  // Rounding can leave a tiny decrease; the map is monotone by construction otherwise.
  for (int j = 1; j < length; ++j) out.phase[j] = std::max(out.phase[j], out.phase[j - 1]);
  out.phase[0] = 0.0;
  out.phase[length - 1] = 1.0;
  return out;
}

std::vector<Eigen::MatrixXd> Resample(const Alignment& alignment, int steps) {
  if (steps < 2) throw std::invalid_argument("Resample: need at least 2 steps");
  std::vector<double> phases(steps);
  for (int k = 0; k < steps; ++k) phases[k] = static_cast<double>(k) / (steps - 1);
  return Resample(alignment, phases);
}

std::vector<Eigen::MatrixXd> Resample(const Alignment& alignment, const std::vector<double>& phases) {
  const int steps = static_cast<int>(phases.size());
  const Eigen::VectorXd& phase = alignment.phase;
  const int length = static_cast<int>(phase.size());
  // For each step: the reference sample interval [j, j+1] and the fraction in it.
  std::vector<int> index(steps);
  std::vector<double> frac(steps);
  for (int k = 0; k < steps; ++k) {
    const double s = phases[k];
    const int j = static_cast<int>(std::upper_bound(phase.data(), phase.data() + length, s) - phase.data()) - 1;
    if (j >= length - 1) {
      index[k] = length - 2;
      frac[k] = 1.0;
      continue;
    }
    const int jj = std::max(j, 0);
    const double span = phase[jj + 1] - phase[jj];
    index[k] = jj;
    frac[k] = span > 0.0 ? std::clamp((s - phase[jj]) / span, 0.0, 1.0) : 0.0;
  }
  std::vector<Eigen::MatrixXd> out;
  out.reserve(alignment.aligned.size());
  for (const Eigen::MatrixXd& a : alignment.aligned) {
    Eigen::MatrixXd r(steps, a.cols());
    for (int k = 0; k < steps; ++k) r.row(k) = (1.0 - frac[k]) * a.row(index[k]) + frac[k] * a.row(index[k] + 1);
    out.push_back(std::move(r));
  }
  return out;
}

Eigen::VectorXd Interpolate(const std::vector<double>& t, const Eigen::MatrixXd& x, double query) {
  const int n = static_cast<int>(t.size());
  if (n == 1 || query <= t.front()) return x.row(0).transpose();
  if (query >= t.back()) return x.row(n - 1).transpose();
  const int i = static_cast<int>(std::upper_bound(t.begin(), t.end(), query) - t.begin()) - 1;
  const double a = (query - t[i]) / (t[i + 1] - t[i]);
  return ((1.0 - a) * x.row(i) + a * x.row(i + 1)).transpose();
}

}  // namespace motif::learning
