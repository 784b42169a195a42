#include "solver/optim/gauss_newton.h"

#include "model/error.h"

#include <algorithm>
#include <cmath>

namespace motif::opt {
namespace {

constexpr double kDirectionalStep = 1e-6;  // as in the adjoint's J̇ (adjoint.h)

template <typename M>
void Size(M& a, Eigen::Index rows, Eigen::Index cols) {
  if (a.rows() != rows || a.cols() != cols) a.resize(rows, cols);
}

}  // namespace

const char* SensitivityModeName(SensitivityMode mode) {
  return mode == SensitivityMode::kExact ? "exact" : "recorded-jacobians";
}

void RolloutSensitivity::Start(const Controller& c, const RolloutResult& r, const std::vector<int>& rows) {
  const int n = r.nq, m = r.m, T = r.steps;
  if (r.jacobian.cols() != static_cast<Eigen::Index>(n) * T || r.y.cols() != T)
    throw InputError("rollout sensitivity: the rollout has no per-step record (RolloutOptions::record)");
  const int K = c.attractor().num_via_points();
  d_ = static_cast<int>(rows.size());
  P_ = K * d_;
  row_of_.assign(m, -1);
  for (int j = 0; j < d_; ++j) {
    if (rows[j] < 0 || rows[j] >= m)
      throw InputError("rollout sensitivity: task row " + std::to_string(rows[j]) + " out of range");
    row_of_[rows[j]] = j;
  }
  const Attractor& att = c.attractor();
  width_.assign(K, 0);
  for (int k = 0; k < K; ++k)
    for (int i = 0; i < m; ++i) {
      const int src = att.sources()(i, k);
      if (src >= 0 && row_of_[i] >= 0) width_[k] = std::max(width_[k], (src + 1) * d_);
    }
  for (const auto& cost : c.secondary_costs())
    if (!cost->has_hessian())
      throw InputError(std::string("rollout sensitivity: secondary cost '") + cost->name() +
                       "' has no Hessian-vector product");
  Size(S_, n, P_);
  Size(R_, m, P_);
  Size(V_, m, P_);
  Size(A_, m, P_);
  S_.setZero();
  R_.setZero();
  V_.setZero();
  A_.setZero();
  t_ = 0;
  active_ = 0;
}

void RolloutSensitivity::StackedJacobian(const Controller& c, const LinkedObjects* links,
                                         const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::MatrixXd& J) {
  ForwardKinematics(c.model(), *data_, q);
  const auto& tasks = c.tasks();
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const int o = c.task_offset(static_cast<int>(i)), d = tasks[i]->dim();
    tasks[i]->Compute(c.model(), *data_, links, xs_.segment(o, d), J.middleRows(o, d));
  }
}

