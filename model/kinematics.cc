#include "model/kinematics.h"

#include "model/error.h"
#include "model/kinematics_derivative.h"

#include <cmath>

namespace motif {

Data::Data(const Model& model)
    : q(Eigen::VectorXd::Zero(model.nq())),
      X_WB(model.num_bodies(), Iso3::Identity()),
      a_WJ(model.num_bodies(), Vec3::Zero()),
      p_WJ(model.num_bodies(), Vec3::Zero()),
      joint_value(model.num_bodies(), 0.0) {}

void ForwardKinematics(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q) {
  if (q.size() != model.nq())
    throw InputError("forward kinematics: q has " + std::to_string(q.size()) + " entries, model '" + model.name() +
                     "' has " + std::to_string(model.nq()) + " coordinates");
  if (static_cast<int>(data.X_WB.size()) != model.num_bodies())
    throw InputError("forward kinematics: Data was built for another model (rebuild it after AddBody)");
  data.q = q;
  const auto& order = model.order();
  for (std::size_t k = 1; k < order.size(); ++k) {
    const int i = order[k];
    const Body& b = model.body(i);
    const Joint& j = b.joint;
    const Iso3& X_WP = data.X_WB[b.parent];
    // X_WJ = X_WP · X_PJ, computed on the 3x3/3x1 parts (cheaper than 4x4 products).
    const Mat3 R_WJ = X_WP.linear() * j.X_PJ.linear();
    const Vec3 p_WJ = X_WP.linear() * j.X_PJ.translation() + X_WP.translation();
    Iso3& X_WB = data.X_WB[i];
    if (j.type == JointType::kFixed) {
      X_WB.linear() = R_WJ;
      X_WB.translation() = p_WJ;
      data.a_WJ[i].setZero();
      data.joint_value[i] = 0.0;
    } else {
      const double value = j.multiplier * q[j.q_index] + j.offset;
      data.joint_value[i] = value;
      const Vec3 a_W = R_WJ * j.axis;
      data.a_WJ[i] = a_W;
      if (j.type == JointType::kPrismatic) {
        X_WB.linear() = R_WJ;
        X_WB.translation() = p_WJ + value * a_W;
      } else {
        X_WB.linear() = R_WJ * Eigen::AngleAxisd(value, j.axis).toRotationMatrix();
        X_WB.translation() = p_WJ;
      }
    }
    data.p_WJ[i] = p_WJ;
  }
}

void PointJacobian(const Model& model, const Data& data, int body, const Vec3& p_WQ, Eigen::Ref<Eigen::MatrixXd> J) {
  J.setZero();
  for (int i : model.support(body)) {
    const Joint& j = model.body(i).joint;
    const Vec3& a = data.a_WJ[i];
    if (j.type == JointType::kPrismatic)
      J.col(j.q_index) += j.multiplier * a;
    else
      J.col(j.q_index) += j.multiplier * a.cross(p_WQ - data.p_WJ[i]);
  }
}

void RotationalJacobian(const Model& model, const Data& data, int body, Eigen::Ref<Eigen::MatrixXd> J) {
  J.setZero();
  for (int i : model.support(body)) {
    const Joint& j = model.body(i).joint;
    if (j.type != JointType::kPrismatic) J.col(j.q_index) += j.multiplier * data.a_WJ[i];
  }
}

void BodyJacobian(const Model& model, const Data& data, int body, Eigen::Ref<Eigen::MatrixXd> J) {
  J.setZero();
  const Vec3 p = data.X_WB[body].translation();
  for (int i : model.support(body)) {
    const Joint& j = model.body(i).joint;
    const Vec3& a = data.a_WJ[i];
    if (j.type == JointType::kPrismatic) {
      J.col(j.q_index).head<3>() += j.multiplier * a;
    } else {
      J.col(j.q_index).head<3>() += j.multiplier * a.cross(p - data.p_WJ[i]);
      J.col(j.q_index).tail<3>() += j.multiplier * a;
    }
  }
}

void AddPointJacobianTransposeTimes(const Model& model, const Data& data, int body, const Vec3& p_WQ,
                                    const Vec3& f, double scale, Eigen::Ref<Eigen::VectorXd> g) {
  for (int i : model.support(body)) {
    const Joint& j = model.body(i).joint;
    const Vec3& a = data.a_WJ[i];
    const double v = j.type == JointType::kPrismatic ? a.dot(f) : a.cross(p_WQ - data.p_WJ[i]).dot(f);
    g[j.q_index] += scale * j.multiplier * v;
  }
}


void AddRotationalJacobianTransposeTimes(const Model& model, const Data& data, int body, const Vec3& u, double s,
                                         Eigen::Ref<Eigen::VectorXd> out) {
  for (int i : model.support(body)) {
    const Joint& j = model.body(i).joint;
    if (j.type != JointType::kPrismatic) out[j.q_index] += s * j.multiplier * data.a_WJ[i].dot(u);
  }
}

Vec3 CenterOfMass(const Model& model, const Data& data) {
  Vec3 c = Vec3::Zero();
  double m = 0.0;
  for (int i = 0; i < model.num_bodies(); ++i) {
    const Inertial& in = model.body(i).inertial;
    if (in.mass <= 0.0 || !CountsForCenterOfMass(model, i)) continue;
    c += in.mass * (data.X_WB[i] * in.com);
    m += in.mass;
  }
  return m > 0.0 ? Vec3(c / m) : Vec3::Zero();
}

void CenterOfMassJacobian(const Model& model, const Data& data, Eigen::Ref<Eigen::MatrixXd> J) {
  J.setZero();
  double m = 0.0;
  for (int i = 0; i < model.num_bodies(); ++i) {
    const Inertial& in = model.body(i).inertial;
    if (in.mass <= 0.0 || !CountsForCenterOfMass(model, i)) continue;
    m += in.mass;
    const Vec3 p = data.X_WB[i] * in.com;
    for (int s : model.support(i)) {
      const Joint& j = model.body(s).joint;
      const Vec3& a = data.a_WJ[s];
      if (j.type == JointType::kPrismatic)
        J.col(j.q_index) += in.mass * j.multiplier * a;
      else
        J.col(j.q_index) += in.mass * j.multiplier * a.cross(p - data.p_WJ[s]);
    }
  }
  if (m > 0.0) J /= m;
}

void ClampToLimits(const Model& model, Eigen::Ref<Eigen::VectorXd> q) {
  for (int i = 0; i < model.nq(); ++i) {
    const Coordinate& c = model.coordinate(i);
    if (c.type == JointType::kContinuous) continue;
    q[i] = std::min(std::max(q[i], c.lower), c.upper);
  }
}

Eigen::VectorXd NeutralConfiguration(const Model& model) {
  Eigen::VectorXd q(model.nq());
  for (int i = 0; i < model.nq(); ++i) {
    const Coordinate& c = model.coordinate(i);
    q[i] = c.type == JointType::kContinuous ? 0.0 : 0.5 * (c.lower + c.upper);
  }
  return q;
}

}  // namespace motif
