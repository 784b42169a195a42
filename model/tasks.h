#pragma once
/// Task descriptors (paper §III): relations of one body to another.
///
/// Every descriptor has the Rcs triple: an effector body E, a reference body R and a frame
/// body F in whose axes the relation is expressed (F defaults to R). Any of them may be the
/// world or a linked object slot (BodyRef). Each gives
///   value x(q)          (dim),
///   Jacobian J = ∂x/∂q  (dim × nq), the exact derivative of the value (tested against
///                       central finite differences),
///   feedback Δe(x*, x)  (dim), a step towards the target that respects the descriptor's own
///                       representation (wrap-free for angles, unique for orientations); for
///                       small differences Δe ≈ x* − x.
///
/// Notation: p_E, R_E position and rotation of body E in the world; Jv_E, Jw_E its
/// translational (origin) and rotational Jacobians (kinematics.h).
///
/// A descriptor is immutable after construction (Pinocchio's Model side): its value and
/// Jacobian are pure functions of (model, data, links). Buffers live in a TaskScratch owned by
/// the caller (the Data side), so one descriptor can be shared by any number of controllers
/// and threads. After the first call with a given nq, Compute does not allocate.
#include "model/kinematics.h"
#include "model/linked_objects.h"

#include <array>
#include <memory>
#include <string>
#include <vector>

namespace motif {

struct Motion;  // kinematics_derivative.h

/// Scratch buffers of task evaluations: twelve 3 × nq matrices, sized on first use for a given
/// nq and overwritten by every evaluation (nothing carries over from one call to the next, so
/// results never depend on call history). One per evaluator (controller, cost term, thread);
/// the tasks of one evaluator share it, one call at a time.
class TaskScratch {
 public:
  static constexpr int kSize = 12;
  /// Buffer k (0 ≤ k < kSize), resized to 3 × nq if needed.
  Eigen::MatrixXd& Get(int k, int nq);

 private:
  std::array<Eigen::MatrixXd, kSize> m_;
};

class Task {
 public:
  virtual ~Task() = default;

  const std::string& name() const { return name_; }
  void set_name(std::string name) { name_ = std::move(name); }
  int dim() const { return dim_; }
  /// Short kind name: "position", "euler", "polar", "inclination", "joint", "com", "gaze".
  virtual const char* kind() const = 0;

  const BodyRef& effector() const { return effector_; }
  const BodyRef& reference() const { return reference_; }
  const BodyRef& frame() const { return frame_; }

  /// x (dim) and J (dim × nq) at the state held by `data` (after ForwardKinematics), with
  /// the caller's scratch. Throws InputError on size mismatches or an unresolvable linked
  /// object.
  void Compute(const Model& model, const Data& data, const LinkedObjects* links, Eigen::Ref<Eigen::VectorXd> x,
               Eigen::Ref<Eigen::MatrixXd> J, TaskScratch& scratch) const;
  /// Same with a scratch per thread (thread_local), for callers that keep none.
  void Compute(const Model& model, const Data& data, const LinkedObjects* links, Eigen::Ref<Eigen::VectorXd> x,
               Eigen::Ref<Eigen::MatrixXd> J) const;
  /// Value only.
  void Value(const Model& model, const Data& data, const LinkedObjects* links, Eigen::Ref<Eigen::VectorXd> x) const;
  /// J̇(v) = Σ_k (∂J/∂q_k) v_k (dim × nq): the derivative of J along the joint velocity
  /// v = motion.v, at the state held by `data`, with `motion` from ComputeMotion at that state
  /// (kinematics_derivative.h). In closed form, no forward kinematics; tested against central
  /// differences of J along v (tests/model/task_jacobian_test.cc). Throws InputError on size
  /// mismatches or an unresolvable linked object.
  void JacobianDerivative(const Model& model, const Data& data, const Motion& motion, const LinkedObjects* links,
                          Eigen::Ref<Eigen::MatrixXd> Jdot, TaskScratch& scratch) const;
  /// out += s · J̇(v)ᵀ w, w of size dim(), out of size nq, J̇(v) as JacobianDerivative gives it
  /// (same `motion`), without forming J̇ for the kinds that have a vector form: chains of axis
  /// products (position tasks and the frames over them). Returns false, out untouched, for a kind
  /// without one; the caller then forms J̇ and multiplies. Tested against J̇ᵀw
  /// (tests/model/task_jacobian_test.cc). Throws InputError on size mismatches.
  bool AddJacobianDerivativeTransposeTimes(const Model& model, const Data& data, const Motion& motion,
                                           const LinkedObjects* links, const Eigen::Ref<const Eigen::VectorXd>& w,
                                           double s, Eigen::Ref<Eigen::VectorXd> out) const;
  /// Feedback towards x_target from x; default x_target − x.
  virtual void Error(const Eigen::Ref<const Eigen::VectorXd>& x_target, const Eigen::Ref<const Eigen::VectorXd>& x,
                     Eigen::Ref<Eigen::VectorXd> e) const;

