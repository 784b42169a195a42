#pragma once
/// The movement optimisation problem: a sequential attractor primitive over K via-points,
/// evaluated by a rollout of the whole-body controller, scored by weighted cost terms.
///
///   θ = (x_1 … x_K): the via-point targets of the optimised task rows (d rows of the
///                    controller's stacked task vector), at fixed times t_1 … t_K;
///   q_0 … q_T       = Rollout(controller with via-points θ, q_start);
///   C(θ)            = Σ_terms w_i C_i(q_0 … q_T).
///
/// Variables are ordered via-point-major: θ[k·d + j] = component j of via-point k.
/// The gradient ∂C/∂θ comes from the cost terms' state gradients G = ∂C/∂q_t pushed through
/// the rollout. GradientMode::kAdjoint is the exact reverse pass (solver/rollout adjoint);
/// kFiniteDifference is central differences over θ (2·K·d rollouts), a named, slower variant
/// for checking and for backends that need it, never used silently.
///
/// Second-order model (Problem::EvaluateWithModel): the Gauss–Newton Hessian B = 2 J_ρᵀ J_ρ of
/// the weighted cost terms' sum-of-squares roots (costs.h, Roots: the imitation residuals
/// U_t (x_t − μ_t), the collision and joint-limit barrier roots, the final target, smoothness),
/// with J_ρ from the forward sensitivities S_t = ∂q_t/∂θ of the rollout (gauss_newton.h), built
/// in the same pass over the states as the cost terms and their state gradients. Available when
/// every term has a least-squares form (has_hessian_model()).
///
/// The rollout of the last evaluated θ is kept: a gradient asked at the θ of the previous
/// value evaluation (what a line search and Ipopt do) reuses it and runs only the cost terms
/// and the reverse pass. After the first evaluation, evaluations allocate nothing
/// (tests/optim/evaluation_allocation_test.cc).
#include "model/kinematics.h"
#include "solver/controller.h"
#include "solver/optim/costs.h"
#include "solver/optim/gauss_newton.h"
#include "solver/optim/problem.h"
#include "solver/rollout.h"

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace motif::opt {

enum class GradientMode { kAdjoint, kFiniteDifference };
const char* GradientModeName(GradientMode mode);

/// The exact gradient hook: given the controller (after the rollout), the rollout (with its
/// record) and G = ∂C/∂q_t (nq × (T+1)), writes ∂C/∂(resolved via-point targets) (m × K).
/// Provided by the rollout adjoint; empty when not available.
using RolloutAdjoint =
    std::function<void(const Controller&, const RolloutResult&, const Eigen::MatrixXd& G, Eigen::MatrixXd* dC_dtargets)>;

struct WeightedStateTerm {
  double weight = 1.0;
  std::shared_ptr<StateTerm> term;
};
struct WeightedTrajectoryTerm {
  double weight = 1.0;
  std::shared_ptr<TrajectoryTerm> term;
};

/// Everything a movement problem needs. The controller must already have its tasks and
/// via-points set (SetTasks, SetViaPoints with the K via-points); `rows` are the stacked
/// task rows that θ sets (the others keep the values set in the controller).
struct MovementSetup {
  std::string name = "movement";
  std::shared_ptr<Controller> controller;
  const LinkedObjects* links = nullptr;
  Eigen::VectorXd q_start;
  RolloutOptions rollout;
  std::vector<int> rows;                  ///< d stacked task rows optimised
  Eigen::MatrixXd initial;                ///< d × K: θ at the start (e.g. the primitive mean)
  Eigen::MatrixXd lower, upper;           ///< d × K bounds
  std::vector<WeightedStateTerm> state_terms;
  std::vector<WeightedTrajectoryTerm> trajectory_terms;
  GradientMode gradient = GradientMode::kAdjoint;
  RolloutAdjoint adjoint;                 ///< required for kAdjoint
  double fd_step = 1e-6;                  ///< central-difference step for kFiniteDifference
  /// Sensitivities of the Gauss–Newton model (gauss_newton.h): the recorded Jacobians (fast,
  /// the default) or exact (about 2P rollouts more; for tests).
  SensitivityMode sensitivity = SensitivityMode::kRecordedJacobians;
};

/// Per-term values and trajectory summaries at one θ.
struct MovementEvaluation {
  double total = 0.0;
  std::vector<std::pair<std::string, double>> terms;  ///< weighted values, in setup order
  RolloutResult rollout;
};

class MovementProblem final : public Problem {
 public:
  /// Checks the setup (sizes, bounds containing the start, weights ≥ 0, finite values) and
  /// throws InputError naming what is wrong.
  explicit MovementProblem(MovementSetup setup);

  std::string name() const override { return setup_.name; }
  int num_variables() const override { return static_cast<int>(setup_.rows.size()) * num_via_points(); }
  Eigen::VectorXd lower_bounds() const override { return Flatten(setup_.lower); }
  Eigen::VectorXd upper_bounds() const override { return Flatten(setup_.upper); }
  std::vector<std::pair<std::string, double>> Breakdown(const Eigen::VectorXd& theta) override;
  /// True when every weighted term has a least-squares form.
  bool has_hessian_model() const override;

  /// The stacked, weighted root vector ρ(θ) of the Gauss–Newton model (√w times every root of
  /// every term: state term i's root k of state t at offset_i + t·n_i + k, then the trajectory
  /// terms' step roots likewise), so that Σ ρ² is the total cost, and its Jacobian J_ρ = ∂ρ/∂θ
  /// from the forward sensitivities (what B = 2 J_ρᵀ J_ρ is built from). For tests and
  /// diagnosis; throws std::logic_error without has_hessian_model().
  void GaussNewtonRoots(const Eigen::VectorXd& theta, Eigen::VectorXd& rho, Eigen::MatrixXd& J_rho);

  int num_via_points() const { return static_cast<int>(setup_.initial.cols()); }
  int via_point_dim() const { return static_cast<int>(setup_.rows.size()); }
  Eigen::VectorXd initial() const { return Flatten(setup_.initial); }
  const MovementSetup& setup() const { return setup_; }
  /// Changing the setup drops the kept rollout.
  MovementSetup& mutable_setup() {
    have_rollout_ = false;
    return setup_;
  }

  /// Full evaluation at θ (rollout kept) — for results and reports.
  MovementEvaluation EvaluateDetailed(const Eigen::VectorXd& theta);
  /// θ as d × K and back.
  Eigen::MatrixXd Unflatten(const Eigen::VectorXd& theta) const;
  static Eigen::VectorXd Flatten(const Eigen::MatrixXd& m);

 protected:
  double DoEvaluate(const Eigen::VectorXd& theta, Eigen::VectorXd* grad) override;
  double DoEvaluateWithModel(const Eigen::VectorXd& theta, Eigen::VectorXd& grad, Eigen::MatrixXd& B) override;

 private:
  struct RootVector {  // GaussNewtonRoots' output while Run fills it
    Eigen::VectorXd* rho;
    Eigen::MatrixXd* J;
  };
  // Sets θ into the controller, rolls out into rollout_, returns the weighted total and fills
  // terms_ (and G_ when want_state_gradient; B_ (lower triangle) when want_model; the root
  // vector when roots is non-null).
  double Run(const Eigen::VectorXd& theta, bool want_state_gradient, bool want_model = false,
             RootVector* roots = nullptr);
  void Accumulate(const Roots& r, double weight, Eigen::Index offset, RootVector* out);

  MovementSetup setup_;
  Eigen::MatrixXd targets_;   // m × K, the controller's full via-point targets
  RolloutResult rollout_;
  Eigen::VectorXd rollout_theta_;  // θ of rollout_ (valid when have_rollout_)
  bool have_rollout_ = false;
  Eigen::MatrixXd G_;         // nq × (T+1)
  Eigen::MatrixXd Gt_;        // nq × (T+1), one trajectory term's
  Eigen::MatrixXd dtargets_;  // m × K
  std::vector<std::pair<std::string, double>> terms_;
  std::vector<double> values_;
  std::unique_ptr<Data> data_;
  Eigen::VectorXd gcol_;
  Eigen::VectorXd th_;        // finite differences
  RolloutSensitivity sens_;   // Gauss–Newton model
  Roots roots_;
  Eigen::MatrixXd B_, S_prev_;
};

}  // namespace motif::opt
