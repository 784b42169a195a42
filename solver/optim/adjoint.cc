#include "solver/optim/adjoint.h"

#include "model/error.h"

#include <cmath>

namespace motif::opt {
namespace {

constexpr double kDirectionalStep = 1e-5;

struct Workspace {
  std::unique_ptr<Data> data;
  Eigen::MatrixXd Jp, Jm, dC_dr, dE_dr, dE_dx;
  Eigen::VectorXd lam, lam_eff, a, b, c, u, mu, w, dq, dq0, y0, qp, tmp, xs;
};

// Stacked task Jacobian of the controller's tasks at q (forward kinematics into data).
void StackedJacobian(const Controller& c, const LinkedObjects* links, Data& data,
                     const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::MatrixXd& J, Eigen::VectorXd& xs) {
  ForwardKinematics(c.model(), data, q);
  const auto& tasks = c.tasks();
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const int o = c.task_offset(static_cast<int>(i)), d = tasks[i]->dim();
    tasks[i]->Compute(c.model(), data, links, xs.segment(o, d), J.middleRows(o, d));
  }
}

// out += s · J̇(v)ᵀ w, J̇(v) by central differences of J along v.
void AddJdotTransposeTimes(const Controller& c, const LinkedObjects* links, Workspace& ws,
                           const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::VectorXd& v,
                           const Eigen::VectorXd& w, double s, Eigen::VectorXd& out) {
  const double norm = v.norm();
  if (norm == 0.0 || w.size() == 0) return;
  const double h = kDirectionalStep;
  ws.qp = q + (h / norm) * v;
  StackedJacobian(c, links, *ws.data, ws.qp, ws.Jp, ws.xs);
  ws.qp = q - (h / norm) * v;
  StackedJacobian(c, links, *ws.data, ws.qp, ws.Jm, ws.xs);
  ws.Jp -= ws.Jm;
  out.noalias() += (s * norm / (2.0 * h)) * (ws.Jp.transpose() * w);
}

void ReversePass(const Controller& c, const LinkedObjects* links, const RolloutResult& r, const Eigen::MatrixXd& G,
                 Eigen::MatrixXd* dC_dtargets, Workspace& ws, AdjointReport& report) {
  const Model& model = c.model();
  const int n = r.nq, m = r.m, T = r.steps;
  if (G.rows() != n || G.cols() != T + 1)
    throw InputError("rollout adjoint: G must be " + std::to_string(n) + "x" + std::to_string(T + 1));
  if (r.jacobian.cols() != static_cast<Eigen::Index>(n) * T || r.y.cols() != T)
    throw InputError("rollout adjoint: the rollout has no per-step record (RolloutOptions::record)");
  for (const auto& cost : c.secondary_costs())
    if (!cost->has_hessian())
      throw InputError(std::string("rollout adjoint: secondary cost '") + cost->name() +
                       "' has no Hessian-vector product; the exact gradient needs one");
  if (!ws.data || static_cast<int>(ws.data->X_WB.size()) != model.num_bodies()) ws.data = std::make_unique<Data>(model);
  ws.Jp.resize(m, n);
  ws.Jm.resize(m, n);
  ws.xs.resize(m);
  ws.dC_dr.setZero(m, T + 1);
  report = AdjointReport{};
  const double K = c.options().feedback_gain;
  const double alpha0 = c.options().ik.null_space_gain * r.dt;
  const auto& tasks = c.tasks();

  ws.lam = G.col(T);
  for (int t = T - 1; t >= 0; --t) {
    const auto J = r.J(t);
    const Eigen::VectorXd& Wd = r.winv.col(t);  // effective W⁻¹ diagonal
    const double s = r.scale[t];
    bool saturated = false;
    for (int i = 0; i < n; ++i) saturated |= r.saturation(i, t) != 0;
    const bool scaled = s < 1.0;
    report.scaled_steps += scaled;
    report.saturated_steps += saturated;
    ws.dq = r.q.col(t + 1) - r.q.col(t);
    // The unscaled step δq⁰ and the adjoint seen by it (s depends on δq⁰_k, see the header).
    ws.lam_eff = ws.lam;
    double alpha = alpha0;
    ws.y0 = r.y.col(t);
    if (scaled && !saturated) {
      ws.dq0 = ws.dq / s;
      ws.y0 /= s;
      const int k = r.scale_joint[t];
      const double proj = ws.lam.dot(ws.dq0) / ws.dq0[k];
      ws.lam_eff = s * ws.lam;
      ws.lam_eff[k] -= s * proj;
    } else {
      if (scaled) {
        ++report.unsupported_steps;
        alpha *= s;
      }
      ws.dq0 = ws.dq;
    }
    // a, b, c, u.
    ws.a = Wd.cwiseProduct(ws.lam_eff);
    ws.b.noalias() = J * ws.a;
    const auto L = r.L(t);
    L.solveInPlace(ws.b);
    L.transpose().solveInPlace(ws.b);
    ws.tmp.noalias() = J.transpose() * ws.b;  // Jᵀ b
    ws.c = Wd.cwiseProduct(ws.tmp);
    ws.u = ws.a - ws.c;
    ws.mu.setZero(n);
    // dJ terms: J̇(u)ᵀ y − J̇(δq)ᵀ b.
    AddJdotTransposeTimes(c, links, ws, r.q.col(t), ws.u, ws.y0, 1.0, ws.mu);
    AddJdotTransposeTimes(c, links, ws, r.q.col(t), ws.dq0, ws.b, -1.0, ws.mu);
    // de terms, per task block: e = K Err(r_{t+1}, x_t).
    ws.w.setZero(m);
    for (std::size_t i = 0; i < tasks.size(); ++i) {
      const int o = c.task_offset(static_cast<int>(i)), d = tasks[i]->dim();
      ws.dE_dr.resize(d, d);
      ws.dE_dx.resize(d, d);
      tasks[i]->ErrorJacobians(r.reference.col(t + 1).segment(o, d), r.x.col(t).segment(o, d), ws.dE_dr, ws.dE_dx);
      ws.dC_dr.col(t + 1).segment(o, d).noalias() += K * (ws.dE_dr.transpose() * ws.b.segment(o, d));
      ws.w.segment(o, d).noalias() = K * (ws.dE_dx.transpose() * ws.b.segment(o, d));
    }
    ws.mu.noalias() += J.transpose() * ws.w;
    // Null-space term: α ∇²H (c − a).
    if (!c.secondary_costs().empty() && alpha > 0) {
      ForwardKinematics(model, *ws.data, r.q.col(t));
      ws.tmp = alpha * (ws.c - ws.a);
      for (const auto& cost : c.secondary_costs()) cost->AddHessianTimes(model, *ws.data, ws.tmp, ws.mu);
    }
    // Joints pinned at a position bound: β_i = q_lim,i − q_i, so ∂β_i/∂q_i = −1.
    if (saturated) {
      ws.tmp.noalias() = J.transpose() * ws.b;
      for (int i = 0; i < n; ++i) {
        const int code = r.saturation(i, t);
        if (code == -1 || code == 1) ws.mu[i] -= ws.lam_eff[i] - ws.tmp[i];
      }
    }
    ws.lam += G.col(t) + ws.mu;
  }
  const Attractor& att = c.attractor();
  if (dC_dtargets->rows() != m || dC_dtargets->cols() != att.num_via_points())
    dC_dtargets->resize(m, att.num_via_points());
  AttractorAdjoint(att.omega(), att.zeta(), r.dt, r.active, att.sources(), ws.dC_dr, *dC_dtargets);
}

}  // namespace

RolloutAdjoint RolloutAdjointFunction(const LinkedObjects* links, std::shared_ptr<AdjointReport> report) {
  auto ws = std::make_shared<Workspace>();
  if (!report) report = std::make_shared<AdjointReport>();
  return [links, ws, report](const Controller& c, const RolloutResult& r, const Eigen::MatrixXd& G,
                             Eigen::MatrixXd* dC_dtargets) { ReversePass(c, links, r, G, dC_dtargets, *ws, *report); };
}

}  // namespace motif::opt
