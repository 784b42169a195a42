#pragma once
/// Time derivatives of the Jacobians of kinematics.h along a joint velocity, in closed form.
///
/// For a joint velocity v (size nq) the configuration moves as q(t) = q + t v; J̇(v) =
/// Σ_k (∂J/∂q_k) v_k is the derivative of a Jacobian along that motion. One pass over the
/// tree in parent-before-child order (ComputeMotion) gives, for the state held by a Data:
///   ω_B   angular velocity of every body,  ω_B = ω_P + θ̇_B a_B (revolute),
///   v_B   velocity of every body origin,   v_B = ṗ_J + θ̇_B a_B + θ_B ȧ_B (prismatic), ṗ_J otherwise,
///   ȧ_B   rate of every joint's world axis, ȧ_B = ω_P × a_B (the axis is fixed in the parent),
///   ṗ_J   velocity of every joint origin,   ṗ_J = v_P + ω_P × (p_J − p_P),
/// with P the parent and θ̇_B = multiplier · v[q_index]. Then a Jacobian column of joint i for
/// a point Q moving with its body changes as
///   revolute:  d/dt [a_i × (p_Q − p_J,i)] = ȧ_i × (p_Q − p_J,i) + a_i × (ṗ_Q − ṗ_J,i),
///   prismatic: d/dt a_i = ȧ_i,
/// and a rotational column a_i as ȧ_i. Each derivative costs about what the Jacobian itself
/// costs and no forward kinematics: tests/model/task_jacobian_test.cc compares every one with
/// central differences of the Jacobian along v.
#include "model/kinematics.h"

namespace motif {

/// Velocities of every body for one joint velocity at one state (see above). Build one per
/// Model (and thread); ComputeMotion overwrites it and allocates nothing after the first use.
struct Motion {
  explicit Motion(const Model& model);

  Eigen::VectorXd v;          ///< the joint velocity
  std::vector<Vec3> w_WB;     ///< angular velocity of every body (world axes)
  std::vector<Vec3> v_WB;     ///< velocity of every body's origin
  std::vector<Vec3> adot_WJ;  ///< rate of every joint's world axis
  std::vector<Vec3> pdot_WJ;  ///< velocity of every joint's origin
};

/// Fills `motion` for the joint velocity v at the state held by `data` (ForwardKinematics).
/// Throws InputError on size mismatches.
void ComputeMotion(const Model& model, const Data& data, const Eigen::Ref<const Eigen::VectorXd>& v, Motion& motion);

/// Velocity of the point p_WQ (world coordinates) moving with `body`.
inline Vec3 PointVelocity(const Data& data, const Motion& motion, int body, const Vec3& p_WQ) {
  return motion.v_WB[body] + motion.w_WB[body].cross(p_WQ - data.X_WB[body].translation());
}

/// J̇(v) of PointJacobian(body, p_WQ) (3 × nq), p_WQ moving with `body`. Overwrites Jdot.
void PointJacobianDerivative(const Model& model, const Data& data, const Motion& motion, int body, const Vec3& p_WQ,
                             Eigen::Ref<Eigen::MatrixXd> Jdot);
/// J̇(v) of RotationalJacobian(body) (3 × nq). Overwrites Jdot.
void RotationalJacobianDerivative(const Model& model, const Data& data, const Motion& motion, int body,
                                  Eigen::Ref<Eigen::MatrixXd> Jdot);
/// Transposed products without forming the 3 × nq matrices: out += s · J̇(v)ᵀu for the point
/// Jacobian (body, p_WQ) and the rotational Jacobian (body); u in world coordinates, out of
/// size nq. A chain of axis products over the body's support, the columns of the two functions
/// above (Jᵀu itself: AddPointJacobianTransposeTimes, AddRotationalJacobianTransposeTimes in
/// kinematics.h).
void AddPointJacobianDerivativeTransposeTimes(const Model& model, const Data& data, const Motion& motion, int body,
                                              const Vec3& p_WQ, const Vec3& u, double s,
                                              Eigen::Ref<Eigen::VectorXd> out);
void AddRotationalJacobianDerivativeTransposeTimes(const Model& model, const Motion& motion, int body, const Vec3& u,
                                                   double s, Eigen::Ref<Eigen::VectorXd> out);
/// Whether body i counts for the robot's centre of mass (CenterOfMass): a robot body, or an
/// object carried by one.
bool CountsForCenterOfMass(const Model& model, int i);
/// Velocity of CenterOfMass and J̇(v) of CenterOfMassJacobian (3 × nq). Overwrites Jdot.
Vec3 CenterOfMassVelocity(const Model& model, const Data& data, const Motion& motion);
void CenterOfMassJacobianDerivative(const Model& model, const Data& data, const Motion& motion,
                                    Eigen::Ref<Eigen::MatrixXd> Jdot);

}  // namespace motif
