// Levenberg–Marquardt backend ("lm"): a damped Newton method on the problem's second-order
// model (the Gauss–Newton Hessian of a sum of squares: Problem::EvaluateWithModel) with simple
// bounds, written for the few-variable via-point problem (backend.h documents it).
#include "solver/optim/backend.h"
#include "solver/optim/box_model.h"

#include "model/error.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace motif::opt {
namespace {

// Damping schedule (relative to the model's diagonal): after a good step μ shrinks by at most
// kShrink; after a rejected one it grows by ν = 2, 4, 8, … and to at least kMinReject.
constexpr double kShrink = 0.1;
constexpr double kMinReject = 1e-3;

struct Point {
  Eigen::VectorXd x, g;
  Eigen::MatrixXd B;
  double f = 0.0;
};

// Damped BFGS update of B for problems without a model (s = step, v = change of the gradient;
// Powell's damping keeps B positive definite).
void BfgsUpdate(Eigen::MatrixXd& B, const Eigen::VectorXd& s, const Eigen::VectorXd& v) {
  const Eigen::VectorXd Bs = B * s;
  const double sBs = s.dot(Bs), sv = s.dot(v);
  if (!(sBs > 0)) return;
  const double theta = sv >= 0.2 * sBs ? 1.0 : 0.8 * sBs / (sBs - sv);
  const Eigen::VectorXd r = theta * v + (1 - theta) * Bs;
  const double sr = s.dot(r);
  if (!(sr > 0)) return;
  B += r * r.transpose() / sr - Bs * Bs.transpose() / sBs;
}

}  // namespace

SolveResult SolveLevenbergMarquardt(Problem& problem, const Eigen::VectorXd& x0, const SolverOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  const int n = problem.num_variables();
  const Eigen::VectorXd lo = problem.lower_bounds(), hi = problem.upper_bounds();
  const bool model = problem.has_hessian_model();
  double tau = 1e-3;  // initial damping μ₀, relative to the model's diagonal (Marquardt's scaling)
  if (auto it = options.extra.find("initial_damping"); it != options.extra.end()) tau = std::strtod(it->second.c_str(), nullptr);

  SolveResult r;
  r.solver = "lm";
  r.x = x0;
  r.cost = NAN;
  Point cur, trial;
  // One evaluation: f, ∇f and the model (or f, ∇f for the BFGS fallback).
  auto evaluate = [&](Point& p) {
    if (model)
      p.f = problem.EvaluateWithModel(p.x, &p.g, &p.B);
    else
      p.f = problem.Evaluate(p.x, &p.g);
  };
  auto time_up = [&] { return options.time_limit > 0 && elapsed() > options.time_limit; };
  try {
    cur.x = x0;
    evaluate(cur);
    if (!model) cur.B = Eigen::MatrixXd::Identity(n, n) * std::max(1.0, cur.g.norm());
    r.x = cur.x;
    r.cost = cur.f;
    if (options.record_history) r.history.push_back(cur.f);

    const double diag_max = std::max(cur.B.diagonal().cwiseAbs().maxCoeff(), 1e-12);
    double mu = tau, nu = 2.0;
    Eigen::VectorXd step(n), p(n), pg(n);
    BoxModelStep box;
    r.status = SolveStatus::kIterationLimit;
    r.message = "lm: evaluation limit reached";
    int rejected_in_row = 0;
    while (true) {
      // Projected gradient: zero at a point that satisfies the bound-constrained optimality test.
      pg = cur.x - (cur.x - cur.g).cwiseMax(lo).cwiseMin(hi);
      const double gnorm = pg.cwiseAbs().maxCoeff();
      if (gnorm <= 1e-12 * (1.0 + std::abs(cur.f))) {
        r.status = SolveStatus::kConverged;
        r.message = "lm: projected gradient is zero";
        break;
      }
      // The damped model's minimiser over the box (box_model.h): Marquardt's scaling, the
      // damping proportional to the model's own diagonal (floored).
      const bool factorised = box.Compute(cur.x, cur.g, cur.B, lo, hi, mu, 1e-9 * diag_max, p);
      if (!factorised) {
        mu = std::max(mu * nu, kMinReject);
        nu *= 2;
        if (!(mu < 1e20)) {
          r.status = SolveStatus::kFailed;
          r.message = "lm: the damped model is not positive definite";
          break;
        }
        continue;
      }
      trial.x = (cur.x + p).cwiseMax(lo).cwiseMin(hi);
      step = trial.x - cur.x;
      const double predicted = BoxModelStep::PredictedDecrease(cur.g, cur.B, step);
      if (step.norm() <= 1e-12 * (1.0 + cur.x.norm()) || !(predicted > 0)) {
        if (rejected_in_row == 0 && step.norm() <= 1e-12 * (1.0 + cur.x.norm())) {
          r.status = SolveStatus::kConverged;
          r.message = "lm: step below 1e-12 relative";
          break;
        }
        mu *= nu;
        nu *= 2;
        ++rejected_in_row;
        if (!(mu < 1e20)) {
          r.status = SolveStatus::kStalled;
          r.message = "lm: no descent step found (damping at its limit)";
          break;
        }
        continue;
      }
      // The model's predicted decrease from here is below the tolerance: converged.
      if (predicted <= options.tolerance * std::max(std::abs(cur.f), 1e-12) && rejected_in_row == 0) {
        r.status = SolveStatus::kConverged;
        r.message = "lm: predicted decrease below the tolerance";
        break;
      }
      if (problem.evaluations() >= options.max_iterations) break;
      if (time_up()) {
        r.status = SolveStatus::kTimeLimit;
        r.message = "lm: stopped at the time limit";
        break;
      }
      evaluate(trial);
      ++r.iterations;
      const double rho = (cur.f - trial.f) / predicted;
      if (trial.f < cur.f) {
        const double decrease = cur.f - trial.f;
        if (!model) {
          trial.B = cur.B;
          BfgsUpdate(trial.B, step, trial.g - cur.g);
        }
        std::swap(cur, trial);
        r.x = cur.x;
        r.cost = cur.f;
        if (options.record_history) r.history.push_back(cur.f);
        mu *= std::max(kShrink, 1.0 - std::pow(2.0 * rho - 1.0, 3));
        nu = 2.0;
        rejected_in_row = 0;
        if (decrease <= options.tolerance * std::max(std::abs(cur.f), 1e-12)) {
          r.status = SolveStatus::kConverged;
          r.message = "lm: relative decrease below the tolerance";
          break;
        }
      } else {
        if (!model) BfgsUpdate(cur.B, step, trial.g - cur.g);
        // A damping far below 1 hardly changes the step: start the increase from kMinReject.
        mu = std::max(mu * nu, kMinReject);
        nu *= 2;
        ++rejected_in_row;
      }
    }
  } catch (const NonFiniteCost& e) {
    r.status = SolveStatus::kFailed;
    r.message = std::string("lm: stopped, ") + e.what();
  }
  if (!std::isfinite(r.cost)) r.x = x0;
  r.wall_time_s = elapsed();
  return r;
}

}  // namespace motif::opt
