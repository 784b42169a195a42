#include "solver/optim/movement_problem.h"

#include "model/error.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace motif::opt {

const char* GradientModeName(GradientMode mode) {
  return mode == GradientMode::kAdjoint ? "adjoint" : "finite-difference";
}

MovementProblem::MovementProblem(MovementSetup setup) : setup_(std::move(setup)) {
  const std::string n = "movement problem '" + setup_.name + "'";
  if (!setup_.controller) throw InputError(n + ": no controller");
  const Controller& c = *setup_.controller;
  const int K = c.attractor().num_via_points();
  const int d = static_cast<int>(setup_.rows.size());
  if (K < 1) throw InputError(n + ": the controller has no via-points");
  if (d < 1) throw InputError(n + ": no task rows to optimise");
  for (int r : setup_.rows)
    if (r < 0 || r >= c.task_dim())
      throw InputError(n + ": task row " + std::to_string(r) + " out of range (controller has " +
                       std::to_string(c.task_dim()) + ")");
  auto check = [&](const Eigen::MatrixXd& m, const char* what) {
    if (m.rows() != d || m.cols() != K)
      throw InputError(n + ": " + what + " must be " + std::to_string(d) + "x" + std::to_string(K) + ", got " +
                       std::to_string(m.rows()) + "x" + std::to_string(m.cols()));
  };
  check(setup_.initial, "initial via-points");
  check(setup_.lower, "lower bounds");
  check(setup_.upper, "upper bounds");
  if (!setup_.initial.allFinite()) throw InputError(n + ": initial via-points must be finite");
  if (!((setup_.lower.array() <= setup_.initial.array()) && (setup_.initial.array() <= setup_.upper.array())).all())
    throw InputError(n + ": the initial via-points must lie within their bounds");
  if (setup_.q_start.size() != c.nq())
    throw InputError(n + ": start configuration has " + std::to_string(setup_.q_start.size()) + " entries, expected " +
                     std::to_string(c.nq()));
  for (const auto& t : setup_.state_terms)
    if (!t.term || !(t.weight >= 0)) throw InputError(n + ": every cost term needs a weight >= 0");
  for (const auto& t : setup_.trajectory_terms)
    if (!t.term || !(t.weight >= 0)) throw InputError(n + ": every cost term needs a weight >= 0");
  if (setup_.gradient == GradientMode::kAdjoint && !setup_.adjoint)
    throw InputError(n + ": the adjoint gradient was asked for but no rollout adjoint is available");
  if (!(setup_.fd_step > 0)) throw InputError(n + ": fd_step must be > 0");
  targets_ = c.attractor().resolved_targets();
  data_ = std::make_unique<Data>(c.model());
  for (const auto& t : setup_.state_terms) terms_.emplace_back(t.term->name(), 0.0);
  for (const auto& t : setup_.trajectory_terms) terms_.emplace_back(t.term->name(), 0.0);
  values_.assign(terms_.size(), 0.0);
}

Eigen::VectorXd MovementProblem::Flatten(const Eigen::MatrixXd& m) {
  Eigen::VectorXd v(m.size());
  for (int k = 0; k < m.cols(); ++k) v.segment(k * m.rows(), m.rows()) = m.col(k);
  return v;
}

Eigen::MatrixXd MovementProblem::Unflatten(const Eigen::VectorXd& theta) const {
  const int d = via_point_dim(), K = num_via_points();
  if (theta.size() != d * K)
    throw InputError("movement problem '" + setup_.name + "': expected " + std::to_string(d * K) + " variables, got " +
                     std::to_string(theta.size()));
  Eigen::MatrixXd m(d, K);
  for (int k = 0; k < K; ++k) m.col(k) = theta.segment(k * d, d);
  return m;
}

bool MovementProblem::has_hessian_model() const {
  // Finite-difference gradients mean no analytic derivative information at all: Ipopt falls back
  // to its limited-memory Hessian and lm to its damped-BFGS model. (The model's sensitivities
  // also need the per-step record, which only the adjoint's rollouts keep.)
  if (setup_.gradient != GradientMode::kAdjoint) return false;
  const int nq = setup_.controller->nq();
  for (const auto& t : setup_.state_terms)
    if (t.term->num_roots(setup_.controller->model()) < 0) return false;
  for (const auto& t : setup_.trajectory_terms)
    if (t.term->num_step_roots(nq) < 0) return false;
  return true;
}

