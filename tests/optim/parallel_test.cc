// The rule for solving in parallel (solver/optim/backend.h):
//  - NLopt solves in threads give bit-identical results to serial ones when every solve owns
//    its problem (one session per request);
//  - Ipopt solves from four threads at once all succeed, with the serial results: the
//    process-wide lock in the Ipopt backend runs them one after another.
#include "service/movement_request.h"
#include "service/regression.h"
#include "solver/optim/backend.h"

#include <gtest/gtest.h>

#include <thread>
#include <vector>

namespace motif {
namespace {

std::string RequestPath(const std::string& name) {
  return std::string(MOTIF_SOURCE_DIR) + "/service/requests/" + name + ".json";
}

struct Outcome {
  opt::SolveStatus status = opt::SolveStatus::kFailed;
  Eigen::VectorXd x;
  double cost = 0;
  int evaluations = 0;
  std::string error;
};

// Builds its own session (model, controller, cost terms, collision data) and solves.
Outcome SolveOwn(const std::string& request_name, const std::string& backend, int max_iterations) {
  Outcome out;
  try {
    MovementRequest r = LoadRequest(RequestPath(request_name));
    UseBackend(r, backend);
    r.solver.max_iterations = max_iterations;
    r.solver.time_limit = 0;
    r.solver.record_history = false;
    auto session = BuildSession(r);
    const opt::SolveResult sr = opt::Solve(*session->problem, session->problem->initial(), r.solver);
    out.status = sr.status;
    out.x = sr.x;
    out.cost = sr.cost;
    out.evaluations = sr.evaluations;
  } catch (const std::exception& e) {
    out.error = e.what();
  }
  return out;
}

void ExpectIdentical(const Outcome& serial, const Outcome& parallel, const std::string& what) {
  ASSERT_TRUE(parallel.error.empty()) << what << ": " << parallel.error;
  EXPECT_EQ(parallel.status, serial.status) << what;
  EXPECT_EQ(parallel.evaluations, serial.evaluations) << what;
  // Bit-identical: == on doubles, not a tolerance.
  EXPECT_EQ(parallel.cost, serial.cost) << what;
  ASSERT_EQ(parallel.x.size(), serial.x.size()) << what;
  for (int i = 0; i < serial.x.size(); ++i) EXPECT_EQ(parallel.x[i], serial.x[i]) << what << " x[" << i << "]";
}

TEST(Parallel, NloptSolvesInThreadsAreBitIdenticalToSerial) {
  // Two requests (one with an obstacle, so collision queries run), two threads each.
  const std::vector<std::string> requests{"stack_left", "stack_obstacle", "stack_left", "stack_obstacle"};
  const int budget = 30;
  Outcome serial[2] = {SolveOwn(requests[0], "lbfgs", budget), SolveOwn(requests[1], "lbfgs", budget)};
  ASSERT_TRUE(serial[0].error.empty()) << serial[0].error;
  ASSERT_TRUE(serial[1].error.empty()) << serial[1].error;
  std::vector<Outcome> parallel(requests.size());
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < requests.size(); ++i)
    threads.emplace_back([&, i] { parallel[i] = SolveOwn(requests[i], "lbfgs", budget); });
  for (auto& t : threads) t.join();
  for (std::size_t i = 0; i < requests.size(); ++i) ExpectIdentical(serial[i % 2], parallel[i], requests[i]);
}

TEST(Parallel, FourConcurrentIpoptSolvesThroughTheLockMatchSerial) {
  const int budget = 8;
  const Outcome serial = SolveOwn("stack_left", "ipopt", budget);
  ASSERT_TRUE(serial.error.empty()) << serial.error;
  ASSERT_NE(serial.status, opt::SolveStatus::kFailed);
  std::vector<Outcome> parallel(4);
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i) threads.emplace_back([&, i] { parallel[i] = SolveOwn("stack_left", "ipopt", budget); });
  for (auto& t : threads) t.join();
  for (int i = 0; i < 4; ++i) ExpectIdentical(serial, parallel[i], "ipopt thread " + std::to_string(i));
}

}  // namespace
}  // namespace motif
