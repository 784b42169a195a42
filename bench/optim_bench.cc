// Optimiser benchmarks on the stack-with-obstacle request (service/requests/stack_obstacle.json):
//   Solve/<backend>/stack_obstacle  one whole solve per iteration (median over repetitions)
//   Rollout/stack_obstacle          one rollout with the per-step record (302 steps of 10 ms)
//   Gradient/stack_obstacle         one cost+gradient evaluation at a new point (rollout, cost
//                                   terms, reverse pass); counter gradient_over_rollout = its
//                                   time / a rollout's (central differences would need
//                                   2·K·d + 1 = 25 rollouts)
//   GradientAfterValue/stack_obstacle  the gradient at the point of the previous value
//                                   evaluation (what Ipopt and a line search ask): the kept
//                                   rollout is reused; counter over_rollout
//   CostValue/stack_obstacle        one cost evaluation at a new point (rollout + cost terms)
//   GaussNewton/stack_obstacle      one cost+gradient+Gauss–Newton Hessian evaluation at a new
//                                   point (Problem::EvaluateWithModel); counters over_rollout
//                                   (its time / a rollout's) and hessian_over_rollout (its time
//                                   minus a cost+gradient evaluation's, / a rollout's: what the
//                                   Hessian adds)
//   Solve/ipopt-lbfgs/stack_obstacle  Ipopt with its limited-memory Hessian (the variant a
//                                   request gets with hessian_approximation limited-memory)
// Points alternate between the primitive mean and a nearby θ, so no evaluation is served from
// the problem's kept rollout unless the benchmark says so. Solve/ reports solve_over_rollout.
#include "service/movement_request.h"
#include "solver/optim/backend.h"

#include <benchmark/benchmark.h>

#include <chrono>
#include <map>
#include <memory>

namespace motif {
namespace {

std::string RequestPath() { return std::string(MOTIF_SOURCE_DIR_BENCH) + "/service/requests/stack_obstacle.json"; }

std::unique_ptr<MovementSession> Session(const std::string& backend = "") {
  MovementRequest r = LoadRequest(RequestPath());
  if (!backend.empty()) UseBackend(r, backend);
  return BuildSession(r);
}

double RolloutSeconds(MovementSession& s, int reps) {
  opt::MovementProblem& p = *s.problem;
  Controller& c = *p.mutable_setup().controller;
  RolloutResult r;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < reps; ++k) Rollout(c, p.setup().q_start, Eigen::VectorXd(), p.setup().rollout, &r);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / reps;
}

void BM_Solve(benchmark::State& state, std::string backend, std::map<std::string, std::string> extra) {
  auto s = Session(backend);
  const double rollout = RolloutSeconds(*s, 10);
  const Eigen::VectorXd x0 = s->problem->initial();
  opt::SolverOptions o = s->request.solver;
  for (const auto& [k, v] : extra) o.extra[k] = v;
  o.record_history = false;
  double cost = 0, iterations = 0, evaluations = 0, converged = 0, seconds = 0;
  for (auto _ : state) {
    const opt::SolveResult r = opt::Solve(*s->problem, x0, o);
    cost = r.cost;
    iterations = r.iterations;
    evaluations = r.evaluations;
    converged = r.status == opt::SolveStatus::kConverged;
    seconds = r.wall_time_s;
  }
  state.counters["solve_over_rollout"] = seconds / rollout;
  state.counters["cost"] = cost;
  state.counters["iterations"] = iterations;
  state.counters["evaluations"] = evaluations;
  state.counters["converged"] = converged;
}

void BM_Rollout(benchmark::State& state) {
  auto s = Session();
  opt::MovementProblem& p = *s->problem;
  Controller& c = *p.mutable_setup().controller;
  RolloutResult r;
  for (auto _ : state) {
    Rollout(c, p.setup().q_start, Eigen::VectorXd(), p.setup().rollout, &r);
    benchmark::DoNotOptimize(r.q.data());
  }
  state.counters["steps"] = p.setup().rollout.steps;
}

Eigen::VectorXd Nearby(const Eigen::VectorXd& theta) {
  Eigen::VectorXd t = theta;
  t.array() += 1e-4;
  return t;
}

void BM_Gradient(benchmark::State& state) {
  auto s = Session();
  const Eigen::VectorXd theta[2] = {s->problem->initial(), Nearby(s->problem->initial())};
  Eigen::VectorXd g;
  int k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(s->problem->Evaluate(theta[++k & 1], &g));
  // Ratio measured here, interleaved, so both see the same machine load.
  const int reps = 20;
  const double rollout = RolloutSeconds(*s, reps);
  const auto t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < reps; ++r) s->problem->Evaluate(theta[++k & 1], &g);
  const double gradient = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / reps;
  state.counters["gradient_over_rollout"] = gradient / rollout;
  state.counters["variables"] = static_cast<double>(theta[0].size());
}

