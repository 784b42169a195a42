#include "model/dynamics.h"

#include "model/error.h"

namespace motif {

DynamicsData::DynamicsData(const Model& model)
    : w(model.num_bodies(), Vec3::Zero()),
      dw(model.num_bodies(), Vec3::Zero()),
      a_o(model.num_bodies(), Vec3::Zero()),
      F(model.num_bodies(), Vec3::Zero()),
      N(model.num_bodies(), Vec3::Zero()) {}

void InverseDynamicsBodies(const Model& model, const Data& data, const std::vector<Inertial>* inertials,
                           const Eigen::Ref<const Eigen::VectorXd>& qd, const Eigen::Ref<const Eigen::VectorXd>& qdd,
                           const Vec3& gravity, DynamicsData& dyn, Eigen::Ref<Eigen::VectorXd> tau) {
  const int nb = model.num_bodies();
  if (qd.size() != nb || qdd.size() != nb || tau.size() != nb || static_cast<int>(dyn.w.size()) != nb ||
      static_cast<int>(data.X_WB.size()) != nb || (inertials && static_cast<int>(inertials->size()) != nb))
    throw InputError("inverse dynamics: expected per-body vectors of " + std::to_string(nb) +
                     " entries (and Data/DynamicsData built for this model), got qd " + std::to_string(qd.size()) +
                     ", qdd " + std::to_string(qdd.size()) + ", tau " + std::to_string(tau.size()));
  const auto& order = model.order();
  dyn.w[0].setZero();
  dyn.dw[0].setZero();
  dyn.a_o[0] = -gravity;
  // Forward: velocities and accelerations, parents first.
  for (std::size_t k = 1; k < order.size(); ++k) {
    const int i = order[k];
    const Body& b = model.body(i);
    const int p = b.parent;
    const Joint& j = b.joint;
    const Vec3& o_p = data.X_WB[p].translation();
    const Vec3& o_b = data.X_WB[i].translation();
    const Vec3& wp = dyn.w[p];
    const Vec3& dwp = dyn.dw[p];
    if (j.type == JointType::kPrismatic) {
      const Vec3& a = data.a_WJ[i];
      const Vec3 d = o_b - o_p;
      dyn.w[i] = wp;
      dyn.dw[i] = dwp;
      dyn.a_o[i] = dyn.a_o[p] + dwp.cross(d) + wp.cross(wp.cross(d)) + qdd[i] * a + 2.0 * qd[i] * wp.cross(a);
    } else {
      const Vec3& p_J = data.p_WJ[i];
      const Vec3 s = p_J - o_p;
      const Vec3 a_J = dyn.a_o[p] + dwp.cross(s) + wp.cross(wp.cross(s));
      if (j.type == JointType::kFixed) {
        dyn.w[i] = wp;
        dyn.dw[i] = dwp;
      } else {
        const Vec3& a = data.a_WJ[i];
        dyn.w[i] = wp + qd[i] * a;
        dyn.dw[i] = dwp + qdd[i] * a + qd[i] * wp.cross(a);
      }
      const Vec3 r = o_b - p_J;
      dyn.a_o[i] = a_J + dyn.dw[i].cross(r) + dyn.w[i].cross(dyn.w[i].cross(r));
    }
  }
  // Per body: its own force and moment (about its origin).
  for (int i = 0; i < nb; ++i) {
    const Inertial& in = inertials ? (*inertials)[i] : model.body(i).inertial;
    if (i == 0 || in.mass <= 0.0) {
      dyn.F[i].setZero();
      dyn.N[i].setZero();
      continue;
    }
    const Mat3 R = data.X_WB[i].linear();
    const Vec3 c = R * in.com;  // COM relative to the origin, world axes
    const Vec3& w = dyn.w[i];
    const Vec3& dw = dyn.dw[i];
    const Vec3 a_c = dyn.a_o[i] + dw.cross(c) + w.cross(w.cross(c));
    const Mat3 I = R * in.inertia * R.transpose();
    const Vec3 f = in.mass * a_c;
    dyn.F[i] = f;
    dyn.N[i] = I * dw + w.cross(I * w) + c.cross(f);
  }
  // Backward: subtree forces, children first; project on the joint axes.
  for (std::size_t k = order.size(); k-- > 1;) {
    const int i = order[k];
    const Body& b = model.body(i);
    const Joint& j = b.joint;
    const Vec3& o_b = data.X_WB[i].translation();
    if (j.type == JointType::kPrismatic)
      tau[i] = data.a_WJ[i].dot(dyn.F[i]);
    else if (j.type == JointType::kFixed)
      tau[i] = 0.0;
    else
      tau[i] = data.a_WJ[i].dot(dyn.N[i] + (o_b - data.p_WJ[i]).cross(dyn.F[i]));
    const int p = b.parent;
    dyn.F[p] += dyn.F[i];
    dyn.N[p] += dyn.N[i] + (o_b - data.X_WB[p].translation()).cross(dyn.F[i]);
  }
  tau[0] = 0.0;
}

namespace {

Eigen::VectorXd ToCoordinates(const Model& model, const Eigen::VectorXd& tau_body) {
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(model.nq());
  for (int i = 1; i < model.num_bodies(); ++i) {
    const Joint& j = model.body(i).joint;
    if (j.moving() && j.q_index >= 0) tau[j.q_index] += j.multiplier * tau_body[i];
  }
  return tau;
}

Eigen::VectorXd ToBodies(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& v, const char* what) {
  if (v.size() != model.nq())
    throw InputError(std::string("inverse dynamics: ") + what + " has " + std::to_string(v.size()) +
                     " entries, expected nq = " + std::to_string(model.nq()));
  Eigen::VectorXd out = Eigen::VectorXd::Zero(model.num_bodies());
  for (int i = 1; i < model.num_bodies(); ++i) {
    const Joint& j = model.body(i).joint;
    if (j.moving() && j.q_index >= 0) out[i] = j.multiplier * v[j.q_index];
  }
  return out;
}

}  // namespace

Eigen::VectorXd InverseDynamics(const Model& model, const Data& data, const Eigen::Ref<const Eigen::VectorXd>& qdot,
                                const Eigen::Ref<const Eigen::VectorXd>& qddot, const Vec3& gravity) {
  const Eigen::VectorXd qd = ToBodies(model, qdot, "q̇");
  const Eigen::VectorXd qdd = ToBodies(model, qddot, "q̈");
  DynamicsData dyn(model);
  Eigen::VectorXd tau(model.num_bodies());
  InverseDynamicsBodies(model, data, nullptr, qd, qdd, gravity, dyn, tau);
  return ToCoordinates(model, tau);
}

Eigen::VectorXd GravityTorques(const Model& model, const Data& data, const Vec3& gravity) {
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model.nq());
  return InverseDynamics(model, data, zero, zero, gravity);
}