  /// Derivatives of Error with respect to the target and the value (dim × dim each). Default
  /// (Error = x* − x, also with angle wrapping away from the wrap point): +I and −I.
  virtual void ErrorJacobians(const Eigen::Ref<const Eigen::VectorXd>& x_target,
                              const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::MatrixXd> dE_dtarget,
                              Eigen::Ref<Eigen::MatrixXd> dE_dx) const;

  /// Human-readable description of the value components (e.g. {"x","z"}).
  const std::vector<std::string>& components() const { return components_; }

 protected:
  Task(std::string name, int dim, BodyRef effector, BodyRef reference, BodyRef frame);
  /// x and J; J is pre-sized dim × nq. `scratch` null: skip J (value only).
  virtual void DoCompute(const Model& model, const Data& data, const LinkedObjects* links,
                         Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::MatrixXd> J, TaskScratch* scratch) const = 0;
  /// J̇(v) into Jdot (pre-sized dim × nq).
  virtual void DoJacobianDerivative(const Model& model, const Data& data, const Motion& motion,
                                    const LinkedObjects* links, Eigen::Ref<Eigen::MatrixXd> Jdot,
                                    TaskScratch& scratch) const = 0;
  /// out += s · J̇(v)ᵀ w (sizes checked); false if the kind has no vector form (the default).
  virtual bool DoAddJacobianDerivativeTransposeTimes(const Model&, const Data&, const Motion&, const LinkedObjects*,
                                                     const Eigen::Ref<const Eigen::VectorXd>&, double,
                                                     Eigen::Ref<Eigen::VectorXd>) const {
    return false;
  }

  std::string name_;
  int dim_;
  BodyRef effector_, reference_, frame_;
  std::vector<std::string> components_;
};

/// Position of E relative to R, expressed in F: x = R_Fᵀ (p_E − p_R), any subset of axes.
/// J = R_Fᵀ (Jv_E − Jv_R + [p_E − p_R]× Jw_F).
class PositionTask final : public Task {
 public:
  /// `axes`: any non-empty subset of "xyz", in any order ("xz", "y").
  PositionTask(std::string name, BodyRef effector, BodyRef reference, BodyRef frame, const std::string& axes = "xyz");
  const char* kind() const override { return "position"; }

 protected:
  void DoCompute(const Model&, const Data&, const LinkedObjects*, Eigen::Ref<Eigen::VectorXd>,
                 Eigen::Ref<Eigen::MatrixXd>, TaskScratch*) const override;
  void DoJacobianDerivative(const Model&, const Data&, const Motion&, const LinkedObjects*, Eigen::Ref<Eigen::MatrixXd>,
                            TaskScratch&) const override;
  bool DoAddJacobianDerivativeTransposeTimes(const Model&, const Data&, const Motion&, const LinkedObjects*,
                                             const Eigen::Ref<const Eigen::VectorXd>&, double,
                                             Eigen::Ref<Eigen::VectorXd>) const override;