void BM_GradientAfterValue(benchmark::State& state) {
  auto s = Session();
  const Eigen::VectorXd theta[2] = {s->problem->initial(), Nearby(s->problem->initial())};
  Eigen::VectorXd g;
  int k = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const Eigen::VectorXd& t = theta[++k & 1];
    s->problem->Evaluate(t, nullptr);
    state.ResumeTiming();
    benchmark::DoNotOptimize(s->problem->Evaluate(t, &g));
  }
  const int reps = 20;
  const double rollout = RolloutSeconds(*s, reps);
  double total = 0;
  for (int r = 0; r < reps; ++r) {
    const Eigen::VectorXd& t = theta[++k & 1];
    s->problem->Evaluate(t, nullptr);
    const auto t0 = std::chrono::steady_clock::now();
    s->problem->Evaluate(t, &g);
    total += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  state.counters["over_rollout"] = total / reps / rollout;
}

void BM_CostValue(benchmark::State& state) {
  auto s = Session();
  const Eigen::VectorXd theta[2] = {s->problem->initial(), Nearby(s->problem->initial())};
  int k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(s->problem->Evaluate(theta[++k & 1], nullptr));
  const int reps = 20;
  const double rollout = RolloutSeconds(*s, reps);
  const auto t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < reps; ++r) s->problem->Evaluate(theta[++k & 1], nullptr);
  state.counters["value_over_rollout"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / reps / rollout;
}

void BM_GaussNewton(benchmark::State& state) {
  auto s = Session();
  const Eigen::VectorXd theta[2] = {s->problem->initial(), Nearby(s->problem->initial())};
  Eigen::VectorXd g;
  Eigen::MatrixXd B;
  int k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(s->problem->EvaluateWithModel(theta[++k & 1], &g, &B));
  const int reps = 20;
  const double rollout = RolloutSeconds(*s, reps);
  auto t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < reps; ++r) s->problem->EvaluateWithModel(theta[++k & 1], &g, &B);
  const double model = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / reps;
  t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < reps; ++r) s->problem->Evaluate(theta[++k & 1], &g);
  const double gradient = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / reps;
  state.counters["over_rollout"] = model / rollout;
  state.counters["hessian_over_rollout"] = (model - gradient) / rollout;
}

const int kRegistered = [] {
  for (const std::string& b : opt::BackendNames())
    benchmark::RegisterBenchmark(("Solve/" + b + "/stack_obstacle").c_str(), BM_Solve, b,
                                 std::map<std::string, std::string>{})
        ->Unit(benchmark::kMillisecond)
        ->Iterations(3);
  benchmark::RegisterBenchmark("Solve/ipopt-lbfgs/stack_obstacle", BM_Solve, std::string("ipopt"),
                               std::map<std::string, std::string>{{"hessian_approximation", "limited-memory"}})
      ->Unit(benchmark::kMillisecond)
      ->Iterations(3);
  benchmark::RegisterBenchmark("Rollout/stack_obstacle", BM_Rollout)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("Gradient/stack_obstacle", BM_Gradient)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("GradientAfterValue/stack_obstacle", BM_GradientAfterValue)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("CostValue/stack_obstacle", BM_CostValue)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("GaussNewton/stack_obstacle", BM_GaussNewton)->Unit(benchmark::kMillisecond);
  return 0;
}();

}  // namespace
}  // namespace motif
