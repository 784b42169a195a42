#pragma once
// Models built in code for the controller tests, and small helpers.
#include "model/error.h"
#include "model/kinematics.h"
#include "model/model.h"

#include <Eigen/Geometry>

#include <cstdlib>
#include <new>
#include <random>
#include <string>

namespace motif::test {

// A planar arm in the world's x-y plane: `links` revolute joints about z, each link of length
// `length` along its x axis, and a fixed body "effector" at the tip. Joint limits ±limit,
// velocity limit `velocity`.
inline Model PlanarArm(int links, double length = 0.5, double limit = 2.8, double velocity = 3.0) {
  Model model;
  model.set_name("planar" + std::to_string(links));
  int parent = 0;
  for (int k = 0; k < links; ++k) {
    Body b;
    b.name = "link" + std::to_string(k + 1);
    b.parent = parent;
    b.joint.name = "j" + std::to_string(k + 1);
    b.joint.type = JointType::kRevolute;
    b.joint.axis = Vec3::UnitZ();
    b.joint.X_PJ = Iso3::Identity();
    if (k > 0) b.joint.X_PJ.translation() = Vec3(length, 0, 0);
    b.joint.lower = -limit;
    b.joint.upper = limit;
    b.joint.velocity = velocity;
    b.inertial.mass = 1.0;
    b.inertial.com = Vec3(0.5 * length, 0, 0);
    parent = model.AddBody(b);
  }
  Body e;
  e.name = "effector";
  e.parent = parent;
  e.joint.name = "effector_joint";
  e.joint.type = JointType::kFixed;
  e.joint.X_PJ = Iso3::Identity();
  e.joint.X_PJ.translation() = Vec3(length, 0, 0);
  model.AddBody(e);
  return model;
}

// Adds a fixed scene object (no shapes unless given) at X_WO under `parent`.
inline int AddObject(Model& model, const std::string& name, const Iso3& X_PO, int parent = 0) {
  Body b;
  b.name = name;
  b.parent = parent;
  b.joint.name = name + "_joint";
  b.joint.type = JointType::kFixed;
  b.joint.X_PJ = X_PO;
  b.is_object = true;
  b.inertial.mass = 0.2;
  return model.AddBody(b);
}

inline Iso3 Translation(double x, double y, double z) {
  Iso3 X = Iso3::Identity();
  X.translation() = Vec3(x, y, z);
  return X;
}

// Uniform random configuration inside the limits (a fraction `inset` of each range kept
// free at both ends); continuous joints in [−π, π].
inline Eigen::VectorXd RandomConfiguration(const Model& model, std::mt19937& rng, double inset = 0.0) {
  Eigen::VectorXd q(model.nq());
  for (int i = 0; i < model.nq(); ++i) {
    const Coordinate& c = model.coordinate(i);
    double lo = c.lower, hi = c.upper;
    if (c.type == JointType::kContinuous) lo = -M_PI, hi = M_PI;
    const double pad = inset * (hi - lo);
    q[i] = std::uniform_real_distribution<double>(lo + pad, hi - pad)(rng);
  }
  return q;
}

// Angle of the rotation R_a R_bᵀ.
inline double RotationAngle(const Mat3& R_a, const Mat3& R_b) {
  return Eigen::AngleAxisd(R_a * R_b.transpose()).angle();
}

}  // namespace motif::test

#include "solver/rollout.h"
#include "solver/secondary_cost.h"

#include <gtest/gtest.h>

namespace motif::test {

// Every state of a rollout inside the position limits and every step inside the velocity
// limits of the controller's IK (checked at every step).
inline void ExpectWithinLimits(const IkSolver& ik, const RolloutResult& r, const std::string& what = "") {
  int bad = 0;
  for (int t = 0; t <= r.steps; ++t)
    for (int i = 0; i < r.nq; ++i) {
      const double q = r.q(i, t);
      if (q < ik.lower()[i] || q > ik.upper()[i]) {
        if (++bad <= 3) ADD_FAILURE() << what << ": joint " << i << " at step " << t << " is " << q << ", limits ["
                                      << ik.lower()[i] << ", " << ik.upper()[i] << "]";
      }
      if (t > 0 && std::abs(r.qdot(i, t)) > ik.velocity_limit()[i] * (1.0 + 1e-9)) {
        if (++bad <= 3) ADD_FAILURE() << what << ": joint " << i << " at step " << t << " moves at " << r.qdot(i, t)
                                      << ", limit " << ik.velocity_limit()[i];
      }
    }
  EXPECT_EQ(bad, 0) << what;
  EXPECT_EQ(r.clamped_steps, 0) << what << ": the safety clamp acted";
}

// H = ½ |q − q_pref|²: pulls the posture towards q_pref (a pluggable secondary cost).
class PostureCost final : public SecondaryCost {
 public:
  explicit PostureCost(Eigen::VectorXd q_pref) : q_pref_(std::move(q_pref)) {}
  const char* name() const override { return "posture"; }
  std::unique_ptr<SecondaryCost> Clone() const override { return std::make_unique<PostureCost>(*this); }

 protected:
  double DoEvaluate(const Model&, const Data& data, Eigen::Ref<Eigen::VectorXd> gradient) override {
    double H = 0.0;
    for (int i = 0; i < q_pref_.size(); ++i) {
      const double d = data.q[i] - q_pref_[i];
      H += 0.5 * d * d;
      gradient[i] += d;
    }
    return H;
  }

 private:
  Eigen::VectorXd q_pref_;
};

}  // namespace motif::test
