#pragma once
/// Forward kinematics and geometric Jacobians.
///
/// Conventions: the root body is the world frame W. X_WB is the pose of body B in W
/// (p_W = X_WB · p_B). Jacobians are geometric and expressed in world axes: for a point Q
/// fixed on body B, v_WQ = Jv · q̇ (3 × nq), and ω_WB = Jw · q̇ (3 × nq). A body Jacobian
/// stacks [Jv of the body origin; Jw] (6 × nq), rows vx vy vz wx wy wz.
/// Column of a revolute joint with world axis a through point p_J: [a × (p_Q − p_J); a];
/// prismatic: [a; 0]. Mimic joints add multiplier × their column to their master's column.
///
/// Every function here takes the Data filled by ForwardKinematics for the same Model;
/// none of them allocates.
#include "model/model.h"

namespace motif {

/// Every quantity computed from a Model and a configuration. Build one per Model (and per
/// thread); rebuild after Model::AddBody, refresh (ForwardKinematics) after Model::Reparent.
struct Data {
  explicit Data(const Model& model);

  Eigen::VectorXd q;              ///< configuration of the last ForwardKinematics
  std::vector<Iso3> X_WB;         ///< pose of every body in the world
  std::vector<Vec3> a_WJ;         ///< world axis of every body's joint (zero if fixed)
  std::vector<Vec3> p_WJ;         ///< world origin of every body's joint frame
  std::vector<double> joint_value;///< value of every body's joint (0 if fixed)
};

/// Computes the pose of every body (and joint axes/origins) at q. q.size() must be nq;
/// throws InputError otherwise.
void ForwardKinematics(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q);

/// Translational Jacobian (3 × nq) of the point p_WQ (given in world coordinates, moving
/// with `body`). Overwrites J.
void PointJacobian(const Model& model, const Data& data, int body, const Vec3& p_WQ,
                   Eigen::Ref<Eigen::MatrixXd> J);
/// Rotational Jacobian (3 × nq) of `body`. Overwrites J.
void RotationalJacobian(const Model& model, const Data& data, int body, Eigen::Ref<Eigen::MatrixXd> J);
/// Geometric Jacobian (6 × nq) of the origin of `body`: rows [Jv; Jw]. Overwrites J.
void BodyJacobian(const Model& model, const Data& data, int body, Eigen::Ref<Eigen::MatrixXd> J);

/// Adds  scale · (translational Jacobian of p_WQ on `body`)ᵀ · f  to g (size nq): the
/// generalised force of a world force f at Q. Cheaper than forming the Jacobian.
void AddPointJacobianTransposeTimes(const Model& model, const Data& data, int body, const Vec3& p_WQ,
                                    const Vec3& f, double scale, Eigen::Ref<Eigen::VectorXd> g);
/// Adds  scale · (rotational Jacobian of `body`)ᵀ · u  to g (size nq), without forming it.
void AddRotationalJacobianTransposeTimes(const Model& model, const Data& data, int body, const Vec3& u, double scale,
                                         Eigen::Ref<Eigen::VectorXd> g);

/// Whole-robot centre of mass in the world and its Jacobian (3 × nq). Bodies with
/// is_object set are included only when they hang below a robot body (carried objects).
Vec3 CenterOfMass(const Model& model, const Data& data);
void CenterOfMassJacobian(const Model& model, const Data& data, Eigen::Ref<Eigen::MatrixXd> J);

/// Clamps q into the position limits (continuous joints untouched).
void ClampToLimits(const Model& model, Eigen::Ref<Eigen::VectorXd> q);
/// The midpoint of every joint's range (continuous: 0).
Eigen::VectorXd NeutralConfiguration(const Model& model);

}  // namespace motif
