#pragma once
/// Learning a movement primitive from demonstrations (paper §II-A), end to end:
///
///   1. demonstrations: a file with several demos is used as is; a continuous recording (no
///      demo column, or a single demo) is segmented by motion (segmentation.h);
///   2. task space: each demonstration is projected into L1-in-L2 coordinates (task_space.h);
///   3. each projection is resampled uniformly in its own time to min(T_m, max_samples)
///      samples, then all are time-normalised by DTW against a reference (dtw.h) and
///      resampled at N phases s_k = k/(N−1). The DTW distance weighs the task components by
///      group (GroupWeights): one scale for the three positions, one for the two angles, so
///      that a component that hardly moves (and varies only across demonstrations) does not
///      drive the alignment;
///   4. a Gaussian mixture is fitted by EM to the M·N points (s_k, x_mk) ∈ R^{1+d}
///      (gmm.h), with K chosen by BIC unless given;
///   5. Gaussian mixture regression gives μ_k = E[x | s_k] and Σ_k = Cov[x | s_k] (gmr.h).
#include "solver/learning/demonstrations.h"
#include "solver/learning/dtw.h"
#include "solver/learning/gmm.h"
#include "solver/learning/primitive.h"
#include "solver/learning/segmentation.h"
#include "solver/learning/task_space.h"

#include <string>
#include <vector>

namespace motif::learning {

struct LearnOptions {
  std::string name = "primitive";
  int steps = 100;            ///< N ≥ 2
  int components = 0;         ///< K ≥ 1, or 0: choose by BIC in [1, max_components]
  int max_components = 20;   ///< upper end of the BIC search
  int min_demos = 2;          ///< fewer demonstrations is an InputError
  int max_samples = 200;      ///< per demonstration, before DTW
  /// k-means++ start of EM: factor on the (standardised) time column, so that the initial
  /// components spread along the whole movement, its ends included, instead of piling up
  /// where the demonstrations differ most (GmmOptions::kmeans_scale, if set, wins).
  double kmeans_time_scale = 3.0;
  /// DTW: band 10%, two barycentre rounds, and a penalty of 0.3 (in GroupWeights units: squared
  /// pooled standard deviations) per non-diagonal step, which keeps DTW from explaining
  /// differences of shape (a higher lift, a wider detour) by time shifts.
  AlignOptions align = {.band = 0.1, .average_iterations = 2, .step_penalty = 0.3, .weights = {}};
  GmmOptions gmm;
  SegmentationOptions segmentation;
};

struct LearnResult {
  Primitive primitive;
  std::vector<TaskTrajectory> projected;  ///< the demonstrations in the task space, own time
  std::vector<Eigen::MatrixXd> aligned;   ///< M of N×d, at primitive.time
  int medoid = -1;                        ///< index of the DTW medoid demonstration
  bool segmented = false;                 ///< the input was a continuous recording
};

/// DTW weights: 1 / (pooled standard deviation over all samples of all series) for the
/// position components together and, with polar angles, for the two angles together.
Eigen::VectorXd GroupWeights(const std::vector<Eigen::MatrixXd>& series, const TaskSpace& space);

/// The demonstrations to learn from: set.demos, or the movements of the recording if the set
/// is one continuous recording (segmented by the motion of L1 and L2). Throws InputError
/// naming the source if fewer than options.min_demos result.
std::vector<Demonstration> PrepareDemonstrations(const DemonstrationSet& set, const TaskSpace& space,
                                                 const LearnOptions& options, bool* segmented = nullptr);

/// Steps 3–5 on already projected demonstrations (each ≥ 2 samples, d = space.dim()).
/// Throws InputError for fewer than options.min_demos trajectories or invalid options.
LearnResult LearnFromTrajectories(std::vector<TaskTrajectory> projected, const TaskSpace& space,
                                  const LearnOptions& options, const std::string& source);

/// Steps 1–5. Throws InputError for unknown object names (naming them), too few
/// demonstrations, or invalid options.
LearnResult Learn(const DemonstrationSet& set, const TaskSpace& space, const LearnOptions& options);

}  // namespace motif::learning