void MovementProblem::Accumulate(const Roots& r, double weight, Eigen::Index offset, RootVector* out) {
  // Only the first r.cols columns of J_ρ can be nonzero (RolloutSensitivity::active_columns).
  if (r.count == 0 || weight == 0.0) return;
  if (r.cols > 0)
    B_.topLeftCorner(r.cols, r.cols).selfadjointView<Eigen::Lower>().rankUpdate(r.Filled().transpose(), 2.0 * weight);
  if (!out) return;
  const double c = std::sqrt(weight);
  for (int i = 0; i < r.count; ++i) {
    (*out->rho)[offset + r.index[i]] = c * r.rho[i];
    out->J->row(offset + r.index[i]).head(r.cols) = c * r.D.row(i).head(r.cols);
  }
}

double MovementProblem::Run(const Eigen::VectorXd& theta, bool want_state_gradient, bool want_model,
                            RootVector* roots) {
  const int d = via_point_dim(), K = num_via_points();
  Controller& c = *setup_.controller;
  if (!(have_rollout_ && rollout_theta_.size() == theta.size() && rollout_theta_ == theta)) {
    for (int k = 0; k < K; ++k)
      for (int j = 0; j < d; ++j) targets_(setup_.rows[j], k) = theta[k * d + j];
    c.SetViaPointTargets(targets_);
    have_rollout_ = false;  // stays false if the rollout throws
    Rollout(c, setup_.q_start, Eigen::VectorXd(), setup_.rollout, &rollout_);
    rollout_theta_ = theta;
    have_rollout_ = true;
  }
  const Model& model = c.model();
  const int T = rollout_.steps;
  if (want_state_gradient) {
    if (G_.rows() != model.nq() || G_.cols() != T + 1) G_.resize(model.nq(), T + 1);
    G_.setZero();
  }
  std::fill(values_.begin(), values_.end(), 0.0);
  if (gcol_.size() != model.nq()) gcol_.resize(model.nq());
  // Offsets of the terms' blocks in the root vector (GaussNewtonRoots).
  std::vector<Eigen::Index> offset;
  if (roots) {
    Eigen::Index o = 0;
    for (const auto& w : setup_.state_terms) {
      offset.push_back(o);
      o += static_cast<Eigen::Index>(T + 1) * w.term->num_roots(model);
    }
    for (const auto& w : setup_.trajectory_terms) {
      offset.push_back(o);
      o += static_cast<Eigen::Index>(T) * w.term->num_step_roots(model.nq());
    }
    roots->rho->setZero(o);
    roots->J->setZero(o, num_variables());
  }
  if (want_model) {
    sens_.Start(c, rollout_, setup_.rows);
    const int P = num_variables();
    if (B_.rows() != P || B_.cols() != P) B_.resize(P, P);
    B_.setZero();
  }
  for (int t = 0; t <= T; ++t) {
    ForwardKinematics(model, *data_, rollout_.q.col(t));
    const State s{model, *data_, setup_.links, t, T, rollout_.dt};
    for (std::size_t i = 0; i < setup_.state_terms.size(); ++i) {
      const WeightedStateTerm& w = setup_.state_terms[i];
      if (want_model) {
        gcol_.setZero();
        values_[i] += w.weight * w.term->EvaluateRoots(s, want_state_gradient ? &gcol_ : nullptr,
                                                       sens_.S().leftCols(sens_.active_columns()), roots_);
        if (want_state_gradient) G_.col(t) += w.weight * gcol_;
        Accumulate(roots_, w.weight, roots ? offset[i] + static_cast<Eigen::Index>(t) * w.term->num_roots(model) : 0,
                   roots);
      } else if (want_state_gradient) {
        gcol_.setZero();
        values_[i] += w.weight * w.term->Evaluate(s, &gcol_);
        G_.col(t) += w.weight * gcol_;
      } else {
        values_[i] += w.weight * w.term->Evaluate(s, nullptr);
      }
    }
    if (!want_model) continue;
    // Step roots of t−1 → t (S_prev_ = S_{t−1}), then S_t → S_{t+1}.
    if (t > 0)
      for (std::size_t i = 0; i < setup_.trajectory_terms.size(); ++i) {
        const WeightedTrajectoryTerm& w = setup_.trajectory_terms[i];
        const int Pa = sens_.active_columns();  // S_{t−1}'s columns beyond are zero too
        w.term->StepRoots(rollout_.q.col(t - 1), rollout_.q.col(t), rollout_.dt, S_prev_.leftCols(Pa),
                          sens_.S().leftCols(Pa), roots_);
        const std::size_t slot = setup_.state_terms.size() + i;
        Accumulate(roots_, w.weight,
                   roots ? offset[slot] + static_cast<Eigen::Index>(t - 1) * w.term->num_step_roots(model.nq()) : 0,
                   roots);
      }
    if (t < T) {
      S_prev_ = sens_.S();
      sens_.Step(c, rollout_, *data_, setup_.links, setup_.sensitivity);
    }
  }
  for (std::size_t i = 0; i < setup_.trajectory_terms.size(); ++i) {
    const WeightedTrajectoryTerm& w = setup_.trajectory_terms[i];
    const std::size_t slot = setup_.state_terms.size() + i;
    if (want_state_gradient) {
      if (Gt_.rows() != model.nq() || Gt_.cols() != T + 1) Gt_.resize(model.nq(), T + 1);
      Gt_.setZero();
      values_[slot] = w.weight * w.term->Evaluate(rollout_.q, rollout_.dt, &Gt_);
      G_ += w.weight * Gt_;
    } else {
      values_[slot] = w.weight * w.term->Evaluate(rollout_.q, rollout_.dt, nullptr);
    }
  }
  double total = 0.0;
  for (std::size_t i = 0; i < terms_.size(); ++i) {
    terms_[i].second = values_[i];
    total += values_[i];
  }
  return total;
}