void RolloutSensitivity::Step(const Controller& c, const RolloutResult& r, const Data& data,
                              const LinkedObjects* links, SensitivityMode mode) {
  const int n = r.nq, m = r.m, t = t_;
  if (t >= r.steps) throw InputError("rollout sensitivity: no step after the last state");
  const double dt = r.dt;
  const Attractor& att = c.attractor();

  // Attractor: R̃_{t+1}, Ṽ_{t+1} from the target sensitivity of step t. The columns that can
  // be nonzero from here on: those of every via-point step t's targets come from.
  const int k = r.active[t];
  if (k >= 0) active_ = std::max(active_, width_[k]);
  const int Pa = active_;
  auto A = A_.leftCols(Pa);
  A.setZero();
  if (k >= 0)
    for (int i = 0; i < m; ++i) {
      const int src = att.sources()(i, k), j = row_of_[i];
      if (src >= 0 && j >= 0) A(i, src * d_ + j) = 1.0;
    }
  auto R = R_.leftCols(Pa), V = V_.leftCols(Pa), S = S_.leftCols(Pa);
  for (int i = 0; i < m; ++i) {
    const double w = att.omega()[i], z = att.zeta()[i];
    V.row(i) += dt * (w * w * (A.row(i) - R.row(i)) - 2.0 * z * w * V.row(i));
    R.row(i) += dt * V.row(i);
  }

  // IK step t, linearised along S_t.
  const auto J = r.J(t);
  const auto L = r.L(t);
  const auto Wd = r.winv.col(t);
  const auto y = r.y.col(t);
  const auto z = r.z.col(t);
  const auto b = r.saturated_step.col(t);
  const double s = r.scale[t];
  const double K = c.options().feedback_gain;
  const double alpha = s * c.options().ik.null_space_gain * dt;
  Size(dE_, m, P_);
  Size(rhs_, m, P_);
  Size(dz_, n, P_);
  Size(tmp_, m, P_);
  Size(dEr_, m, m);
  Size(dEx_, m, m);
  auto dE = dE_.leftCols(Pa), rhs = rhs_.leftCols(Pa), dz = dz_.leftCols(Pa), tmp = tmp_.leftCols(Pa);
  // de = K (∂Err/∂r R̃_{t+1} + ∂Err/∂x J S_t), per task block.
  tmp.noalias() = J * S;
  const auto& tasks = c.tasks();
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const int o = c.task_offset(static_cast<int>(i)), d = tasks[i]->dim();
    auto dE_dr = dEr_.topLeftCorner(d, d);
    auto dE_dx = dEx_.topLeftCorner(d, d);
    tasks[i]->ErrorJacobians(r.reference.col(t + 1).segment(o, d), r.x.col(t).segment(o, d), dE_dr, dE_dx);
    dE.middleRows(o, d).noalias() = (K * s) * (dE_dr * R.middleRows(o, d));
    dE.middleRows(o, d).noalias() += (K * s) * (dE_dx * tmp.middleRows(o, d));
  }
  // dz = s α W⁻¹ ∇²H S_t.
  dz.setZero();
  if (!c.secondary_costs().empty() && alpha > 0) {
    if (hv_.size() != n) hv_.resize(n);
    // Diagonal Hessians (the joint-limit cost) in one pass; any other, column by column.
    hv_.setZero();
    bool diagonal = true;
    for (const auto& cost : c.secondary_costs()) diagonal = cost->AddHessianDiagonal(c.model(), data, hv_) && diagonal;
    if (diagonal) {
      hv_ = alpha * Wd.cwiseProduct(hv_);
      dz.noalias() = hv_.asDiagonal() * S;
    } else {
      for (int p = 0; p < Pa; ++p) {
        hv_.setZero();
        for (const auto& cost : c.secondary_costs()) cost->AddHessianTimes(c.model(), data, S.col(p), hv_);
        dz.col(p) = alpha * Wd.cwiseProduct(hv_);
      }
    }
  }
  // db = −S_t on joints held at a position bound; those joints have W⁻¹ = 0, so δq_i = b_i.
  // rhs = s de − J db + J dz (dJ terms below) — dz is reused as (dz − db) here.
  for (int i = 0; i < n; ++i) {
    const int code = r.saturation(i, t);
    if (code == -1 || code == 1) dz.row(i) = S.row(i);  // dz_i = 0 there (W⁻¹_ii = 0): dz − db = S_t
  }
  rhs = dE;
  rhs.noalias() += J * dz;  // −J db + J dz
  if (mode == SensitivityMode::kExact) {
    if (!data_ || static_cast<int>(data_->X_WB.size()) != c.model().num_bodies())
      data_ = std::make_unique<Data>(c.model());
    Size(Jp_, m, n);
    Size(Jm_, m, n);
    Size(dJy_, n, P_);
    if (xs_.size() != m) xs_.resize(m);
    if (col_.size() != n) col_.resize(n);
    const Eigen::VectorXd JtY_w = Wd.cwiseProduct(J.transpose() * y);  // W⁻¹ Jᵀ y
    for (int p = 0; p < Pa; ++p) {
      const double norm = S_.col(p).norm();
      if (norm == 0.0) {
        dJy_.col(p).setZero();
        continue;
      }
      const double h = kDirectionalStep;
      qp_ = r.q.col(t) + (h / norm) * S_.col(p);
      StackedJacobian(c, links, qp_, Jp_);
      qp_ = r.q.col(t) - (h / norm) * S_.col(p);
      StackedJacobian(c, links, qp_, Jm_);
      Jp_ -= Jm_;
      Jp_ *= norm / (2.0 * h);  // dJ along S_t column p
      dJy_.col(p).noalias() = Jp_.transpose() * y;
      col_ = Wd.cwiseProduct(dJy_.col(p));
      // − dJ b + dJ z − dA y,  dA y = dJ W⁻¹ Jᵀ y + J W⁻¹ dJᵀ y.
      rhs.col(p).noalias() += Jp_ * (z - b - JtY_w);
      rhs.col(p).noalias() -= J * col_;
    }
  }
  // dy = A⁻¹ rhs; S_{t+1} = S_t + W⁻¹ (Jᵀ dy + dJᵀ y) − (dz − db).
  L.solveInPlace(rhs);
  L.adjoint().solveInPlace(rhs);
  Size(JtY_, n, P_);
  auto JtY = JtY_.leftCols(Pa);
  JtY.noalias() = J.transpose() * rhs;
  if (mode == SensitivityMode::kExact) JtY += dJy_.leftCols(Pa);
  S += Wd.asDiagonal() * JtY;
  S -= dz;
  ++t_;
}

}  // namespace motif::opt
