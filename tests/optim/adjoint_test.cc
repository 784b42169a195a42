// The adjoint gradient of every shipped request against central finite differences over the
// via-points, at the primitive mean and at a perturbed point: relative error ≤ 1e-5.
#include "model/error.h"
#include "service/movement_request.h"
#include "solver/optim/adjoint.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <random>

namespace motif {
namespace {

std::vector<std::string> Requests() {
  std::vector<std::string> out;
  const std::string dir = std::string(MOTIF_SOURCE_DIR) + "/service/requests";
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".json" && e.path().string().find(".primitive.") == std::string::npos)
      out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

class AdjointGradient : public ::testing::TestWithParam<std::string> {};

TEST_P(AdjointGradient, MatchesCentralDifferences) {
  MovementRequest request = LoadRequest(GetParam());
  request.gradient = opt::GradientMode::kAdjoint;
  auto session = BuildSession(request);
  opt::MovementProblem& p = *session->problem;
  std::mt19937 rng(static_cast<unsigned>(request.seed) + 7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::VectorXd lo = p.lower_bounds(), hi = p.upper_bounds();
  for (int trial = 0; trial < 2; ++trial) {
    Eigen::VectorXd theta = p.initial();
    if (trial == 1)
      for (int i = 0; i < theta.size(); ++i) theta[i] += 0.1 * (hi[i] - lo[i]) * 0.5 * u(rng);
    Eigen::VectorXd g;
    p.Evaluate(theta, &g);
    Eigen::VectorXd fd(theta.size());
    const double h = 1e-5;
    for (int i = 0; i < theta.size(); ++i) {
      Eigen::VectorXd tp = theta, tm = theta;
      tp[i] += h;
      tm[i] -= h;
      fd[i] = (p.Evaluate(tp, nullptr) - p.Evaluate(tm, nullptr)) / (2 * h);
    }
    const double err = (g - fd).norm() / std::max(1e-12, fd.norm());
    EXPECT_LT(err, 1e-5) << request.name << " trial " << trial << "\nadjoint " << g.transpose() << "\nfd      "
                         << fd.transpose();
    RecordProperty("relative_error_trial_" + std::to_string(trial), std::to_string(err));
    std::printf("%s trial %d: |g| = %.6g, relative error vs central differences %.3g\n", request.name.c_str(), trial,
                fd.norm(), err);
  }
}

INSTANTIATE_TEST_SUITE_P(Requests, AdjointGradient, ::testing::ValuesIn(Requests()), [](const auto& param_info) {
  return std::filesystem::path(param_info.param).stem().string();
});

}  // namespace
}  // namespace motif