double PotentialEnergy(const Model& model, const Data& data, const Vec3& gravity) {
  double v = 0.0;
  for (int i = 1; i < model.num_bodies(); ++i) {
    const Inertial& in = model.body(i).inertial;
    if (in.mass > 0.0) v -= in.mass * gravity.dot(data.X_WB[i] * in.com);
  }
  return v;
}

double KineticEnergy(const Model& model, const Data& data, const Eigen::Ref<const Eigen::VectorXd>& qdot) {
  if (qdot.size() != model.nq())
    throw InputError("kinetic energy: q̇ has " + std::to_string(qdot.size()) + " entries, expected nq = " +
                     std::to_string(model.nq()));
  Eigen::MatrixXd Jv(3, model.nq()), Jw(3, model.nq());
  double t = 0.0;
  for (int i = 1; i < model.num_bodies(); ++i) {
    const Inertial& in = model.body(i).inertial;
    if (in.mass <= 0.0) continue;
    PointJacobian(model, data, i, data.X_WB[i] * in.com, Jv);
    RotationalJacobian(model, data, i, Jw);
    const Vec3 v = Jv * qdot, w = Jw * qdot;
    const Mat3 R = data.X_WB[i].linear();
    t += 0.5 * (in.mass * v.squaredNorm() + w.dot(R * in.inertia * R.transpose() * w));
  }
  return t;
}

}  // namespace motif
