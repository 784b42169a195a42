#pragma once
/// Residuals: the vector-valued functions r(q) of one state that the cost terms (costs.h) and
/// the null-space costs of the controller (secondary_cost.h, collision_cost.h) apply an
/// activation to (activation.h): cost = activation ∘ residual, so a least-squares structure
/// stays visible and the Gauss–Newton model can be built from residuals and their Jacobians.
///
///   TaskResidual        r = x(q) − x*            (task value minus a target; angle
///                                                 components wrapped into (−π, π])
///                       J_r = ∂x/∂q              (the stacked task Jacobian)
///   JointLimitResidual  u_lo,i = (q_i − q_lo,i)/m_i,  u_hi,i = (q_hi,i − q_i)/m_i
///                       for every limited coordinate i, m_i = band · (q_hi,i − q_lo,i);
///                       J_r = ±1/m_i on the diagonal (linear in q); evaluated as the depths
///                       1 − u = (q_lo,i + m_i − q_i)/m_i and (q_i − q_hi,i + m_i)/m_i
///   DistanceResidual    d_k(q), the signed distance of shape pair k of the selected body
///                       pairs (model/collision.h), J_r row k = n_kᵀ (J_T(p_b,k) − J_T(p_a,k))
///                       with the unit normal n_k and the translational point Jacobians at
///                       the nearest points (exact wherever the nearest points are unique)
///
/// The gradient convention of every cost in motif: a gradient argument is a pointer to
/// caller-owned storage of size nq that the call adds (+=) its contribution to; a null pointer
/// asks for the value only. Nothing is overwritten, nothing is resized.
///
/// Each residual's Jacobian has a finite-difference twin in tests/optim/costs_test.cc. Holding
/// scratch, a residual object is used by one thread at a time; evaluations allocate nothing
/// after the first.
#include "model/collision.h"
#include "model/kinematics.h"
#include "model/linked_objects.h"
#include "model/tasks.h"

#include <memory>
#include <vector>

namespace motif::opt {

/// One state of a trajectory: q_t with its kinematics (ForwardKinematics done), t ∈ [0, T].
struct State {
  const Model& model;
  const Data& data;
  const LinkedObjects* links;
  int t;
  int T;
  double dt;
};

/// Several task descriptors stacked into one task space, x = [x_1; x_2; …], J likewise (e.g.
/// position of L1 in L2 and the polar angles of L1's axis in L2).
class TaskStack {
 public:
  explicit TaskStack(std::vector<std::shared_ptr<const Task>> tasks);
  int dim() const { return dim_; }
  const std::vector<std::shared_ptr<const Task>>& tasks() const { return tasks_; }
  /// x (dim) and J (dim × nq); x and J are resized only when their sizes differ.
  void Compute(const Model& model, const Data& data, const LinkedObjects* links, Eigen::VectorXd& x,
               Eigen::MatrixXd& J) const;
  /// x only.
  void Value(const Model& model, const Data& data, const LinkedObjects* links, Eigen::VectorXd& x) const;

 private:
  std::vector<std::shared_ptr<const Task>> tasks_;
  int dim_ = 0;
};

/// r = x(q) − x* with the components flagged in `wrap` wrapped into (−π, π]; J_r = ∂x/∂q.
class TaskResidual {
 public:
  /// wrap: one flag per task component, or empty for none. Throws InputError otherwise.
  TaskResidual(TaskStack task, std::vector<bool> wrap);
  int dim() const { return task_.dim(); }
  const TaskStack& task() const { return task_; }
  const std::vector<bool>& wrap() const { return wrap_; }

  /// r at the state for the target x* (size dim); with_jacobian: also J_r (jacobian()).
  void Compute(const State& s, const Eigen::Ref<const Eigen::VectorXd>& target, bool with_jacobian);
  const Eigen::VectorXd& value() const { return r_; }
  const Eigen::MatrixXd& jacobian() const { return J_; }
  const Eigen::VectorXd& task_value() const { return x_; }