 private:
  std::vector<int> axes_;
};

/// Relative orientation A = R_Rᵀ R_E as Euler angles (α, β, γ) with A = Rz(γ) Ry(β) Rx(α)
/// (URDF roll-pitch-yaw). J = E(x)⁻¹ R_Rᵀ (Jw_E − Jw_R), E the map from angle rates to
/// angular velocity in R; singular at β = ±π/2 (gimbal lock: keep targets away from it).
/// Feedback Δe = E(x)⁻¹ log(A(x*) A(x)ᵀ): from the angular velocity that rotates the current
/// orientation onto the target (unique, no angle wrapping). Subset of angles allowed.
class EulerTask final : public Task {
 public:
  EulerTask(std::string name, BodyRef effector, BodyRef reference, const std::string& angles = "abc");
  const char* kind() const override { return "euler"; }
  void Error(const Eigen::Ref<const Eigen::VectorXd>& x_target, const Eigen::Ref<const Eigen::VectorXd>& x,
             Eigen::Ref<Eigen::VectorXd> e) const override;
  /// For all three angles, by central differences of Error (step 1e-6, error ~1e-10); a
  /// subset of angles has the default ±I.
  void ErrorJacobians(const Eigen::Ref<const Eigen::VectorXd>& x_target, const Eigen::Ref<const Eigen::VectorXd>& x,
                      Eigen::Ref<Eigen::MatrixXd> dE_dtarget, Eigen::Ref<Eigen::MatrixXd> dE_dx) const override;
  /// Rotation from the three Euler angles, and back (β in [−π/2, π/2]).
  static Mat3 ToRotation(const Vec3& abc);
  static Vec3 FromRotation(const Mat3& R);

 protected:
  void DoCompute(const Model&, const Data&, const LinkedObjects*, Eigen::Ref<Eigen::VectorXd>,
                 Eigen::Ref<Eigen::MatrixXd>, TaskScratch*) const override;
  void DoJacobianDerivative(const Model&, const Data&, const Motion&, const LinkedObjects*, Eigen::Ref<Eigen::MatrixXd>,
                            TaskScratch&) const override;
  bool DoAddJacobianDerivativeTransposeTimes(const Model&, const Data&, const Motion&, const LinkedObjects*,
                                             const Eigen::Ref<const Eigen::VectorXd>&, double,
                                             Eigen::Ref<Eigen::VectorXd>) const override;

 private:
  std::vector<int> angles_;
  bool full_ = true;
};

/// Direction of E's body axis u (unit, in E's frame) in R's frame, as polar angles:
/// d = R_Rᵀ R_E u, θ = atan2(√(dx² + dy²), dz) (angle from R's z axis), φ = atan2(dy, dx).
/// ∂d/∂t = R_Rᵀ ((ω_E − ω_R) × R_E u). φ is undefined at θ = 0 and θ = π: within 1e-9 of
/// them its row of J is zero and θ's row tilts along R's x axis. Feedback: (θ* − θ,
/// wrap(φ* − φ)); near the poles φ's row of J grows like 1/sin θ, so the damped
/// pseudo-inverse turns a φ error there into a small joint step.
class PolarTask final : public Task {
 public:
  PolarTask(std::string name, BodyRef effector, BodyRef reference, const Vec3& axis = Vec3::UnitZ());
  const char* kind() const override { return "polar"; }
  void Error(const Eigen::Ref<const Eigen::VectorXd>& x_target, const Eigen::Ref<const Eigen::VectorXd>& x,
             Eigen::Ref<Eigen::VectorXd> e) const override;

 protected:
  void DoCompute(const Model&, const Data&, const LinkedObjects*, Eigen::Ref<Eigen::VectorXd>,
                 Eigen::Ref<Eigen::MatrixXd>, TaskScratch*) const override;
  void DoJacobianDerivative(const Model&, const Data&, const Motion&, const LinkedObjects*, Eigen::Ref<Eigen::MatrixXd>,
                            TaskScratch&) const override;

