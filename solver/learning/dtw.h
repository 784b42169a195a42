#pragma once
/// Dynamic time warping and time normalisation of demonstrations.
///
/// Dtw(a, b): a is Ta×d, b is Tb×d (one sample per row). A warping path is a sequence of
/// index pairs (i_k, j_k) from (0, 0) to (Ta−1, Tb−1) with steps (1,0), (0,1) or (1,1); DTW
/// finds the path minimising the cost
///
///     C = Σ_k ‖W (a_{i_k} − b_{j_k})‖²        (W = diag(weights), 1 if none are given)
///
/// by the recursion D(i,j) = c(i,j) + min(D(i−1,j) + λ, D(i,j−1) + λ, D(i−1,j−1)), where the
/// step penalty λ ≥ 0 (0: classic DTW) adds λ to C per non-diagonal step, so that the path
/// leaves the diagonal only where that buys more than λ of distance. The Sakoe–Chiba
/// band keeps the path near the diagonal of the (Ta, Tb) rectangle: cell (i, j) is allowed
/// only if |j − i·(Tb−1)/(Ta−1)| ≤ w with w = max(band·max(Ta, Tb), (Tb−1)/(Ta−1) + 1)
/// samples (the second term keeps the band connected). Cost O(Ta·w·d), memory O(Ta·w).
///
/// AlignSeries(series): time-normalises M series against a reference. The reference is the
/// medoid (the series with the least total DTW cost to all others) and, with
/// `average_iterations` > 0, is then replaced that many times by the average of all series
/// aligned to it (DTW barycentre averaging). Series m aligned to the reference is, at each
/// reference sample j, the mean of the samples of m matched to j. The phase of reference
/// sample j is the mean over series of the normalised time i/(T_m−1) of the matched samples:
/// a non-decreasing map from reference samples to [0, 1] that reflects the average timing
/// of the demonstrations rather than the reference's own. Resample() interpolates the
/// aligned series at N equally spaced phases.
#include <Eigen/Core>

#include <utility>
#include <vector>

namespace motif::learning {

struct DtwResult {
  double cost = 0.0;                          ///< C of the optimal path
  std::vector<std::pair<int, int>> path;      ///< (i, j) pairs, from (0,0) to (Ta−1, Tb−1)
};

/// Optimal warping path between a (Ta×d) and b (Tb×d) within a band (fraction of the longer
/// length, ≥ 0). `weights` (size d) scales the dimensions; empty means all 1.
/// Precondition: Ta, Tb ≥ 1 and equal column counts (checked, std::invalid_argument).
DtwResult Dtw(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double band = 0.1,
              const Eigen::VectorXd& weights = Eigen::VectorXd(), double step_penalty = 0.0);

struct AlignOptions {
  double band = 0.1;           ///< Sakoe–Chiba band, fraction of the longer series
  int average_iterations = 2;  ///< DTW barycentre averaging rounds after the medoid (0: medoid only)
  double step_penalty = 0.0;   ///< added to C for every (1,0) or (0,1) step (see Dtw)
  /// Per-dimension weights of the DTW distance; empty: 1 / (standard deviation of that
  /// dimension over all samples of all series), so that metres and radians compare.
  Eigen::VectorXd weights;
};

struct Alignment {
  int medoid = -1;                      ///< index of the medoid series
  Eigen::MatrixXd reference;            ///< R×d final reference
  std::vector<Eigen::MatrixXd> aligned; ///< per series, R×d: the series at the reference samples
  Eigen::VectorXd phase;                ///< R, non-decreasing, phase[0] = 0, phase[R−1] = 1
  std::vector<double> cost;             ///< per series, DTW cost against the final reference
};

/// Aligns M ≥ 1 series (each T_m×d, T_m ≥ 2) to a common reference (see above).
/// Precondition: same column count (std::invalid_argument otherwise).
Alignment AlignSeries(const std::vector<Eigen::MatrixXd>& series, const AlignOptions& options = {});

/// The aligned series at N ≥ 2 phases s_k = k/(N−1): each N×d, linear interpolation over the
/// alignment's phase (where reference samples share a phase, the last of them is used).
std::vector<Eigen::MatrixXd> Resample(const Alignment& alignment, int steps);
/// Same at given phases (each in [0, 1]): each result is phases.size()×d.
std::vector<Eigen::MatrixXd> Resample(const Alignment& alignment, const std::vector<double>& phases);

/// Linear interpolation of a series x (T×d) given at strictly increasing times t (size T) at
/// time `query` (clamped into [t.front(), t.back()]).
Eigen::VectorXd Interpolate(const std::vector<double>& t, const Eigen::MatrixXd& x, double query);

}  // namespace motif::learning
