#pragma once
/// Rigid-body dynamics of a Model's tree: inverse dynamics by the recursive Newton–Euler
/// algorithm, in world axes.
///
/// Every body with mass takes part, objects included: an object the body schema hangs below a
/// robot body (a carried cup, model/body_schema.h) is part of that body's load; an object
/// hanging from the world moves with no joint and adds nothing to any joint force.
///
/// Per-body form (InverseDynamicsBodies): every body b has a joint value (Data::joint_value),
/// velocity qd_b and acceleration qdd_b (0 for fixed joints and the root). A mimic joint is a
/// joint of its own here (as in a physics engine, where it is a degree of freedom of its own).
/// The result τ_b is the force (prismatic, N) or torque (revolute, N m) the joint must apply
/// along its axis a_b so that the tree moves with these accelerations under gravity g:
///
///   forward (parents first), world axes, o_b the origin of body b, p_J its joint point:
///     ω_b = ω_p + a qd,  ω̇_b = ω̇_p + a qdd + ω_p × a qd          (revolute; fixed and
///     prismatic: ω_b = ω_p, ω̇_b = ω̇_p)
///     a_{o_b} = a_{p_J} + ω̇_b × r + ω_b × (ω_b × r), r = o_b − p_J  (revolute, fixed)
///     a_{o_b} = a_{o_p} + ω̇_p × d + ω_p × (ω_p × d) + a qdd + 2 ω_p × a qd, d = o_b − o_p
///                                                                     (prismatic)
///     with the root accelerating at −g (gravity as a base acceleration);
///   per body: f_b = m a_c, n_b = I ω̇_b + ω_b × I ω_b (about its centre of mass c, I in world axes);
///   backward (children first): F_b = f_b + Σ F_child,
///     N_b = n_b + (c − o_b) × f_b + Σ (N_child + (o_child − o_b) × F_child)  (about o_b);
///   τ_b = aᵀ (N_b + (o_b − p_J) × F_b) (revolute) or aᵀ F_b (prismatic).
///
/// Coordinate form (InverseDynamics, GravityTorques): q̇, q̈ of size nq; a mimic joint moves with
/// multiplier · its master, and τ_i = Σ over the joints driven by coordinate i of multiplier · τ_b.
/// Then τ = M(q) q̈ + C(q, q̇) q̇ + G(q), with M the joint-space inertia and G = ∂V/∂q the gradient
/// of the potential energy V = −Σ m_b gᵀ c_b (tests/model/dynamics_test.cc checks both by finite
/// differences and by energy balance).
///
/// Geometry comes from the Data that ForwardKinematics filled for the same Model (refresh it
/// after a body-schema change). None of the functions below allocates except the coordinate
/// forms, which return a new vector.
#include "model/kinematics.h"
#include "model/model.h"

#include <vector>

namespace motif {

/// Scratch of one inverse-dynamics pass (one per Model and thread; rebuild after AddBody).
struct DynamicsData {
  explicit DynamicsData(const Model& model);
  std::vector<Vec3> w, dw, a_o;   ///< angular velocity, angular acceleration, origin acceleration
  std::vector<Vec3> F, N;         ///< force and moment about the body origin, subtree included
};

/// Per-body inverse dynamics (header). `inertials` overrides the model's inertials when not
/// null (size num_bodies; e.g. a physics engine's minimum masses on massless links). qd, qdd
/// and tau have num_bodies entries; tau_b = 0 for fixed joints and the root. Throws InputError
/// on wrong sizes.
void InverseDynamicsBodies(const Model& model, const Data& data, const std::vector<Inertial>* inertials,
                           const Eigen::Ref<const Eigen::VectorXd>& qd, const Eigen::Ref<const Eigen::VectorXd>& qdd,
                           const Vec3& gravity, DynamicsData& dyn, Eigen::Ref<Eigen::VectorXd> tau);

/// Joint forces τ (nq) = M(q) q̈ + C(q, q̇) q̇ + G(q) at the configuration of `data`.
Eigen::VectorXd InverseDynamics(const Model& model, const Data& data, const Eigen::Ref<const Eigen::VectorXd>& qdot,
                                const Eigen::Ref<const Eigen::VectorXd>& qddot, const Vec3& gravity);
/// G(q) (nq): the joint forces that hold the configuration of `data` still under gravity.
Eigen::VectorXd GravityTorques(const Model& model, const Data& data, const Vec3& gravity);
/// Potential energy V = −Σ m_b gᵀ c_b of every body with mass (J), at the configuration of `data`.
double PotentialEnergy(const Model& model, const Data& data, const Vec3& gravity);
/// Kinetic energy ½ Σ (m_b |v_c|² + ω_bᵀ I_b ω_b) at velocity q̇ (nq), from the Jacobians (J).
double KineticEnergy(const Model& model, const Data& data, const Eigen::Ref<const Eigen::VectorXd>& qdot);

}  // namespace motif
