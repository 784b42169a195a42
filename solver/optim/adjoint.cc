#include "solver/optim/adjoint.h"

#include "model/error.h"
#include "model/kinematics_derivative.h"

#include <cmath>

namespace motif::opt {
namespace {

// Every buffer of the reverse pass, sized on the first call (later calls allocate nothing).
struct Workspace {
  std::unique_ptr<Data> data;      // forward kinematics at the step's q_t
  std::unique_ptr<Motion> motion;  // body velocities along one direction at q_t
  TaskScratch scratch;
  Eigen::MatrixXd Jdot, dC_dr, dE_dr, dE_dx, A0, JW;
  Eigen::VectorXd lam, lam_eff, a, b, c, u, mu, w, dq, dq0, y0, tmp;
  Eigen::VectorXd z0, rhs, lam0, dq_beta, beta_w, w_full;
  Eigen::Matrix<signed char, Eigen::Dynamic, 1> sat;
  Eigen::LLT<Eigen::MatrixXd, Eigen::Lower> llt0;
};

// b ← A⁻¹ b for A = L Lᵀ, L the lower triangle of `L` (the factor recorded by the rollout, or
// a fresh one): two triangular solves, no refactorisation.
void SolveWithFactor(const Eigen::Ref<const Eigen::MatrixXd>& L, Eigen::VectorXd& b) {
  L.triangularView<Eigen::Lower>().solveInPlace(b);
  L.triangularView<Eigen::Lower>().adjoint().solveInPlace(b);
}

// out += s · J̇(v)ᵀ w at the state in ws.data (forward kinematics at q_t), J̇(v) of the stacked
// task Jacobian in closed form (Task::JacobianDerivative): one velocity pass over the tree and
// one derivative per task, no forward kinematics.
void AddJdotTransposeTimes(const Controller& c, const LinkedObjects* links, Workspace& ws,
                           const Eigen::Ref<const Eigen::VectorXd>& v, const Eigen::Ref<const Eigen::VectorXd>& w,
                           double s, Eigen::VectorXd& out) {
  if (w.size() == 0 || v.isZero(0.0)) return;
  ComputeMotion(c.model(), *ws.data, v, *ws.motion);
  const auto& tasks = c.tasks();
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const int o = c.task_offset(static_cast<int>(i)), d = tasks[i]->dim();
    // The vector form where the task has one (no J̇ block formed), else the block times w.
    if (tasks[i]->AddJacobianDerivativeTransposeTimes(c.model(), *ws.data, *ws.motion, links, w.segment(o, d), s, out))
      continue;
    auto block = ws.Jdot.middleRows(o, d);
    tasks[i]->JacobianDerivative(c.model(), *ws.data, *ws.motion, links, block, ws.scratch);
    out.noalias() += s * (block.transpose() * w.segment(o, d));
  }
}

// One IK step's vector–Jacobian product (header formula) for the seed Λ, with ws.data at q_t: adds (∂δq/∂q_t)ᵀ Λ to
// ws.mu and K·e_scale·(∂Err/∂r)ᵀ b to column t+1 of ws.dC_dr. The step is described by its
// inverse metric Wd, Cholesky factor llt of A, y, δq, the factor e_scale on the task feedback,
// the null-space rate alpha and (saturation, optional) the joints pinned at position bounds.
void StepAdjoint(const Controller& c, const LinkedObjects* links, const RolloutResult& r, int t,
                 const Eigen::Ref<const Eigen::MatrixXd>& J, const Eigen::Ref<const Eigen::VectorXd>& Wd,
                 const Eigen::Ref<const Eigen::MatrixXd>& L, const Eigen::VectorXd& lam,
                 const Eigen::Ref<const Eigen::VectorXd>& y, const Eigen::VectorXd& dq, double e_scale, double alpha,
                 const Eigen::Matrix<signed char, Eigen::Dynamic, 1>* saturation, Workspace& ws) {
  const int n = r.nq, m = r.m;
  const double K = c.options().feedback_gain;
  const auto& tasks = c.tasks();
  ws.a = Wd.cwiseProduct(lam);
  ws.b.noalias() = J * ws.a;
  SolveWithFactor(L, ws.b);
  ws.tmp.noalias() = J.transpose() * ws.b;  // Jᵀ b
  ws.c = Wd.cwiseProduct(ws.tmp);
  ws.u = ws.a - ws.c;
  // Joints pinned at a position bound: β_i = q_lim,i − q_i, so ∂β_i/∂q_i = −1.
  if (saturation)
    for (int i = 0; i < n; ++i) {
      const int code = (*saturation)[i];
      if (code == -1 || code == 1) ws.mu[i] -= lam[i] - ws.tmp[i];
    }
  // dJ terms: J̇(u)ᵀ y − J̇(δq)ᵀ b.
  AddJdotTransposeTimes(c, links, ws, ws.u, y, 1.0, ws.mu);
  AddJdotTransposeTimes(c, links, ws, dq, ws.b, -1.0, ws.mu);
  // de terms, per task block: e = K Err(r_{t+1}, x_t).
  ws.w.setZero(m);
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const int o = c.task_offset(static_cast<int>(i)), d = tasks[i]->dim();
    auto dE_dr = ws.dE_dr.topLeftCorner(d, d);  // m × m buffers, one d × d corner per task
    auto dE_dx = ws.dE_dx.topLeftCorner(d, d);
    tasks[i]->ErrorJacobians(r.reference.col(t + 1).segment(o, d), r.x.col(t).segment(o, d), dE_dr, dE_dx);
    ws.dC_dr.col(t + 1).segment(o, d).noalias() += (K * e_scale) * (dE_dr.transpose() * ws.b.segment(o, d));
    ws.w.segment(o, d).noalias() = (K * e_scale) * (dE_dx.transpose() * ws.b.segment(o, d));
  }
  ws.mu.noalias() += J.transpose() * ws.w;
  // Null-space term: α ∇²H (c − a).
  if (!c.secondary_costs().empty() && alpha > 0) {
    ws.tmp = alpha * (ws.c - ws.a);
    for (const auto& cost : c.secondary_costs()) cost->AddHessianTimes(c.model(), *ws.data, ws.tmp, ws.mu);
  }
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
  if (!ws.data || static_cast<int>(ws.data->X_WB.size()) != model.num_bodies() || ws.data->q.size() != n) {
    ws.data = std::make_unique<Data>(model);
    ws.motion = std::make_unique<Motion>(model);
  }
  if (ws.Jdot.rows() != m || ws.Jdot.cols() != n) {
    ws.Jdot.resize(m, n);
    ws.JW.resize(m, n);
    ws.A0.resize(m, m);
    ws.dE_dr.resize(m, m);
    ws.dE_dx.resize(m, m);
    ws.llt0 = Eigen::LLT<Eigen::MatrixXd, Eigen::Lower>(m);
    for (Eigen::VectorXd* v : {&ws.y0, &ws.rhs, &ws.beta_w, &ws.b, &ws.w}) v->resize(m);
    for (Eigen::VectorXd* v : {&ws.z0, &ws.lam0, &ws.dq_beta, &ws.lam, &ws.a, &ws.c, &ws.u, &ws.mu, &ws.dq, &ws.dq0,
                               &ws.tmp})
      v->resize(n);
    ws.sat.resize(n);
  }
  if (ws.dC_dr.rows() != m || ws.dC_dr.cols() != T + 1) ws.dC_dr.resize(m, T + 1);
  ws.dC_dr.setZero();
  report = AdjointReport{};
  const double alpha = c.options().ik.null_space_gain * r.dt;
  const double lambda = c.options().ik.damping;
  // The joint metric without saturation (for re-solving a scaled step's first, free solve).
  ws.w_full.setOnes(n);
  if (c.options().ik.weights.size() == n) ws.w_full = c.options().ik.weights.cwiseInverse();
  const Eigen::VectorXd& w_full = ws.w_full;

