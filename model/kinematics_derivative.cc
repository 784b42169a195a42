#include "model/kinematics_derivative.h"

#include "model/error.h"

namespace motif {

Motion::Motion(const Model& model)
    : v(Eigen::VectorXd::Zero(model.nq())),
      w_WB(model.num_bodies(), Vec3::Zero()),
      v_WB(model.num_bodies(), Vec3::Zero()),
      adot_WJ(model.num_bodies(), Vec3::Zero()),
      pdot_WJ(model.num_bodies(), Vec3::Zero()) {}

void ComputeMotion(const Model& model, const Data& data, const Eigen::Ref<const Eigen::VectorXd>& v, Motion& motion) {
  if (v.size() != model.nq())
    throw InputError("joint motion: v has " + std::to_string(v.size()) + " entries, model '" + model.name() + "' has " +
                     std::to_string(model.nq()) + " coordinates");
  if (static_cast<int>(data.X_WB.size()) != model.num_bodies() ||
      static_cast<int>(motion.w_WB.size()) != model.num_bodies())
    throw InputError("joint motion: Data or Motion was built for another model (rebuild it after AddBody)");
  motion.v = v;
  motion.w_WB[0].setZero();
  motion.v_WB[0].setZero();
  const auto& order = model.order();
  for (std::size_t k = 1; k < order.size(); ++k) {
    const int i = order[k];
    const Body& b = model.body(i);
    const Joint& j = b.joint;
    const int p = b.parent;
    const Vec3& w_P = motion.w_WB[p];
    // The joint frame is fixed in the parent: its origin and axis move with the parent.
    const Vec3 pdot_J = motion.v_WB[p] + w_P.cross(data.p_WJ[i] - data.X_WB[p].translation());
    motion.pdot_WJ[i] = pdot_J;
    if (j.type == JointType::kFixed) {
      motion.adot_WJ[i].setZero();
      motion.w_WB[i] = w_P;
      motion.v_WB[i] = pdot_J;
      continue;
    }
    const Vec3& a = data.a_WJ[i];
    const Vec3 adot = w_P.cross(a);
    motion.adot_WJ[i] = adot;
    const double rate = j.multiplier * v[j.q_index];
    if (j.type == JointType::kPrismatic) {
      motion.w_WB[i] = w_P;
      motion.v_WB[i] = pdot_J + rate * a + data.joint_value[i] * adot;
    } else {
      motion.w_WB[i] = w_P + rate * a;
      motion.v_WB[i] = pdot_J;
    }
  }
}

void PointJacobianDerivative(const Model& model, const Data& data, const Motion& motion, int body, const Vec3& p_WQ,
                             Eigen::Ref<Eigen::MatrixXd> Jdot) {
  Jdot.setZero();
  const Vec3 pdot_Q = PointVelocity(data, motion, body, p_WQ);
  for (int i : model.support(body)) {
    const Joint& j = model.body(i).joint;
    const Vec3& adot = motion.adot_WJ[i];
    if (j.type == JointType::kPrismatic)
      Jdot.col(j.q_index) += j.multiplier * adot;
    else
      Jdot.col(j.q_index) += j.multiplier * (adot.cross(p_WQ - data.p_WJ[i]) +
                                             data.a_WJ[i].cross(pdot_Q - motion.pdot_WJ[i]));
  }
}

void RotationalJacobianDerivative(const Model& model, const Data&, const Motion& motion, int body,
                                  Eigen::Ref<Eigen::MatrixXd> Jdot) {
  Jdot.setZero();
  for (int i : model.support(body)) {
    const Joint& j = model.body(i).joint;
    if (j.type != JointType::kPrismatic) Jdot.col(j.q_index) += j.multiplier * motion.adot_WJ[i];
  }
}

void AddPointJacobianDerivativeTransposeTimes(const Model& model, const Data& data, const Motion& motion, int body,
                                              const Vec3& p_WQ, const Vec3& u, double s,
                                              Eigen::Ref<Eigen::VectorXd> out) {
  const Vec3 pdot_Q = PointVelocity(data, motion, body, p_WQ);
  for (int i : model.support(body)) {
    const Joint& j = model.body(i).joint;
    const Vec3& adot = motion.adot_WJ[i];
    const double c = j.type == JointType::kPrismatic
                         ? adot.dot(u)
                         : adot.cross(p_WQ - data.p_WJ[i]).dot(u) + data.a_WJ[i].cross(pdot_Q - motion.pdot_WJ[i]).dot(u);
    out[j.q_index] += s * j.multiplier * c;
  }
}

void AddRotationalJacobianDerivativeTransposeTimes(const Model& model, const Motion& motion, int body, const Vec3& u,
                                                   double s, Eigen::Ref<Eigen::VectorXd> out) {
  for (int i : model.support(body)) {
    const Joint& j = model.body(i).joint;
    if (j.type != JointType::kPrismatic) out[j.q_index] += s * j.multiplier * motion.adot_WJ[i].dot(u);
  }
}

bool CountsForCenterOfMass(const Model& model, int i) {
  if (!model.body(i).is_object) return true;
  for (int p = model.body(i).parent; p > 0; p = model.body(p).parent)
    if (!model.body(p).is_object) return true;
  return false;
}

Vec3 CenterOfMassVelocity(const Model& model, const Data& data, const Motion& motion) {
  Vec3 c = Vec3::Zero();
  double m = 0.0;
  for (int i = 0; i < model.num_bodies(); ++i) {
    const Inertial& in = model.body(i).inertial;
    if (in.mass <= 0.0 || !CountsForCenterOfMass(model, i)) continue;
    c += in.mass * PointVelocity(data, motion, i, data.X_WB[i] * in.com);
    m += in.mass;
  }
  return m > 0.0 ? Vec3(c / m) : Vec3::Zero();
}

void CenterOfMassJacobianDerivative(const Model& model, const Data& data, const Motion& motion,
                                    Eigen::Ref<Eigen::MatrixXd> Jdot) {
  Jdot.setZero();
  double m = 0.0;
  for (int i = 0; i < model.num_bodies(); ++i) {
    const Inertial& in = model.body(i).inertial;
    if (in.mass <= 0.0 || !CountsForCenterOfMass(model, i)) continue;
    m += in.mass;
    const Vec3 p = data.X_WB[i] * in.com;
    const Vec3 pdot = PointVelocity(data, motion, i, p);
    for (int s : model.support(i)) {
      const Joint& j = model.body(s).joint;
      const Vec3& adot = motion.adot_WJ[s];
      if (j.type == JointType::kPrismatic)
        Jdot.col(j.q_index) += in.mass * j.multiplier * adot;
      else
        Jdot.col(j.q_index) +=
            in.mass * j.multiplier * (adot.cross(p - data.p_WJ[s]) + data.a_WJ[s].cross(pdot - motion.pdot_WJ[s]));
    }
  }
  if (m > 0.0) Jdot /= m;
}

}  // namespace motif
