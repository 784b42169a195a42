#include "solver/rollout.h"

#include "model/error.h"

#include <cmath>
#include <limits>

namespace motif {
namespace {

template <typename M>
void Size(M& a, Eigen::Index rows, Eigen::Index cols) {
  if (a.rows() != rows || a.cols() != cols) a.resize(rows, cols);
}

void Prepare(RolloutResult& r, int n, int m, int T, bool record) {
  r.steps = T;
  r.nq = n;
  r.m = m;
  Size(r.time, T + 1, 1);
  Size(r.q, n, T + 1);
  Size(r.qdot, n, T + 1);
  Size(r.x, m, T + 1);
  Size(r.reference, m, T + 1);
  Size(r.reference_velocity, m, T + 1);
  Size(r.target, m, T);
  r.active.resize(T);
  Size(r.error, m, T);
  Size(r.secondary_value, T, 1);
  const int Tr = record ? T : 0;
  Size(r.jacobian, m, static_cast<Eigen::Index>(n) * Tr);
  Size(r.cholesky, m, static_cast<Eigen::Index>(m) * Tr);
  Size(r.y, m, Tr);
  Size(r.winv, n, Tr);
  Size(r.z, n, Tr);
  Size(r.secondary_gradient, n, Tr);
  Size(r.scale, Tr, 1);
  r.scale_joint.resize(Tr);
  Size(r.saturation, n, Tr);
  Size(r.saturated_step, n, Tr);
}

}  // namespace

void Rollout(Controller& controller, const Eigen::Ref<const Eigen::VectorXd>& q0,
             const Eigen::Ref<const Eigen::VectorXd>& qdot0, const RolloutOptions& options, RolloutResult* out) {
  if (!out) throw InputError("rollout: result pointer is null");
  if (options.steps < 0) throw InputError("rollout: steps must be >= 0, got " + std::to_string(options.steps));
  if (!(options.dt > 0.0) || !std::isfinite(options.dt))
    throw InputError("rollout: dt must be > 0, got " + std::to_string(options.dt));
  controller.Reset(q0, qdot0);
  const int n = controller.nq(), m = controller.task_dim(), T = options.steps;
  const double dt = options.dt;
  RolloutResult& r = *out;
  Prepare(r, n, m, T, options.record);
  r.dt = dt;
  r.scaled_steps = r.saturated_steps = r.clamped_steps = 0;

  const IkSolver& ik = controller.ik();
  const Attractor& att = controller.attractor();
  r.time[0] = 0.0;
  r.q.col(0) = controller.q();
  r.qdot.col(0) = controller.qdot();
  r.x.col(0) = controller.task_values();
  r.reference.col(0) = att.reference();
  r.reference_velocity.col(0) = att.velocity();
  for (int t = 0; t < T; ++t) {
    controller.Step(dt);
    r.time[t + 1] = (t + 1) * dt;
    r.q.col(t + 1) = controller.q();
    r.qdot.col(t + 1) = controller.qdot();
    r.reference.col(t + 1) = att.reference();
    r.reference_velocity.col(t + 1) = att.velocity();
    r.target.col(t) = att.target();
    r.active[t] = att.last_active();
    r.error.col(t) = controller.task_error();
    r.secondary_value[t] = controller.secondary_value();
    if (t > 0) r.x.col(t) = controller.task_values();  // x_0 came from Reset (same q)
    if (ik.scale() < 1.0) ++r.scaled_steps;
    if (ik.num_saturated() > 0) ++r.saturated_steps;
    if (ik.num_clamped() > 0) ++r.clamped_steps;
    if (options.record) {
      r.jacobian.middleCols(static_cast<Eigen::Index>(t) * n, n) = controller.jacobian();
      r.cholesky.middleCols(static_cast<Eigen::Index>(t) * m, m) = ik.llt().matrixLLT();
      r.y.col(t) = ik.y();
      r.winv.col(t) = ik.winv();
      r.z.col(t) = ik.z();
      r.secondary_gradient.col(t) = controller.secondary_gradient();
      r.scale[t] = ik.scale();
      r.scale_joint[t] = ik.scale_joint();
      r.saturation.col(t) = ik.saturation();
      r.saturated_step.col(t) = ik.saturated_step();
    }
  }
  // Task values at the final state.
  Eigen::Ref<Eigen::VectorXd> x_T = r.x.col(T);
  controller.CurrentTaskValues(x_T);

  // Summaries.
  const Eigen::VectorXd& lo = ik.lower();
  const Eigen::VectorXd& hi = ik.upper();
  const Eigen::VectorXd& vmax = ik.velocity_limit();
  double dist = std::numeric_limits<double>::infinity(), ratio = 0.0;
  for (int t = 0; t <= T; ++t)
    for (int i = 0; i < n; ++i) {
      if (std::isfinite(lo[i])) dist = std::min(dist, r.q(i, t) - lo[i]);
      if (std::isfinite(hi[i])) dist = std::min(dist, hi[i] - r.q(i, t));
      if (t > 0 && std::isfinite(vmax[i])) ratio = std::max(ratio, std::abs(r.qdot(i, t)) / vmax[i]);
    }
  r.min_limit_distance = dist;
  r.max_velocity_ratio = ratio;
}

RolloutResult Rollout(Controller& controller, const Eigen::Ref<const Eigen::VectorXd>& q0,
                      const RolloutOptions& options) {
  RolloutResult r;
  Rollout(controller, q0, Eigen::VectorXd(), options, &r);
  return r;
}

}  // namespace motif