 private:
  Vec3 axis_;
};

/// Angle between E's body axis a (world: R_E a_E) and R's body axis b (world: R_R b_R):
/// γ = atan2(|a × b|, a · b) in [0, π], accurate everywhere (no acos). Its derivative
/// ∂γ/∂t = −nᵀ (ω_E − ω_R) with n = (a × b)/|a × b| does not exist at γ = 0 and γ = π (γ is
/// a cone there); within 1e-9 of those points the Jacobian uses a fixed axis ⟂ a (world x
/// projected onto the plane ⟂ a, or a.unitOrthogonal() if a ∥ x), so a controller steering
/// towards γ* = 0 still converges and the Jacobian depends on the state only.
class InclinationTask final : public Task {
 public:
  InclinationTask(std::string name, BodyRef effector, BodyRef reference, const Vec3& effector_axis = Vec3::UnitZ(),
                  const Vec3& reference_axis = Vec3::UnitZ());
  const char* kind() const override { return "inclination"; }

 protected:
  void DoCompute(const Model&, const Data&, const LinkedObjects*, Eigen::Ref<Eigen::VectorXd>,
                 Eigen::Ref<Eigen::MatrixXd>, TaskScratch*) const override;
  void DoJacobianDerivative(const Model&, const Data&, const Motion&, const LinkedObjects*, Eigen::Ref<Eigen::MatrixXd>,
                            TaskScratch&) const override;

 private:
  Vec3 a_E_, b_R_;
};

/// Individual joint coordinates: x = q[indices], J = selection rows.
class JointTask final : public Task {
 public:
  JointTask(std::string name, std::vector<int> coordinates, const Model& model);
  const char* kind() const override { return "joint"; }
  const std::vector<int>& coordinates() const { return coords_; }

 protected:
  void DoCompute(const Model&, const Data&, const LinkedObjects*, Eigen::Ref<Eigen::VectorXd>,
                 Eigen::Ref<Eigen::MatrixXd>, TaskScratch*) const override;
  void DoJacobianDerivative(const Model&, const Data&, const Motion&, const LinkedObjects*, Eigen::Ref<Eigen::MatrixXd>,
                            TaskScratch&) const override;

 private:
  std::vector<int> coords_;
};

/// Whole-robot centre of mass (kinematics.h CenterOfMass) relative to R in F's axes, subset
/// of axes: x = R_Fᵀ (c − p_R).
class ComTask final : public Task {
 public:
  ComTask(std::string name, BodyRef reference = BodyRef::World(), BodyRef frame = BodyRef::World(),
          const std::string& axes = "xyz");
  const char* kind() const override { return "com"; }

 protected:
  void DoCompute(const Model&, const Data&, const LinkedObjects*, Eigen::Ref<Eigen::VectorXd>,
                 Eigen::Ref<Eigen::MatrixXd>, TaskScratch*) const override;
  void DoJacobianDerivative(const Model&, const Data&, const Motion&, const LinkedObjects*, Eigen::Ref<Eigen::MatrixXd>,
                            TaskScratch&) const override;

 private:
  std::vector<int> axes_;
};

/// Gaze: direction to target T in the camera body C (looking along its +x axis):
/// v = R_Cᵀ (p_T − p_C), x = (yaw, pitch) = (atan2(v_y, v_x), atan2(v_z, √(v_x² + v_y²))).
/// x = (0, 0) means C looks straight at T; regular everywhere except v ∥ ±z_C.
class GazeTask final : public Task {
 public:
  GazeTask(std::string name, BodyRef camera, BodyRef target);
  const char* kind() const override { return "gaze"; }
  void Error(const Eigen::Ref<const Eigen::VectorXd>& x_target, const Eigen::Ref<const Eigen::VectorXd>& x,
             Eigen::Ref<Eigen::VectorXd> e) const override;

 protected:
  void DoCompute(const Model&, const Data&, const LinkedObjects*, Eigen::Ref<Eigen::VectorXd>,
                 Eigen::Ref<Eigen::MatrixXd>, TaskScratch*) const override;
  void DoJacobianDerivative(const Model&, const Data&, const Motion&, const LinkedObjects*, Eigen::Ref<Eigen::MatrixXd>,
                            TaskScratch&) const override;
  bool DoAddJacobianDerivativeTransposeTimes(const Model&, const Data&, const Motion&, const LinkedObjects*,
                                             const Eigen::Ref<const Eigen::VectorXd>&, double,
                                             Eigen::Ref<Eigen::VectorXd>) const override;
};

/// Wraps an angle into (−π, π].
double WrapAngle(double a);

}  // namespace motif
