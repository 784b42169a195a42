// Ipopt adapter: translates Problem to Ipopt's TNLP (bounds only, no constraints; the
// problem's second-order model as Ipopt's exact Hessian when it has one, else Ipopt's
// limited-memory quasi-Newton Hessian) and Ipopt's outcome to SolveResult. Adds nothing to the
// problem. One process-wide lock serialises every Ipopt solve (backend.h, "Solving in
// parallel").
#include "solver/optim/backend.h"

#include "model/error.h"

#include "solver/optim/box_model.h"

#include <IpDenseVector.hpp>
#include <IpIpoptApplication.hpp>
#include <IpIpoptData.hpp>
#include <IpIteratesVector.hpp>
#include <IpTNLP.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <mutex>
#include <utility>
#include <vector>

namespace motif::opt {
namespace {

using Ipopt::Index;
using Ipopt::Number;

class Adapter : public Ipopt::TNLP {
 public:
  Adapter(Problem& problem, const Eigen::VectorXd& x0, const SolverOptions& options, bool exact_hessian)
      : problem_(problem),
        x0_(x0),
        options_(options),
        exact_hessian_(exact_hessian),
        start_(std::chrono::steady_clock::now()) {
    best_x_ = x0;
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& style) override {
    n = problem_.num_variables();
    m = 0;
    nnz_jac_g = 0;
    nnz_h_lag = exact_hessian_ ? n * (n + 1) / 2 : 0;
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index, Number*, Number*) override {
    const Eigen::VectorXd lo = problem_.lower_bounds(), hi = problem_.upper_bounds();
    for (Index i = 0; i < n; ++i) {
      x_l[i] = std::isfinite(lo[i]) ? lo[i] : -1e20;
      x_u[i] = std::isfinite(hi[i]) ? hi[i] : 1e20;
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    if (init_x)
      for (Index i = 0; i < n; ++i) x[i] = x0_[i];
    return true;
  }

  // With the exact Hessian, a trial point's value is evaluated together with its gradient and
  // model (one rollout, one pass over the steps for all three) while the last trial point was
  // accepted, i.e. Ipopt asked for its gradient next: in this problem class almost every trial
  // is (stack_obstacle: 25 values for 24 iterations), and a value alone followed by the gradient
  // at the same point runs the cost pass twice. After a rejected trial the line search is
  // backtracking, and the next trial gets its value alone.
  bool eval_f(Index n, const Number* x, bool, Number& obj_value) override {
    return Guard([&] {
      const Eigen::Map<const Eigen::VectorXd> xv(x, n);
      if (have_f_ && xv == f_x_) {
        obj_value = f_;
        return;
      }
      if (have_f_ && !gradient_asked_) last_trial_accepted_ = false;  // the last value's trial was rejected
      f_x_ = xv;
      if (have_g_ && xv == g_x_) {
        f_ = g_f_;
      } else if (exact_hessian_ && last_trial_accepted_) {
        Gradient(xv);
        f_ = g_f_;
      } else {
        f_ = problem_.Evaluate(f_x_, nullptr);
        Track(f_x_, f_);
      }
      have_f_ = true;
      gradient_asked_ = false;
      obj_value = f_;
    });
  }

  bool eval_grad_f(Index n, const Number* x, bool, Number* grad_f) override {
    return Guard([&] {
      const Eigen::Map<const Eigen::VectorXd> xv(x, n);
      if (!(have_g_ && xv == g_x_)) Gradient(xv);
      Eigen::Map<Eigen::VectorXd>(grad_f, n) = grad_;
      if (have_f_ && xv == f_x_ && !gradient_asked_) {
        gradient_asked_ = true;
        last_trial_accepted_ = true;
      }
    });
  }

  // The Hessian of the Lagrangian is obj_factor · B (no constraints): the lower triangle, row
  // by row.
  bool eval_h(Index n, const Number* x, bool, Number obj_factor, Index, const Number*, bool, Index nele_hess,
              Index* iRow, Index* jCol, Number* values) override {
    if (!exact_hessian_ || nele_hess != n * (n + 1) / 2) return false;
    if (!values) {
      Index k = 0;
      for (Index i = 0; i < n; ++i)
        for (Index j = 0; j <= i; ++j) {
          iRow[k] = i;
          jCol[k] = j;
          ++k;
        }
      return true;
    }
    return Guard([&] {
      const Eigen::Map<const Eigen::VectorXd> xv(x, n);
      if (!(have_g_ && xv == g_x_)) Gradient(xv);
      Index k = 0;
      for (Index i = 0; i < n; ++i)
        for (Index j = 0; j <= i; ++j) values[k++] = obj_factor * B_(i, j);
    });
  }

  bool eval_g(Index, const Number*, bool, Index, Number*) override { return true; }
  bool eval_jac_g(Index, const Number*, bool, Index, Index, Index*, Index*, Number*) override { return true; }

  bool intermediate_callback(Ipopt::AlgorithmMode, Index iter, Number obj_value, Number, Number, Number, Number,
                             Number, Number, Number, Index, const Ipopt::IpoptData* ip_data,
                             Ipopt::IpoptCalculatedQuantities*) override {
    iterations_ = iter;
    if (options_.record_history) history_.push_back(obj_value);
    if (options_.time_limit > 0 && Elapsed() > options_.time_limit) time_out_ = true;
    // With the exact (Gauss–Newton) Hessian: converged when the model at the iterate predicts
    // a decrease below tolerance·|f| for its minimiser over the box (the lm backend's test,
    // box_model.h). The iterate's gradient and model are at hand: Ipopt asked for the gradient
    // there for its own convergence test.
    if (exact_hessian_ && options_.tolerance >= kFlatMinTolerance && ModelPredictsConvergence(ip_data)) {
      model_converged_ = true;
      return false;
    }
    // With the exact (Gauss–Newton) Hessian: the request's tolerance is a relative tolerance on
    // the cost, so stop when the cost stayed within it over the last kFlatIterations
    // iterations (Ipopt's own test is on the scaled gradient, which a cost with switches in its
    // rollout may never meet). Not in limited-memory mode, whose early iterates can stall far
    // from the optimum. Only for tolerances ≥ kFlatMinTolerance: a cost sums hundreds of steps,
    // so a tighter test on its change is below its own round-off; then Ipopt's test decides.
    costs_.push_back(obj_value);
    const std::size_t k = costs_.size();
    if (exact_hessian_ && options_.tolerance >= kFlatMinTolerance && k > kFlatIterations) {
      const auto last = costs_.end() - static_cast<std::ptrdiff_t>(kFlatIterations + 1);
      const auto [lo, hi] = std::minmax_element(last, costs_.end());
      if (*hi - *lo <= options_.tolerance * std::max(1.0, std::abs(obj_value))) flat_ = true;
    }
    return !Stopped() && !flat_;
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number*, const Number*, Index,
                         const Number*, const Number*, Number obj_value, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    final_x_ = Eigen::Map<const Eigen::VectorXd>(x, n);
    final_f_ = obj_value;
    have_final_ = final_x_.allFinite() && std::isfinite(final_f_);
  }

  double Elapsed() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

  Problem& problem_;
  Eigen::VectorXd x0_;
  SolverOptions options_;
  bool exact_hessian_;
  Eigen::MatrixXd B_;
  std::chrono::steady_clock::time_point start_;
  Eigen::VectorXd f_x_, g_x_, grad_, best_x_, final_x_;
  double f_ = 0, g_f_ = 0, best_f_ = INFINITY, final_f_ = 0;
  // Whether Ipopt asked for the gradient at the last value's point (the trial was accepted).
  bool gradient_asked_ = false, last_trial_accepted_ = true;
  bool have_f_ = false, have_g_ = false, have_final_ = false, time_out_ = false, non_finite_ = false;
  int iterations_ = 0;
  std::vector<double> history_, costs_;
  static constexpr std::size_t kFlatIterations = 3;
  static constexpr double kFlatMinTolerance = 1e-12;
  bool flat_ = false;  // stopped: the cost changed less than the tolerance
  std::string error_;
  std::exception_ptr exception_;  // thrown by the problem: rethrown by SolveIpopt

  bool Stopped() const { return time_out_ || non_finite_ || exception_; }
  bool model_converged_ = false;  // stopped: the model's predicted decrease is below the tolerance

 private:
  // Runs one evaluation unless the solve is to stop: at the time limit (checked before every
  // evaluation), after a non-finite cost (a failed solve) or after an exception of the
  // problem's (rethrown after Ipopt returns). A false return makes Ipopt back off; the next
  // intermediate_callback then ends the solve.
  template <class F>
  bool Guard(F&& f) {
    if (!Stopped() && options_.time_limit > 0 && Elapsed() > options_.time_limit) time_out_ = true;
    if (Stopped()) return false;
    try {
      f();
      return true;
    } catch (const NonFiniteCost& e) {
      error_ = e.what();
      non_finite_ = true;
    } catch (...) {
      exception_ = std::current_exception();
    }
    return false;
  }
  // ∇f (and the model B with an exact Hessian: the two come from one evaluation) at x.
  void Gradient(const Eigen::Map<const Eigen::VectorXd>& xv) {
    have_g_ = false;  // stays false if the evaluation throws
    g_x_ = xv;
    g_f_ = exact_hessian_ ? problem_.EvaluateWithModel(g_x_, &grad_, &B_) : problem_.Evaluate(g_x_, &grad_);
    have_g_ = true;
    Track(g_x_, g_f_);
  }
  // Whether the current iterate is the point of the last gradient evaluation and the model
  // there predicts a decrease below the tolerance.
  bool ModelPredictsConvergence(const Ipopt::IpoptData* ip_data) {
    if (!have_g_ || !ip_data || !std::isfinite(g_f_)) return false;
    const Ipopt::SmartPtr<const Ipopt::IteratesVector> curr = ip_data->curr();
    if (!Ipopt::IsValid(curr)) return false;
    const auto* x = dynamic_cast<const Ipopt::DenseVector*>(Ipopt::GetRawPtr(curr->x()));
    if (!x || x->Dim() != g_x_.size()) return false;  // e.g. fixed variables removed
    if (Eigen::Map<const Eigen::VectorXd>(x->ExpandedValues(), x->Dim()) != g_x_) return false;
    if (lo_.size() != g_x_.size()) {
      lo_ = problem_.lower_bounds();
      hi_ = problem_.upper_bounds();
    }
    const double diag_max = std::max(B_.diagonal().cwiseAbs().maxCoeff(), 1e-12);
    if (!box_.Compute(g_x_, grad_, B_, lo_, hi_, kModelDamping, kModelDamping * diag_max, step_)) return false;
    const double predicted = BoxModelStep::PredictedDecrease(grad_, B_, step_);
    return predicted >= 0 && predicted <= options_.tolerance * std::max(std::abs(g_f_), 1e-12);
  }
  static constexpr double kModelDamping = 1e-9;  // keeps a singular B factorisable
  BoxModelStep box_;
  Eigen::VectorXd lo_, hi_, step_;

  void Track(const Eigen::VectorXd& x, double f) {
    if (f < best_f_) {
      best_f_ = f;
      best_x_ = x;
    }
  }
};

bool SetOption(Ipopt::IpoptApplication& app, const std::string& key, const std::string& value) {
  // Validated against the allow-list already (backend.cc). The type is Ipopt's own: "10" for a
  // number option (obj_scaling_factor) is a number, not an integer, which Ipopt would refuse.
  Ipopt::SmartPtr<const Ipopt::RegisteredOption> option = app.RegOptions()->GetOption(key);
  const Ipopt::RegisteredOptionType type = Ipopt::IsValid(option) ? option->Type() : Ipopt::OT_Unknown;
  char* end = nullptr;
  if (type == Ipopt::OT_Integer) {
    const long iv = std::strtol(value.c_str(), &end, 10);
    return end && *end == '\0' && !value.empty() && app.Options()->SetIntegerValue(key, static_cast<Index>(iv));
  }
  if (type == Ipopt::OT_Number) {
    const double dv = std::strtod(value.c_str(), &end);
    return end && *end == '\0' && !value.empty() && app.Options()->SetNumericValue(key, dv);
  }
  return app.Options()->SetStringValue(key, value);
}

// Options for this problem class (bounds only, no constraints, a dense n × n Hessian model with
// n ≈ 12), set unless the request sets them itself. Measured on stack_obstacle (under load,
// docs in backend.h): without constraints a second-order correction only re-evaluates the cost
// at another trial point, so max_soc 0 (limited-memory: 379 → 327 evaluations, same optimum);
// mumps_mem_percent 5 (MUMPS's work-space reserve; the default 1000 changes nothing but memory);
// with the exact (Gauss–Newton) Hessian mu_strategy adaptive (27 iterations, 56 evaluations;
// monotone 30 and 63, same optimum) and bound_mult_init_method mu-based: the bound
// multipliers start at μ₀/(distance to the bound) rather than 1, so the barrier does not hold
// back the first Newton steps in a box that is seldom active. Over the four shipped requests
// and 24 generated variations (motif bench-gen … --count 6 --seed 5 per scene), with the
// model's convergence test: 193 → 183 iterations in all, no optimum worse than 1e-4 relative,
// stack_obstacle 21 → 16 (constant initial multipliers of 1e-6 or 1e-2, a weaker barrier
// through mu_init 1e-2 or obj_scaling_factor 10 or 100, or no NLP scaling each sent one of the
// rotate_box requests to the 100-iteration limit).
std::vector<std::pair<std::string, std::string>> DefaultIpoptOptions(bool exact) {
  std::vector<std::pair<std::string, std::string>> o{{"max_soc", "0"}, {"mumps_mem_percent", "5"}};
  if (exact) {
    o.emplace_back("mu_strategy", "adaptive");
    o.emplace_back("bound_mult_init_method", "mu-based");
  }
  return o;
}

std::mutex& IpoptMutex() {
  static std::mutex m;
  return m;
}

}  // namespace

SolveResult SolveIpopt(Problem& problem, const Eigen::VectorXd& x0, const SolverOptions& options) {
  // Ipopt 3.11.9 + MUMPS is not re-entrant: one solve at a time in this process.
  const std::lock_guard<std::mutex> lock(IpoptMutex());
  SolveResult r;
  r.solver = "ipopt";
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  // Exact (the problem's second-order model) unless the problem has none or the request asks
  // for Ipopt's limited-memory Hessian (option hessian_approximation).
  const auto asked = options.extra.find("hessian_approximation");
  const bool exact =
      problem.has_hessian_model() && (asked == options.extra.end() || asked->second == "exact");
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetStringValue("hessian_approximation", exact ? "exact" : "limited-memory");
  app->Options()->SetIntegerValue("max_iter", options.max_iterations);
  app->Options()->SetNumericValue("tol", options.tolerance);
  for (const auto& [key, value] : DefaultIpoptOptions(exact))
    if (!options.extra.count(key)) SetOption(*app, key, value);
  for (const auto& [key, value] : options.extra)
    if (key == "hessian_approximation") continue;  // set above
    else if (!SetOption(*app, key, value))
      throw InputError("solver option '" + key + "' = '" + value + "' rejected by Ipopt");
  if (app->Initialize() != Ipopt::Solve_Succeeded) {
    r.status = SolveStatus::kFailed;
    r.message = "Ipopt failed to initialise";
    r.x = x0;
    return r;
  }
  Ipopt::SmartPtr<Adapter> nlp = new Adapter(problem, x0, options, exact);
  const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
  r.wall_time_s = nlp->Elapsed();
  if (nlp->exception_) std::rethrow_exception(nlp->exception_);
  r.iterations = nlp->iterations_;
  r.history = nlp->history_;
  if (nlp->non_finite_) {
    // Stopped by a non-finite cost, whatever Ipopt made of the failed evaluations after it.
    r.status = SolveStatus::kFailed;
    r.message = "Ipopt: stopped, " + nlp->error_;
  } else if (nlp->time_out_) {
    r.status = SolveStatus::kTimeLimit;
    r.message = "Ipopt: stopped at the time limit";
  } else {
    switch (status) {
      case Ipopt::User_Requested_Stop:
        if (nlp->model_converged_) {
          r.status = SolveStatus::kConverged;
          r.message = "Ipopt: the model's predicted decrease is below the tolerance";
        } else if (nlp->flat_) {
          r.status = SolveStatus::kConverged;
          r.message = "Ipopt: the cost changed by less than the tolerance over 3 iterations";
        } else {
          r.status = SolveStatus::kFailed;
          r.message = "Ipopt: stopped";
        }
        break;
      case Ipopt::Solve_Succeeded:
        r.status = SolveStatus::kConverged;
        r.message = "Ipopt: optimal solution found";
        break;
      case Ipopt::Solved_To_Acceptable_Level:
        r.status = SolveStatus::kConverged;
        r.message = "Ipopt: solved to acceptable level";
        break;
      case Ipopt::Maximum_Iterations_Exceeded:
        r.status = SolveStatus::kIterationLimit;
        r.message = "Ipopt: maximum number of iterations exceeded";
        break;
      case Ipopt::Search_Direction_Becomes_Too_Small:
        // Ipopt could not make progress any more (its step is below round-off relative to x):
        // the best point, possibly near an optimum, but its convergence test did not pass.
        r.status = SolveStatus::kStalled;
        r.message = "Ipopt: search direction becomes too small";
        break;
      case Ipopt::Maximum_CpuTime_Exceeded:
        r.status = SolveStatus::kTimeLimit;
        r.message = "Ipopt: maximum CPU time exceeded";
        break;
      default:
        r.status = SolveStatus::kFailed;
        r.message = "Ipopt: return status " + std::to_string(static_cast<int>(status));
        if (!nlp->error_.empty()) r.message += " (" + nlp->error_ + ")";
        break;
    }
  }
  // Report Ipopt's final point when it has one, else the best point it evaluated.
  if (nlp->have_final_ && r.status != SolveStatus::kFailed) {
    r.x = nlp->final_x_;
    r.cost = nlp->final_f_;
  } else if (std::isfinite(nlp->best_f_)) {
    r.x = nlp->best_x_;
    r.cost = nlp->best_f_;
  } else {
    r.x = x0;
    r.cost = NAN;
  }
  return r;
}

}  // namespace motif::opt