  ws.lam = G.col(T);
  for (int t = T - 1; t >= 0; --t) {
    const auto J = r.J(t);
    const auto Wd = r.winv.col(t);  // effective W⁻¹ diagonal
    const double s = r.scale[t];
    ws.sat = r.saturation.col(t);
    const bool saturated = (ws.sat.array() != 0).any();
    const bool scaled = s < 1.0;
    report.scaled_steps += scaled;
    report.saturated_steps += saturated;
    // The step's factor A = L Lᵀ as recorded by the rollout (no refactorisation).
    const auto L = r.cholesky.middleCols(static_cast<Eigen::Index>(t) * m, m);
    ws.dq = r.q.col(t + 1) - r.q.col(t);
    ws.mu.setZero(n);
    ForwardKinematics(model, *ws.data, r.q.col(t));
    if (!scaled) {
      StepAdjoint(c, links, r, t, J, Wd, L, ws.lam, r.y.col(t), ws.dq, 1.0, alpha, saturated ? &ws.sat : nullptr, ws);
    } else {
      // δq depends on s = v_max,k Δt / |δq⁰_k|, δq⁰ the first solve (all joints free), which the
      // rollout does not record: factorise it here from the recorded J.
      const int k = r.scale_joint[t];
      ws.z0 = alpha * w_full.cwiseProduct(r.secondary_gradient.col(t));
      ws.JW.noalias() = J * w_full.asDiagonal();
      ws.A0.noalias() = ws.JW * J.transpose();
      ws.A0.diagonal().array() += lambda;
      ws.llt0.compute(ws.A0);
      ws.rhs = r.error.col(t) * c.options().feedback_gain;
      ws.rhs.noalias() += J * ws.z0;
      ws.y0 = ws.rhs;
      ws.llt0.solveInPlace(ws.y0);
      ws.tmp.noalias() = J.transpose() * ws.y0;
      ws.dq0 = w_full.cwiseProduct(ws.tmp) - ws.z0;
      double sigma;  // Λᵀ ∂δq/∂s
      if (!saturated) {
        sigma = ws.lam.dot(ws.dq0);
      } else {
        ++report.scaled_and_saturated_steps;
        // Fixed-s part: the saturated solve with feedback s·e and null-space rate s·α.
        StepAdjoint(c, links, r, t, J, Wd, L, ws.lam, r.y.col(t), ws.dq, s, s * alpha, &ws.sat, ws);
        // ∂δq/∂s = (δq − δq_β)/s with δq_β = β − W⁻¹_eff Jᵀ A⁻¹ J β, the saturated joints' part.
        const auto beta = r.saturated_step.col(t);
        ws.beta_w.noalias() = J * beta;
        SolveWithFactor(L, ws.beta_w);
        ws.tmp.noalias() = J.transpose() * ws.beta_w;
        ws.dq_beta = beta - Wd.cwiseProduct(ws.tmp);
        sigma = ws.lam.dot(ws.dq - ws.dq_beta) / s;
      }
      // ds = −(s/δq⁰_k) dδq⁰_k: seed the free solve; without saturation add s·Λ for δq = s δq⁰.
      if (saturated)
        ws.lam0.setZero();
      else
        ws.lam0 = s * ws.lam;
      ws.lam0[k] -= sigma * s / ws.dq0[k];
      StepAdjoint(c, links, r, t, J, w_full, ws.llt0.matrixLLT(), ws.lam0, ws.y0, ws.dq0, 1.0, alpha, nullptr, ws);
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