double MovementProblem::DoEvaluate(const Eigen::VectorXd& theta, Eigen::VectorXd* grad) {
  if (!grad) return Run(theta, false);
  const int d = via_point_dim(), K = num_via_points();
  if (setup_.gradient == GradientMode::kAdjoint) {
    const double f = Run(theta, true);
    setup_.adjoint(*setup_.controller, rollout_, G_, &dtargets_);
    for (int k = 0; k < K; ++k)
      for (int j = 0; j < d; ++j) (*grad)[k * d + j] = dtargets_(setup_.rows[j], k);
    return f;
  }
  th_ = theta;
  for (int i = 0; i < theta.size(); ++i) {
    th_[i] = theta[i] + setup_.fd_step;
    const double fp = Run(th_, false);
    th_[i] = theta[i] - setup_.fd_step;
    const double fm = Run(th_, false);
    th_[i] = theta[i];
    (*grad)[i] = (fp - fm) / (2 * setup_.fd_step);
  }
  return Run(theta, false);
}

double MovementProblem::DoEvaluateWithModel(const Eigen::VectorXd& theta, Eigen::VectorXd& grad, Eigen::MatrixXd& B) {
  const int d = via_point_dim(), K = num_via_points();
  if (setup_.gradient == GradientMode::kAdjoint) {
    const double f = Run(theta, true, true);
    setup_.adjoint(*setup_.controller, rollout_, G_, &dtargets_);
    for (int k = 0; k < K; ++k)
      for (int j = 0; j < d; ++j) grad[k * d + j] = dtargets_(setup_.rows[j], k);
    B = B_.selfadjointView<Eigen::Lower>();
    return f;
  }
  throw std::logic_error("movement problem '" + setup_.name + "': no second-order model with finite-difference gradients");
}

void MovementProblem::GaussNewtonRoots(const Eigen::VectorXd& theta, Eigen::VectorXd& rho, Eigen::MatrixXd& J_rho) {
  if (!has_hessian_model())
    throw std::logic_error("movement problem '" + setup_.name + "': a term has no least-squares form");
  if (theta.size() != num_variables() || !theta.allFinite())
    throw InputError("movement problem '" + setup_.name + "': bad via-point vector");
  RootVector out{&rho, &J_rho};
  Run(theta, false, true, &out);
}

MovementEvaluation MovementProblem::EvaluateDetailed(const Eigen::VectorXd& theta) {
  if (theta.size() != num_variables() || !theta.allFinite())
    throw InputError("movement problem '" + setup_.name + "': bad via-point vector");
  MovementEvaluation e;
  e.total = Run(theta, false);
  e.terms = terms_;
  e.rollout = rollout_;
  return e;
}

std::vector<std::pair<std::string, double>> MovementProblem::Breakdown(const Eigen::VectorXd& theta) {
  const MovementEvaluation e = EvaluateDetailed(theta);
  auto out = e.terms;
  out.insert(out.begin(), {"total", e.total});
  return out;
}

}  // namespace motif::opt
