#include "model/tasks.h"

#include "model/error.h"
#include "model/kinematics_derivative.h"

#include <cmath>

namespace motif {
namespace {

Mat3 Skew(const Vec3& v) {
  Mat3 S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

std::vector<int> ParseAxes(const std::string& axes, const std::string& letters, const std::string& task) {
  std::vector<int> out;
  for (char c : axes) {
    const auto k = letters.find(c);
    if (k == std::string::npos)
      throw InputError("task '" + task + "': component '" + std::string(1, c) + "' is not one of '" + letters + "'");
    for (int o : out)
      if (o == static_cast<int>(k)) throw InputError("task '" + task + "': component '" + std::string(1, c) + "' twice");
    out.push_back(static_cast<int>(k));
  }
  if (out.empty() || out.size() > 3) throw InputError("task '" + task + "': expected 1 to 3 components of '" + letters + "'");
  return out;
}

// Rates of (α, β, γ) → angular velocity for A = Rz(γ) Ry(β) Rx(α), in A's left frame.
Mat3 EulerRateMap(const Vec3& abc) {
  const double sb = std::sin(abc[1]), cb = std::cos(abc[1]);
  const double sg = std::sin(abc[2]), cg = std::cos(abc[2]);
  Mat3 E;
  E << cg * cb, -sg, 0, sg * cb, cg, 0, -sb, 0, 1;
  return E;
}

}  // namespace

double WrapAngle(double a) {
  a = std::remainder(a, 2.0 * M_PI);
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}

// ---------------------------------------------------------------- Task

Task::Task(std::string name, int dim, BodyRef effector, BodyRef reference, BodyRef frame)
    : name_(std::move(name)), dim_(dim), effector_(effector), reference_(reference), frame_(frame) {}

Eigen::MatrixXd& TaskScratch::Get(int k, int nq) {
  Eigen::MatrixXd& m = m_[k];
  if (m.cols() != nq) m.resize(3, nq);
  return m;
}

void Task::Compute(const Model& model, const Data& data, const LinkedObjects* links, Eigen::Ref<Eigen::VectorXd> x,
                   Eigen::Ref<Eigen::MatrixXd> J) const {
  thread_local TaskScratch scratch;
  Compute(model, data, links, x, J, scratch);
}

void Task::Compute(const Model& model, const Data& data, const LinkedObjects* links, Eigen::Ref<Eigen::VectorXd> x,
                   Eigen::Ref<Eigen::MatrixXd> J, TaskScratch& scratch) const {
  if (x.size() != dim_ || J.rows() != dim_ || J.cols() != model.nq())
    throw InputError("task '" + name_ + "': expected x of size " + std::to_string(dim_) + " and J of " +
                     std::to_string(dim_) + "x" + std::to_string(model.nq()) + ", got " + std::to_string(x.size()) +
                     " and " + std::to_string(J.rows()) + "x" + std::to_string(J.cols()));
  DoCompute(model, data, links, x, J, &scratch);
}

void Task::Value(const Model& model, const Data& data, const LinkedObjects* links, Eigen::Ref<Eigen::VectorXd> x) const {
  if (x.size() != dim_)
    throw InputError("task '" + name_ + "': expected x of size " + std::to_string(dim_) + ", got " +
                     std::to_string(x.size()));
  Eigen::MatrixXd none(dim_, 0);
  DoCompute(model, data, links, x, none, nullptr);
}

void Task::Error(const Eigen::Ref<const Eigen::VectorXd>& x_target, const Eigen::Ref<const Eigen::VectorXd>& x,
                 Eigen::Ref<Eigen::VectorXd> e) const {
  e = x_target - x;
}

void Task::ErrorJacobians(const Eigen::Ref<const Eigen::VectorXd>&, const Eigen::Ref<const Eigen::VectorXd>&,
                          Eigen::Ref<Eigen::MatrixXd> dE_dtarget, Eigen::Ref<Eigen::MatrixXd> dE_dx) const {
  dE_dtarget.setIdentity();
  dE_dx.setIdentity();
  dE_dx *= -1.0;
}

// ---------------------------------------------------------------- position

PositionTask::PositionTask(std::string name, BodyRef effector, BodyRef reference, BodyRef frame, const std::string& axes)
    : Task(std::move(name), 0, effector, reference, frame) {
  axes_ = ParseAxes(axes, "xyz", name_);
  dim_ = static_cast<int>(axes_.size());
  for (int a : axes_) components_.push_back(std::string(1, "xyz"[a]));
}

void PositionTask::DoCompute(const Model& model, const Data& data, const LinkedObjects* links,
                             Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::MatrixXd> J, TaskScratch* scratch) const {
  const int e = effector_.Resolve(links), r = reference_.Resolve(links), f = frame_.Resolve(links);
  const Vec3 v = data.X_WB[e].translation() - data.X_WB[r].translation();
  const Mat3 R_FW = data.X_WB[f].linear().transpose();
  const Vec3 xf = R_FW * v;
  for (int k = 0; k < dim_; ++k) x[k] = xf[axes_[k]];
  if (!scratch) return;
  const int nq = model.nq();
  Eigen::MatrixXd& Je = scratch->Get(0, nq);
  Eigen::MatrixXd& Jr = scratch->Get(1, nq);
  Eigen::MatrixXd& Jw = scratch->Get(2, nq);
  Eigen::MatrixXd& Jf = scratch->Get(3, nq);
  PointJacobian(model, data, e, data.X_WB[e].translation(), Je);
  PointJacobian(model, data, r, data.X_WB[r].translation(), Jr);
  RotationalJacobian(model, data, f, Jw);
  Je -= Jr;
  Je.noalias() += Skew(v) * Jw;
  Jf.noalias() = R_FW * Je;
  for (int k = 0; k < dim_; ++k) J.row(k) = Jf.row(axes_[k]);
}

// ---------------------------------------------------------------- Euler

EulerTask::EulerTask(std::string name, BodyRef effector, BodyRef reference, const std::string& angles)
    : Task(std::move(name), 0, effector, reference, reference) {
  angles_ = ParseAxes(angles, "abc", name_);
  dim_ = static_cast<int>(angles_.size());
  full_ = dim_ == 3 && angles_[0] == 0 && angles_[1] == 1 && angles_[2] == 2;
  for (int a : angles_) components_.push_back(a == 0 ? "alpha" : a == 1 ? "beta" : "gamma");
}

Mat3 EulerTask::ToRotation(const Vec3& abc) {
  return (Eigen::AngleAxisd(abc[2], Vec3::UnitZ()) * Eigen::AngleAxisd(abc[1], Vec3::UnitY()) *
          Eigen::AngleAxisd(abc[0], Vec3::UnitX()))
      .toRotationMatrix();
}

Vec3 EulerTask::FromRotation(const Mat3& R) {
  const double beta = std::atan2(-R(2, 0), std::hypot(R(0, 0), R(1, 0)));
  return Vec3(std::atan2(R(2, 1), R(2, 2)), beta, std::atan2(R(1, 0), R(0, 0)));
}

void EulerTask::DoCompute(const Model& model, const Data& data, const LinkedObjects* links,
                          Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::MatrixXd> J, TaskScratch* scratch) const {
  const int e = effector_.Resolve(links), r = reference_.Resolve(links);
  const Mat3 R_RW = data.X_WB[r].linear().transpose();
  const Vec3 abc = FromRotation(R_RW * data.X_WB[e].linear());
  for (int k = 0; k < dim_; ++k) x[k] = abc[angles_[k]];
  if (!scratch) return;
  const int nq = model.nq();
  Eigen::MatrixXd& Je = scratch->Get(0, nq);
  Eigen::MatrixXd& Jr = scratch->Get(1, nq);
  Eigen::MatrixXd& Jf = scratch->Get(2, nq);
  RotationalJacobian(model, data, e, Je);
  RotationalJacobian(model, data, r, Jr);
  Je -= Jr;
  const Mat3 M = EulerRateMap(abc).inverse() * R_RW;
  Jf.noalias() = M * Je;
  for (int k = 0; k < dim_; ++k) J.row(k) = Jf.row(angles_[k]);
}

void EulerTask::Error(const Eigen::Ref<const Eigen::VectorXd>& x_target, const Eigen::Ref<const Eigen::VectorXd>& x,
                      Eigen::Ref<Eigen::VectorXd> e) const {
  if (!full_) {  // a subset of angles: the other angles are free, subtract with wrapping
    for (int k = 0; k < dim_; ++k) e[k] = WrapAngle(x_target[k] - x[k]);
    return;
  }
  const Vec3 cur(x[0], x[1], x[2]), tgt(x_target[0], x_target[1], x_target[2]);
  const Eigen::AngleAxisd aa(ToRotation(tgt) * ToRotation(cur).transpose());
  const Vec3 w = aa.angle() * aa.axis();
  e = EulerRateMap(cur).inverse() * w;
}

void EulerTask::ErrorJacobians(const Eigen::Ref<const Eigen::VectorXd>& x_target,
                               const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::MatrixXd> dE_dtarget,
                               Eigen::Ref<Eigen::MatrixXd> dE_dx) const {
  if (!full_) {
    Task::ErrorJacobians(x_target, x, dE_dtarget, dE_dx);
    return;
  }
  const double h = 1e-6;
  Eigen::Vector3d ep, em;
  Eigen::VectorXd tp = x_target, tm = x_target, xp = x, xm = x;
  for (int k = 0; k < 3; ++k) {
    tp[k] += h;
    tm[k] -= h;
    Error(tp, x, ep);
    Error(tm, x, em);
    dE_dtarget.col(k) = (ep - em) / (2 * h);
    tp[k] = tm[k] = x_target[k];
    xp[k] += h;
    xm[k] -= h;
    Error(x_target, xp, ep);
    Error(x_target, xm, em);
    dE_dx.col(k) = (ep - em) / (2 * h);
    xp[k] = xm[k] = x[k];
  }
}

// ---------------------------------------------------------------- polar

PolarTask::PolarTask(std::string name, BodyRef effector, BodyRef reference, const Vec3& axis)
    : Task(std::move(name), 2, effector, reference, reference), axis_(axis.normalized()) {
  if (!(axis.norm() > 1e-12)) throw InputError("task '" + name_ + "': polar axis must be non-zero");
  components_ = {"theta", "phi"};
}

void PolarTask::DoCompute(const Model& model, const Data& data, const LinkedObjects* links,
                          Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::MatrixXd> J, TaskScratch* scratch) const {
  const int e = effector_.Resolve(links), r = reference_.Resolve(links);
  const Mat3 R_RW = data.X_WB[r].linear().transpose();
  const Vec3 w = data.X_WB[e].linear() * axis_;
  const Vec3 d = R_RW * w;
  const double rho = std::hypot(d.x(), d.y());
  x[0] = std::atan2(rho, d.z());
  x[1] = std::atan2(d.y(), d.x());
  if (!scratch) return;
  const int nq = model.nq();
  Eigen::MatrixXd& Je = scratch->Get(0, nq);
  Eigen::MatrixXd& Jr = scratch->Get(1, nq);
  Eigen::MatrixXd& Jd = scratch->Get(2, nq);
  RotationalJacobian(model, data, e, Je);
  RotationalJacobian(model, data, r, Jr);
  Je -= Jr;
  Jd.noalias() = (R_RW * -Skew(w)) * Je;  // ∂d/∂q
  if (rho > 1e-9) {
    // |d| = 1: dθ = (d_z (d_x dd_x + d_y dd_y)/ρ − ρ dd_z), dφ = (d_x dd_y − d_y dd_x)/ρ².
    J.row(0) = (d.z() / rho) * (d.x() * Jd.row(0) + d.y() * Jd.row(1)) - rho * Jd.row(2);
    J.row(1) = (d.x() * Jd.row(1) - d.y() * Jd.row(0)) / (rho * rho);
  } else {
    // At the pole θ is a cone and φ undefined: tilt along R's x axis, no φ row.
    J.row(0) = (d.z() >= 0 ? 1.0 : -1.0) * Jd.row(0);
    J.row(1).setZero();
  }
}

void PolarTask::Error(const Eigen::Ref<const Eigen::VectorXd>& x_target, const Eigen::Ref<const Eigen::VectorXd>& x,
                      Eigen::Ref<Eigen::VectorXd> e) const {
  e[0] = x_target[0] - x[0];
  e[1] = WrapAngle(x_target[1] - x[1]);
}

// ---------------------------------------------------------------- inclination

InclinationTask::InclinationTask(std::string name, BodyRef effector, BodyRef reference, const Vec3& effector_axis,
                                 const Vec3& reference_axis)
    : Task(std::move(name), 1, effector, reference, reference),
      a_E_(effector_axis.normalized()),
      b_R_(reference_axis.normalized()) {
  if (!(effector_axis.norm() > 1e-12) || !(reference_axis.norm() > 1e-12))
    throw InputError("task '" + name_ + "': inclination axes must be non-zero");
  components_ = {"angle"};
}

void InclinationTask::DoCompute(const Model& model, const Data& data, const LinkedObjects* links,
                                Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::MatrixXd> J,
                                TaskScratch* scratch) const {
  const int e = effector_.Resolve(links), r = reference_.Resolve(links);
  const Vec3 a = data.X_WB[e].linear() * a_E_;
  const Vec3 b = data.X_WB[r].linear() * b_R_;
  const Vec3 c = a.cross(b);
  const double s = c.norm();
  x[0] = std::atan2(s, a.dot(b));
  if (!scratch) return;
  Vec3 n;
  if (s > 1e-9) {
    n = c / s;
  } else {  // on the cone's tip: a fixed axis ⟂ a (see the header)
    n = Vec3::UnitX() - a.x() * a;
    if (n.norm() < 1e-6) n = a.unitOrthogonal();
    n.normalize();
  }
  const int nq = model.nq();
  Eigen::MatrixXd& Je = scratch->Get(0, nq);
  Eigen::MatrixXd& Jr = scratch->Get(1, nq);
  RotationalJacobian(model, data, e, Je);
  RotationalJacobian(model, data, r, Jr);
  J.row(0).noalias() = -n.transpose() * (Je - Jr);
}

// ---------------------------------------------------------------- joint

JointTask::JointTask(std::string name, std::vector<int> coordinates, const Model& model)
    : Task(std::move(name), static_cast<int>(coordinates.size()), BodyRef::World(), BodyRef::World(), BodyRef::World()),
      coords_(std::move(coordinates)) {
  if (coords_.empty()) throw InputError("task '" + name_ + "': expected at least one joint");
  for (int c : coords_) {
    if (c < 0 || c >= model.nq())
      throw InputError("task '" + name_ + "': coordinate index " + std::to_string(c) + " out of range");
    components_.push_back(model.coordinate(c).name);
  }
}

void JointTask::DoCompute(const Model&, const Data& data, const LinkedObjects*, Eigen::Ref<Eigen::VectorXd> x,
                          Eigen::Ref<Eigen::MatrixXd> J, TaskScratch* scratch) const {
  for (int k = 0; k < dim_; ++k) x[k] = data.q[coords_[k]];
  if (!scratch) return;
  J.setZero();
  for (int k = 0; k < dim_; ++k) J(k, coords_[k]) = 1.0;
}

// ---------------------------------------------------------------- COM

ComTask::ComTask(std::string name, BodyRef reference, BodyRef frame, const std::string& axes)
    : Task(std::move(name), 0, BodyRef::World(), reference, frame) {
  axes_ = ParseAxes(axes, "xyz", name_);
  dim_ = static_cast<int>(axes_.size());
  for (int a : axes_) components_.push_back(std::string(1, "xyz"[a]));
}

void ComTask::DoCompute(const Model& model, const Data& data, const LinkedObjects* links,
                        Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::MatrixXd> J, TaskScratch* scratch) const {
  const int r = reference_.Resolve(links), f = frame_.Resolve(links);
  const Vec3 v = CenterOfMass(model, data) - data.X_WB[r].translation();
  const Mat3 R_FW = data.X_WB[f].linear().transpose();
  const Vec3 xf = R_FW * v;
  for (int k = 0; k < dim_; ++k) x[k] = xf[axes_[k]];
  if (!scratch) return;
  const int nq = model.nq();
  Eigen::MatrixXd& Jc = scratch->Get(0, nq);
  Eigen::MatrixXd& Jr = scratch->Get(1, nq);
  Eigen::MatrixXd& Jw = scratch->Get(2, nq);
  Eigen::MatrixXd& Jf = scratch->Get(3, nq);
  CenterOfMassJacobian(model, data, Jc);
  PointJacobian(model, data, r, data.X_WB[r].translation(), Jr);
  RotationalJacobian(model, data, f, Jw);
  Jc -= Jr;
  Jc.noalias() += Skew(v) * Jw;
  Jf.noalias() = R_FW * Jc;
  for (int k = 0; k < dim_; ++k) J.row(k) = Jf.row(axes_[k]);
}

// ---------------------------------------------------------------- gaze

GazeTask::GazeTask(std::string name, BodyRef camera, BodyRef target)
    : Task(std::move(name), 2, target, camera, camera) {
  components_ = {"yaw", "pitch"};
}

void GazeTask::DoCompute(const Model& model, const Data& data, const LinkedObjects* links,
                         Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::MatrixXd> J, TaskScratch* scratch) const {
  const int t = effector_.Resolve(links), c = reference_.Resolve(links);
  const Vec3 u = data.X_WB[t].translation() - data.X_WB[c].translation();
  const Mat3 R_CW = data.X_WB[c].linear().transpose();
  const Vec3 v = R_CW * u;
  const double h2 = v.x() * v.x() + v.y() * v.y();
  const double h = std::sqrt(h2);
  x[0] = std::atan2(v.y(), v.x());
  x[1] = std::atan2(v.z(), h);
  if (!scratch) return;
  const int nq = model.nq();
  Eigen::MatrixXd& Jt = scratch->Get(0, nq);
  Eigen::MatrixXd& Jc = scratch->Get(1, nq);
  Eigen::MatrixXd& Jw = scratch->Get(2, nq);
  Eigen::MatrixXd& Jv = scratch->Get(3, nq);
  PointJacobian(model, data, t, data.X_WB[t].translation(), Jt);
  PointJacobian(model, data, c, data.X_WB[c].translation(), Jc);
  RotationalJacobian(model, data, c, Jw);
  Jt -= Jc;
  Jt.noalias() += Skew(u) * Jw;
  Jv.noalias() = R_CW * Jt;  // ∂v/∂q
  if (h > 1e-12) {
    J.row(0) = (v.x() * Jv.row(1) - v.y() * Jv.row(0)) / h2;
    const double n2 = h2 + v.z() * v.z();
    // dpitch = (h dv_z − v_z dh)/(h² + v_z²), dh = (v_x dv_x + v_y dv_y)/h
    J.row(1) = (h * Jv.row(2) - (v.z() / h) * (v.x() * Jv.row(0) + v.y() * Jv.row(1))) / n2;
  } else {
    J.setZero();
  }
}

void GazeTask::Error(const Eigen::Ref<const Eigen::VectorXd>& x_target, const Eigen::Ref<const Eigen::VectorXd>& x,
                     Eigen::Ref<Eigen::VectorXd> e) const {
  e[0] = WrapAngle(x_target[0] - x[0]);
  e[1] = x_target[1] - x[1];
}

// ---------------------------------------------------------------- J̇(v), closed form
//
// Notation as in the header; Ẏ is the derivative of Y along the joint velocity motion.v.
// Ṙ_B = [ω_B]× R_B, so d(R_Bᵀ)/dt = −R_Bᵀ [ω_B]×; a vector u fixed in B turns as ω_B × R_B u.

void Task::JacobianDerivative(const Model& model, const Data& data, const Motion& motion, const LinkedObjects* links,
                              Eigen::Ref<Eigen::MatrixXd> Jdot, TaskScratch& scratch) const {
  if (Jdot.rows() != dim_ || Jdot.cols() != model.nq())
    throw InputError("task '" + name_ + "': expected J̇ of " + std::to_string(dim_) + "x" + std::to_string(model.nq()) +
                     ", got " + std::to_string(Jdot.rows()) + "x" + std::to_string(Jdot.cols()));
  if (motion.v.size() != model.nq() || static_cast<int>(motion.w_WB.size()) != model.num_bodies())
    throw InputError("task '" + name_ + "': the joint motion was computed for another model");
  DoJacobianDerivative(model, data, motion, links, Jdot, scratch);
}

bool Task::AddJacobianDerivativeTransposeTimes(const Model& model, const Data& data, const Motion& motion,
                                               const LinkedObjects* links, const Eigen::Ref<const Eigen::VectorXd>& w,
                                               double s, Eigen::Ref<Eigen::VectorXd> out) const {
  if (w.size() != dim_ || out.size() != model.nq())
    throw InputError("task '" + name_ + "': expected J̇ᵀw with w of " + std::to_string(dim_) + " and out of " +
                     std::to_string(model.nq()) + ", got " + std::to_string(w.size()) + " and " +
                     std::to_string(out.size()));
  if (motion.v.size() != model.nq() || static_cast<int>(motion.w_WB.size()) != model.num_bodies())
    throw InputError("task '" + name_ + "': the joint motion was computed for another model");
  return DoAddJacobianDerivativeTransposeTimes(model, data, motion, links, w, s, out);
}

namespace {

// The relative angular-velocity Jacobian D = Jw_E − Jw_R and its derivative Ḋ = J̇w_E − J̇w_R
// (3 × nq each) of the Euler, polar and inclination tasks, in scratch buffers 0 and 2 (1 and 3
// are used on the way).
struct RelativeRotation {
  Eigen::MatrixXd& D;
  Eigen::MatrixXd& Dd;
};
RelativeRotation RelativeRotationalJacobians(const Model& model, const Data& data, const Motion& motion, int e, int r,
                                             TaskScratch& scratch) {
  const int nq = model.nq();
  Eigen::MatrixXd& D = scratch.Get(0, nq);
  Eigen::MatrixXd& Jr = scratch.Get(1, nq);
  Eigen::MatrixXd& Dd = scratch.Get(2, nq);
  Eigen::MatrixXd& Jdr = scratch.Get(3, nq);
  RotationalJacobian(model, data, e, D);
  RotationalJacobian(model, data, r, Jr);
  D -= Jr;
  RotationalJacobianDerivative(model, data, motion, e, Dd);
  RotationalJacobianDerivative(model, data, motion, r, Jdr);
  Dd -= Jdr;
  return {D, Dd};
}

// Relative position v = p_Q − p_R in F's axes, x = R_Fᵀ v, with J_Q (3 × nq) the Jacobian of the
// point Q and J̇_Q its derivative, vdot_Q its velocity:
//   J = R_Fᵀ M,  M = J_Q − Jv_R + [v]× Jw_F,
//   J̇ = R_Fᵀ (Ṁ − [ω_F]× M),  Ṁ = J̇_Q − J̇v_R + [v̇]× Jw_F + [v]× J̇w_F.
// Writes J into `J` and J̇ into `Jdot` (3 × nq each); uses scratch buffers 4 to 9.
void RelativePositionDerivative(const Model& model, const Data& data, const Motion& motion, const Vec3& p_Q,
                                const Vec3& vdot_Q, const Eigen::MatrixXd& J_Q, const Eigen::MatrixXd& Jdot_Q, int r,
                                int f, TaskScratch& scratch, Eigen::MatrixXd& J, Eigen::MatrixXd& Jdot) {
  const int nq = model.nq();
  Eigen::MatrixXd& Jr = scratch.Get(4, nq);
  Eigen::MatrixXd& Jw = scratch.Get(5, nq);
  Eigen::MatrixXd& Jdr = scratch.Get(6, nq);
  Eigen::MatrixXd& Jdw = scratch.Get(7, nq);
  Eigen::MatrixXd& M = scratch.Get(8, nq);
  Eigen::MatrixXd& Md = scratch.Get(9, nq);
  const Vec3 v = p_Q - data.X_WB[r].translation();
  const Vec3 vdot = vdot_Q - motion.v_WB[r];
  const Mat3 R_FW = data.X_WB[f].linear().transpose();
  PointJacobian(model, data, r, data.X_WB[r].translation(), Jr);
  RotationalJacobian(model, data, f, Jw);
  PointJacobianDerivative(model, data, motion, r, data.X_WB[r].translation(), Jdr);
  RotationalJacobianDerivative(model, data, motion, f, Jdw);
  M = J_Q - Jr;
  M.noalias() += Skew(v) * Jw;
  Md = Jdot_Q - Jdr;
  Md.noalias() += Skew(vdot) * Jw;
  Md.noalias() += Skew(v) * Jdw;
  Md.noalias() -= Skew(motion.w_WB[f]) * M;
  J.noalias() = R_FW * M;
  Jdot.noalias() = R_FW * Md;
}

// ∂E/∂β and ∂E/∂γ of EulerRateMap (E depends on β and γ only).
void EulerRateMapDerivatives(const Vec3& abc, Mat3& dE_db, Mat3& dE_dg) {
  const double sb = std::sin(abc[1]), cb = std::cos(abc[1]);
  const double sg = std::sin(abc[2]), cg = std::cos(abc[2]);
  dE_db << -cg * sb, 0, 0, -sg * sb, 0, 0, -cb, 0, 0;
  dE_dg << -sg * cb, -cg, 0, cg * cb, -sg, 0, 0, 0, 0;
}

}  // namespace

void PositionTask::DoJacobianDerivative(const Model& model, const Data& data, const Motion& motion,
                                        const LinkedObjects* links, Eigen::Ref<Eigen::MatrixXd> Jdot,
                                        TaskScratch& scratch) const {
  const int e = effector_.Resolve(links), r = reference_.Resolve(links), f = frame_.Resolve(links);
  const int nq = model.nq();
  Eigen::MatrixXd& Je = scratch.Get(0, nq);
  Eigen::MatrixXd& Jde = scratch.Get(1, nq);
  Eigen::MatrixXd& J = scratch.Get(2, nq);
  Eigen::MatrixXd& Jd = scratch.Get(3, nq);
  const Vec3 p_e = data.X_WB[e].translation();
  PointJacobian(model, data, e, p_e, Je);
  PointJacobianDerivative(model, data, motion, e, p_e, Jde);
  RelativePositionDerivative(model, data, motion, p_e, motion.v_WB[e], Je, Jde, r, f, scratch, J, Jd);
  for (int k = 0; k < dim_; ++k) Jdot.row(k) = Jd.row(axes_[k]);
}

namespace {

// s · (J_Fᵀ y + J̇_Fᵀ ẏ) for the relative position x = R_Fᵀ (p_E − p_R) (J_F = R_FW M and
// J̇_F = R_FW Ṁ of RelativePositionDerivative), y and ẏ in F's coordinates, without forming a
// matrix. With u = R_WF ẏ, z = u × ω_F, g = R_WF y − z, v = p_E − p_R and [a]×ᵀ b = b × a:
//   J_Eᵀg − J_Rᵀg + Jw_Fᵀ(g × v + u × v̇) + J̇_Eᵀu − J̇_Rᵀu + J̇w_Fᵀ(u × v).
void AddRelativePositionTransposeTimes(const Model& model, const Data& data, const Motion& motion, int e, int r, int f,
                                       const Vec3& y, const Vec3& ydot, double s, Eigen::Ref<Eigen::VectorXd> out) {
  const Mat3& R_WF = data.X_WB[f].linear();
  const Vec3 u = R_WF * ydot;
  const Vec3 g = R_WF * y - u.cross(motion.w_WB[f]);
  const Vec3 p_e = data.X_WB[e].translation(), p_r = data.X_WB[r].translation();
  const Vec3 v = p_e - p_r;
  const Vec3 vdot = motion.v_WB[e] - motion.v_WB[r];
  AddPointJacobianTransposeTimes(model, data, e, p_e, g, s, out);
  AddPointJacobianTransposeTimes(model, data, r, p_r, g, -s, out);
  AddRotationalJacobianTransposeTimes(model, data, f, g.cross(v) + u.cross(vdot), s, out);
  AddPointJacobianDerivativeTransposeTimes(model, data, motion, e, p_e, u, s, out);
  AddPointJacobianDerivativeTransposeTimes(model, data, motion, r, p_r, u, -s, out);
  AddRotationalJacobianDerivativeTransposeTimes(model, motion, f, u.cross(v), s, out);
}

}  // namespace

bool PositionTask::DoAddJacobianDerivativeTransposeTimes(const Model& model, const Data& data, const Motion& motion,
                                                         const LinkedObjects* links,
                                                         const Eigen::Ref<const Eigen::VectorXd>& w, double s,
                                                         Eigen::Ref<Eigen::VectorXd> out) const {
  const int e = effector_.Resolve(links), r = reference_.Resolve(links), f = frame_.Resolve(links);
  Vec3 w_F = Vec3::Zero();
  for (int k = 0; k < dim_; ++k) w_F[axes_[k]] += w[k];
  AddRelativePositionTransposeTimes(model, data, motion, e, r, f, Vec3::Zero(), w_F, s, out);
  return true;
}

namespace {

// N = E(x)⁻¹ R_Rᵀ and Ṅ = −E⁻¹ Ė N − N [ω_R]× of the Euler task's J = N D (D = Jw_E − Jw_R),
// with Ė = ∂E/∂β β̇ + ∂E/∂γ γ̇ and ẋ = N (ω_E − ω_R).
void EulerMaps(const Data& data, const Motion& motion, int e, int r, Mat3& N, Mat3& Ndot) {
  const Mat3 R_RW = data.X_WB[r].linear().transpose();
  const Vec3 abc = EulerTask::FromRotation(R_RW * data.X_WB[e].linear());
  const Mat3 Einv = EulerRateMap(abc).inverse();
  N = Einv * R_RW;
  const Vec3 xdot = N * (motion.w_WB[e] - motion.w_WB[r]);
  Mat3 dE_db, dE_dg;
  EulerRateMapDerivatives(abc, dE_db, dE_dg);
  const Mat3 Edot = dE_db * xdot[1] + dE_dg * xdot[2];
  Ndot = -Einv * Edot * N - N * Skew(motion.w_WB[r]);
}

}  // namespace

void EulerTask::DoJacobianDerivative(const Model& model, const Data& data, const Motion& motion,
                                     const LinkedObjects* links, Eigen::Ref<Eigen::MatrixXd> Jdot,
                                     TaskScratch& scratch) const {
  // J = N D, J̇ = Ṅ D + N Ḋ (EulerMaps).
  const int e = effector_.Resolve(links), r = reference_.Resolve(links);
  const int nq = model.nq();
  const auto [D, Dd] = RelativeRotationalJacobians(model, data, motion, e, r, scratch);
  Eigen::MatrixXd& Jf = scratch.Get(4, nq);
  Mat3 N, Ndot;
  EulerMaps(data, motion, e, r, N, Ndot);
  Jf.noalias() = Ndot * D;
  Jf.noalias() += N * Dd;
  for (int k = 0; k < dim_; ++k) Jdot.row(k) = Jf.row(angles_[k]);
}

bool EulerTask::DoAddJacobianDerivativeTransposeTimes(const Model& model, const Data& data, const Motion& motion,
                                                      const LinkedObjects* links,
                                                      const Eigen::Ref<const Eigen::VectorXd>& w, double s,
                                                      Eigen::Ref<Eigen::VectorXd> out) const {
  // J̇ᵀw = Dᵀ (Ṅᵀ w_F) + Ḋᵀ (Nᵀ w_F), w_F the rows' weights on (α, β, γ); D and Ḋ as
  // differences of the two bodies' rotational Jacobians and their derivatives.
  const int e = effector_.Resolve(links), r = reference_.Resolve(links);
  Mat3 N, Ndot;
  EulerMaps(data, motion, e, r, N, Ndot);
  Vec3 w_F = Vec3::Zero();
  for (int k = 0; k < dim_; ++k) w_F[angles_[k]] += w[k];
  const Vec3 a = Ndot.transpose() * w_F, b = N.transpose() * w_F;
  AddRotationalJacobianTransposeTimes(model, data, e, a, s, out);
  AddRotationalJacobianTransposeTimes(model, data, r, a, -s, out);
  AddRotationalJacobianDerivativeTransposeTimes(model, motion, e, b, s, out);
  AddRotationalJacobianDerivativeTransposeTimes(model, motion, r, b, -s, out);
  return true;
}

void PolarTask::DoJacobianDerivative(const Model& model, const Data& data, const Motion& motion,
                                     const LinkedObjects* links, Eigen::Ref<Eigen::MatrixXd> Jdot,
                                     TaskScratch& scratch) const {
  // Jd = ∂d/∂q = R_Rᵀ (−[w]×) D with w = R_E u, D = Jw_E − Jw_R;
  // J̇d = R_Rᵀ ([ω_R]× [w]× D − [ẇ]× D − [w]× Ḋ), ẇ = ω_E × w; ḋ = Jd v.
  const int e = effector_.Resolve(links), r = reference_.Resolve(links);
  const int nq = model.nq();
  const Mat3 R_RW = data.X_WB[r].linear().transpose();
  const Vec3 w = data.X_WB[e].linear() * axis_;
  const Vec3 d = R_RW * w;
  const double rho = std::hypot(d.x(), d.y());
  const auto [D, Dd] = RelativeRotationalJacobians(model, data, motion, e, r, scratch);
  Eigen::MatrixXd& Jd = scratch.Get(4, nq);
  Eigen::MatrixXd& Jdd = scratch.Get(5, nq);
  const Vec3 wdot = motion.w_WB[e].cross(w);
  const Mat3 Sw = Skew(w);
  Jd.noalias() = (R_RW * -Sw) * D;
  Jdd.noalias() = (R_RW * (Skew(motion.w_WB[r]) * Sw - Skew(wdot))) * D;
  Jdd.noalias() -= (R_RW * Sw) * Dd;
  if (rho > 1e-9) {
    const Vec3 dd = R_RW * (motion.w_WB[e] - motion.w_WB[r]).cross(w);  // ḋ
    const double rhodot = (d.x() * dd.x() + d.y() * dd.y()) / rho;
    // θ row: (d_z/ρ)(d_x Jd_x + d_y Jd_y) − ρ Jd_z.
    const double k = d.z() / rho, kdot = (dd.z() * rho - d.z() * rhodot) / (rho * rho);
    Jdot.row(0) = kdot * (d.x() * Jd.row(0) + d.y() * Jd.row(1)) +
                  k * (dd.x() * Jd.row(0) + dd.y() * Jd.row(1) + d.x() * Jdd.row(0) + d.y() * Jdd.row(1)) -
                  rhodot * Jd.row(2) - rho * Jdd.row(2);
    // φ row: (d_x Jd_y − d_y Jd_x)/ρ².
    const double rho2 = rho * rho;
    Jdot.row(1) = (dd.x() * Jd.row(1) + d.x() * Jdd.row(1) - dd.y() * Jd.row(0) - d.y() * Jdd.row(0)) / rho2 -
                  (2.0 * rhodot / (rho2 * rho)) * (d.x() * Jd.row(1) - d.y() * Jd.row(0));
  } else {
    Jdot.row(0) = (d.z() >= 0 ? 1.0 : -1.0) * Jdd.row(0);
    Jdot.row(1).setZero();
  }
}

void InclinationTask::DoJacobianDerivative(const Model& model, const Data& data, const Motion& motion,
                                           const LinkedObjects* links, Eigen::Ref<Eigen::MatrixXd> Jdot,
                                           TaskScratch& scratch) const {
  // J = −nᵀ D, D = Jw_E − Jw_R; J̇ = −ṅᵀ D − nᵀ Ḋ with n = m/|m| and ṅ = (ṁ − n (n·ṁ))/|m|
  // for m = a × b (ṁ = ȧ × b + a × ḃ, ȧ = ω_E × a, ḃ = ω_R × b), or for the tip's fixed axis.
  const int e = effector_.Resolve(links), r = reference_.Resolve(links);
  const Vec3 a = data.X_WB[e].linear() * a_E_;
  const Vec3 b = data.X_WB[r].linear() * b_R_;
  const Vec3 adot = motion.w_WB[e].cross(a), bdot = motion.w_WB[r].cross(b);
  const Vec3 c = a.cross(b);
  Vec3 m, mdot;
  if (c.norm() > 1e-9) {
    m = c;
    mdot = adot.cross(b) + a.cross(bdot);
  } else {
    m = Vec3::UnitX() - a.x() * a;
    mdot = -adot.x() * a - a.x() * adot;
    if (m.norm() < 1e-6) {
      // a ∥ x: Eigen's unitOrthogonal is (−a_y, a_x, 0)/|·| there.
      m = Vec3(-a.y(), a.x(), 0.0);
      mdot = Vec3(-adot.y(), adot.x(), 0.0);
    }
  }
  const double mn = m.norm();
  const Vec3 n = m / mn;
  const Vec3 ndot = (mdot - n * n.dot(mdot)) / mn;
  const auto [D, Dd] = RelativeRotationalJacobians(model, data, motion, e, r, scratch);
  Jdot.row(0).noalias() = -ndot.transpose() * D;
  Jdot.row(0).noalias() -= n.transpose() * Dd;
}

void JointTask::DoJacobianDerivative(const Model&, const Data&, const Motion&, const LinkedObjects*,
                                     Eigen::Ref<Eigen::MatrixXd> Jdot, TaskScratch&) const {
  Jdot.setZero();  // J is constant
}

void ComTask::DoJacobianDerivative(const Model& model, const Data& data, const Motion& motion,
                                   const LinkedObjects* links, Eigen::Ref<Eigen::MatrixXd> Jdot,
                                   TaskScratch& scratch) const {
  const int r = reference_.Resolve(links), f = frame_.Resolve(links);
  const int nq = model.nq();
  Eigen::MatrixXd& Jc = scratch.Get(0, nq);
  Eigen::MatrixXd& Jdc = scratch.Get(1, nq);
  Eigen::MatrixXd& J = scratch.Get(2, nq);
  Eigen::MatrixXd& Jd = scratch.Get(3, nq);
  CenterOfMassJacobian(model, data, Jc);
  CenterOfMassJacobianDerivative(model, data, motion, Jdc);
  RelativePositionDerivative(model, data, motion, CenterOfMass(model, data), CenterOfMassVelocity(model, data, motion),
                             Jc, Jdc, r, f, scratch, J, Jd);
  for (int k = 0; k < dim_; ++k) Jdot.row(k) = Jd.row(axes_[k]);
}

void GazeTask::DoJacobianDerivative(const Model& model, const Data& data, const Motion& motion,
                                    const LinkedObjects* links, Eigen::Ref<Eigen::MatrixXd> Jdot,
                                    TaskScratch& scratch) const {
  const int t = effector_.Resolve(links), c = reference_.Resolve(links);
  const int nq = model.nq();
  Eigen::MatrixXd& Jt = scratch.Get(0, nq);
  Eigen::MatrixXd& Jdt = scratch.Get(1, nq);
  Eigen::MatrixXd& Jv = scratch.Get(2, nq);
  Eigen::MatrixXd& Jdv = scratch.Get(3, nq);
  const Vec3 p_t = data.X_WB[t].translation();
  PointJacobian(model, data, t, p_t, Jt);
  PointJacobianDerivative(model, data, motion, t, p_t, Jdt);
  RelativePositionDerivative(model, data, motion, p_t, motion.v_WB[t], Jt, Jdt, c, c, scratch, Jv, Jdv);
  const Vec3 v = data.X_WB[c].linear().transpose() * (p_t - data.X_WB[c].translation());
  const Vec3 vd = Jv * motion.v;
  const double h2 = v.x() * v.x() + v.y() * v.y();
  const double h = std::sqrt(h2);
  if (!(h > 1e-12)) {
    Jdot.setZero();
    return;
  }
  // yaw row (v_x Jv_y − v_y Jv_x)/h².
  const double h2dot = 2.0 * (v.x() * vd.x() + v.y() * vd.y());
  Jdot.row(0) = (vd.x() * Jv.row(1) + v.x() * Jdv.row(1) - vd.y() * Jv.row(0) - v.y() * Jdv.row(0)) / h2 -
                (h2dot / (h2 * h2)) * (v.x() * Jv.row(1) - v.y() * Jv.row(0));
  // pitch row P/n² with P = h Jv_z − (v_z/h) S, S = v_x Jv_x + v_y Jv_y, n² = h² + v_z².
  const double n2 = h2 + v.z() * v.z();
  const double hdot = 0.5 * h2dot / h, n2dot = h2dot + 2.0 * v.z() * vd.z();
  const double k = v.z() / h, kdot = (vd.z() * h - v.z() * hdot) / h2;
  const auto S = v.x() * Jv.row(0) + v.y() * Jv.row(1);
  const auto Sdot = vd.x() * Jv.row(0) + v.x() * Jdv.row(0) + vd.y() * Jv.row(1) + v.y() * Jdv.row(1);
  Jdot.row(1) = (hdot * Jv.row(2) + h * Jdv.row(2) - kdot * S - k * Sdot) / n2 -
                (n2dot / (n2 * n2)) * (h * Jv.row(2) - k * S);
}

// J̇ = A J_v + B J̇_v with the 2 × 3 coefficient matrices of the rows above (J_v, J̇_v the
// camera-frame relative position's), so J̇ᵀw = J_vᵀ(Aᵀw) + J̇_vᵀ(Bᵀw).
bool GazeTask::DoAddJacobianDerivativeTransposeTimes(const Model& model, const Data& data, const Motion& motion,
                                                     const LinkedObjects* links,
                                                     const Eigen::Ref<const Eigen::VectorXd>& w, double s,
                                                     Eigen::Ref<Eigen::VectorXd> out) const {
  const int t = effector_.Resolve(links), c = reference_.Resolve(links);
  const Mat3& R_WC = data.X_WB[c].linear();
  const Vec3 v_W = data.X_WB[t].translation() - data.X_WB[c].translation();
  const Vec3 v = R_WC.transpose() * v_W;
  const Vec3 vd = R_WC.transpose() * (motion.v_WB[t] - motion.v_WB[c] - motion.w_WB[c].cross(v_W));
  const double h2 = v.x() * v.x() + v.y() * v.y();
  const double h = std::sqrt(h2);
  if (!(h > 1e-12)) return true;  // J̇ is zero there (DoJacobianDerivative)
  const double h2dot = 2.0 * (v.x() * vd.x() + v.y() * vd.y());
  const double n2 = h2 + v.z() * v.z();
  const double hdot = 0.5 * h2dot / h, n2dot = h2dot + 2.0 * v.z() * vd.z();
  const double k = v.z() / h, kdot = (vd.z() * h - v.z() * hdot) / h2;
  const double q0 = h2dot / (h2 * h2), q1 = n2dot / (n2 * n2);
  Eigen::Matrix<double, 2, 3> A, B;
  A << -vd.y() / h2 + q0 * v.y(), vd.x() / h2 - q0 * v.x(), 0.0,  //
      (-kdot * v.x() - k * vd.x()) / n2 + q1 * k * v.x(), (-kdot * v.y() - k * vd.y()) / n2 + q1 * k * v.y(),
      hdot / n2 - q1 * h;
  B << -v.y() / h2, v.x() / h2, 0.0,  //
      -k * v.x() / n2, -k * v.y() / n2, h / n2;
  const Eigen::Vector2d w2 = w.head<2>();
  AddRelativePositionTransposeTimes(model, data, motion, t, c, c, A.transpose() * w2, B.transpose() * w2, s, out);
  return true;
}

}  // namespace motif