 private:
  TaskStack task_;
  std::vector<bool> wrap_;
  Eigen::VectorXd x_, r_;
  Eigen::MatrixXd J_;
};

/// The joint-limit residual of the header: 2 components per coordinate (u_lo, u_hi), for
/// coordinates without a limit band (continuous, unlimited, excluded) a constant +inf (so any
/// barrier of it is 0).
class JointLimitResidual {
 public:
  /// band ∈ (0, 0.5]. Throws InputError otherwise.
  JointLimitResidual(const Model& model, double band);
  int nq() const { return static_cast<int>(band_.size()); }
  /// Removes coordinate i (e.g. a mobile base). Throws InputError if out of range.
  void Exclude(int coordinate);
  /// Limit band m_i (0: no residual for coordinate i).
  double band(int i) const { return band_[i]; }
  /// Depths into the lower and upper band at q: 1 − u_lo,i and 1 − u_hi,i (> 0 inside a band).
  /// The depth is the form the arithmetic uses (the controller's steps depend on its last bit).
  double lower_depth(const Eigen::VectorXd& q, int i) const { return (lower_[i] + band_[i] - q[i]) / band_[i]; }
  double upper_depth(const Eigen::VectorXd& q, int i) const { return (q[i] - upper_[i] + band_[i]) / band_[i]; }

  /// Σ_i b(u_lo,i) + b(u_hi,i) with the cubic barrier b (activation.h); grad (optional) += its
  /// gradient times `scale`; the return value is not scaled.
  double Barrier(const Eigen::VectorXd& q, double scale, Eigen::VectorXd* grad) const;
  /// out += scale · ∇²(Σ b) v (diagonal: b″(u)/m_i²; exact, the residual is linear).
  void AddBarrierHessianTimes(const Eigen::VectorXd& q, double scale, const Eigen::Ref<const Eigen::VectorXd>& v,
                              Eigen::Ref<Eigen::VectorXd> out) const;
  /// diag += scale · diag(∇²(Σ b)), the same entries.
  void AddBarrierHessianDiagonal(const Eigen::VectorXd& q, double scale, Eigen::Ref<Eigen::VectorXd> diag) const;

 private:
  Eigen::VectorXd lower_, upper_, band_;
};

/// Distances d_k of every shape pair k of the selected body pairs. Compute fills them at a
/// state: exact where the two shapes' bounding spheres are less than `cutoff` apart, otherwise
/// a lower bound ≥ cutoff (exact() false; any activation that is zero beyond the cutoff is then
/// exactly 0, and the Jacobian row is not needed).
class DistanceResidual {
 public:
  /// pairs: indices into cmodel->pairs() (empty: none); cutoff > 0 [m]. Throws InputError.
  DistanceResidual(std::shared_ptr<const CollisionModel> cmodel, std::vector<int> pairs, double cutoff);
  DistanceResidual(DistanceResidual&&) noexcept = default;

  const CollisionModel& collision_model() const { return *cmodel_; }
  const std::shared_ptr<const CollisionModel>& shared_collision_model() const { return cmodel_; }
  const std::vector<int>& pairs() const { return pairs_; }
  double cutoff() const { return cutoff_; }
  CollisionData& collision_data() { return cdata_; }

  /// Distances at the state held by `data` (after ForwardKinematics).
  void Compute(const Model& model, const Data& data);
  /// The same for state t of a trajectory: states t = 0, 1, 2, … in order are one sequence
  /// (CollisionData::BeginSequence: pairs that stay beyond the cutoff are skipped by temporal
  /// coherence, same results within the cutoff); t = 0, or any t that does not follow the
  /// last, starts a new one.
  void Compute(const Model& model, const Data& data, int t);
  /// Shape pairs of the selected body pairs, in order (the residual's components).
  int size() const { return static_cast<int>(shape_pairs_.size()); }
  /// Component k: its shape pair's result of the last Compute.
  const PairDistance& result(int k) const { return cdata_.shape_results[shape_pairs_[k]]; }
  /// grad += w_k ∂d_k/∂q for one component (an exact one).
  void AddRowTimes(const Model& model, const Data& data, int k, double w, Eigen::VectorXd& grad) const;

 private:
  std::shared_ptr<const CollisionModel> cmodel_;
  CollisionData cdata_;
  int last_t_ = -1;  // state of the last Compute(model, data, t); −1: none
  std::vector<int> pairs_;
  std::vector<int> shape_pairs_;
  double cutoff_;
  Eigen::VectorXd unused_;  // empty gradient for the model's query (see residual.cc)
};

}  // namespace motif::opt
