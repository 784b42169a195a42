#pragma once
/// Movement primitive: the learnt statistics of a skill in its task space, and its JSON file.
///
/// File format (JSON object; numbers in SI units, angles in radians):
///
///     { "format": "motif.primitive/1",
///       "name": "stack",
///       "task": { "linked_objects": {"L1": "cup_red", "L2": "cup_blue"},   (no "L2": world)
///                 "frame": "L2" | "world",
///                 "components": ["x", "y", "z"] or ["x", "y", "z", "theta", "phi"],
///                 "polar_axis": "x" | "y" | "z",                         (only with theta/phi)
///                 "l2_symmetry": "none" | "axial" | "spherical" },       (default none: the task
///                                    frame of L2, task_space.h; written only when not none)
///       "duration": 3.02,                 mean duration of the demonstrations (s)
///       "steps": N,
///       "time": [s_0 … s_{N−1}],          normalised times, s_k = k/(N−1) ∈ [0, 1]
///       "mean": [[μ_0 (d numbers)], …],   N×d, μ_k = E[x | s_k] from GMR
///       "covariance": [[[…]…], …],        N×d×d, Σ_k = Cov[x | s_k] from GMR
///       "gmm": { "dimensions": ["s", "x", …], (input s first, then the components)
///                "weights": [π_1 … π_K],
///                "means": [[D numbers] × K], "covariances": [[[D×D]] × K] },  D = d+1
///       "demos": M,                       number of demonstrations learnt from
///       "bic": {"components": [...], "values": [...]} }   (optional: the model selection)
///
/// The task components are the TaskSpace ones (task_space.h): position of L1 in L2's frame,
/// and optionally the polar angles θ, φ of L1's `polar_axis` in L2's frame. Other fields are
/// ignored on reading.
#include "solver/learning/gmm.h"
#include "solver/learning/task_space.h"

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include <string>
#include <vector>

namespace motif::learning {

struct Primitive {
  std::string name;
  TaskSpace task;
  double duration = 0.0;                    ///< s, mean over the demonstrations
  std::vector<double> time;                 ///< N normalised times in [0, 1]
  Eigen::MatrixXd mean;                     ///< N×d
  std::vector<Eigen::MatrixXd> covariance;  ///< N of d×d
  Gmm gmm;                                  ///< over (s, x): dimension d+1
  int demos = 0;
  std::vector<int> bic_components;          ///< model selection record (may be empty)
  std::vector<double> bic_values;

  int steps() const { return static_cast<int>(time.size()); }
  int dim() const { return static_cast<int>(mean.cols()); }
  /// Standard deviations √Σ_k,ii, N×d.
  Eigen::MatrixXd StandardDeviation() const;
};

/// JSON text of a primitive (2-space indented; numbers with 17 significant digits).
std::string FormatPrimitive(const Primitive& primitive);
/// Writes FormatPrimitive to `path`; throws InputError if it cannot be written.
void SavePrimitive(const Primitive& primitive, const std::string& path);
/// Parses and validates JSON text (`source` names it): all required fields, consistent sizes
/// (N ≥ 2 times in [0,1] non-decreasing, mean N×d, covariance N×d×d symmetric, gmm with
/// D = d+1, weights ≥ 0 summing to 1 within 1e-6, positive definite covariances), finite
/// numbers. Throws InputError naming the field and what was expected.
Primitive ParsePrimitive(const std::string& json_text, const std::string& source);
/// Same from parsed JSON (an inline primitive inside a request: no second text round).
Primitive ParsePrimitive(const nlohmann::json& j, const std::string& source);
/// Reads a primitive file; throws InputError if it cannot be read or is invalid.
Primitive LoadPrimitive(const std::string& path);

}  // namespace motif::learning
