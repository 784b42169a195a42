#include "solver/optim/canonical.h"

namespace motif::opt {
namespace {

class RosenbrockProblem final : public Problem {
 public:
  explicit RosenbrockProblem(int n) : n_(n) {}
  std::string name() const override { return "rosenbrock" + std::to_string(n_); }
  int num_variables() const override { return n_; }
  Eigen::VectorXd lower_bounds() const override { return Eigen::VectorXd::Constant(n_, -2.0); }
  Eigen::VectorXd upper_bounds() const override { return Eigen::VectorXd::Constant(n_, 2.0); }
  bool has_hessian_model() const override { return true; }

 protected:
  // Gauss–Newton model of the sum of squares a_i² + b_i², a_i = 10 (x_{i+1} − x_i²),
  // b_i = 1 − x_i: B = 2 Σ (∇a_i ∇a_iᵀ + ∇b_i ∇b_iᵀ).
  double DoEvaluateWithModel(const Eigen::VectorXd& x, Eigen::VectorXd& grad, Eigen::MatrixXd& B) override {
    const double f = DoEvaluate(x, &grad);
    B.setZero();
    for (int i = 0; i + 1 < n_; ++i) {
      const double da_i = -20.0 * x[i], da_j = 10.0;
      B(i, i) += 2.0 * (da_i * da_i + 1.0);
      B(i, i + 1) += 2.0 * da_i * da_j;
      B(i + 1, i) += 2.0 * da_i * da_j;
      B(i + 1, i + 1) += 2.0 * da_j * da_j;
    }
    return f;
  }
  double DoEvaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad) override {
    double f = 0.0;
    if (grad) grad->setZero();
    for (int i = 0; i + 1 < n_; ++i) {
      const double a = x[i + 1] - x[i] * x[i], b = 1.0 - x[i];
      f += 100.0 * a * a + b * b;
      if (grad) {
        (*grad)[i] += -400.0 * a * x[i] - 2.0 * b;
        (*grad)[i + 1] += 200.0 * a;
      }
    }
    return f;
  }

 private:
  int n_;
};

class QuadraticProblem final : public Problem {
 public:
  QuadraticProblem(Eigen::VectorXd w, Eigen::VectorXd c) : w_(std::move(w)), c_(std::move(c)) {}
  std::string name() const override { return "bounded_quadratic"; }
  int num_variables() const override { return static_cast<int>(c_.size()); }
  Eigen::VectorXd lower_bounds() const override { return Eigen::VectorXd::Constant(c_.size(), -1.0); }
  Eigen::VectorXd upper_bounds() const override { return Eigen::VectorXd::Constant(c_.size(), 1.0); }
  bool has_hessian_model() const override { return true; }

 protected:
  double DoEvaluateWithModel(const Eigen::VectorXd& x, Eigen::VectorXd& grad, Eigen::MatrixXd& B) override {
    B = (2.0 * w_).asDiagonal();  // exact
    return DoEvaluate(x, &grad);
  }
  double DoEvaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad) override {
    const Eigen::VectorXd d = x - c_;
    if (grad) *grad = 2.0 * w_.cwiseProduct(d);
    return d.dot(w_.cwiseProduct(d));
  }

 private:
  Eigen::VectorXd w_, c_;
};

}  // namespace

CanonicalProblem Rosenbrock(int n) {
  CanonicalProblem p;
  p.problem = std::make_unique<RosenbrockProblem>(n);
  p.x0.resize(n);
  for (int i = 0; i < n; ++i) p.x0[i] = i % 2 ? 1.0 : -1.2;
  p.solution = Eigen::VectorXd::Ones(n);
  p.optimal_cost = 0.0;
  return p;
}

CanonicalProblem BoundedQuadratic() {
  Eigen::VectorXd w(5), c(5);
  w << 1.0, 2.0, 0.5, 4.0, 1.5;
  c << 2.0, -3.0, 0.5, 0.9, -1.5;
  CanonicalProblem p;
  p.solution = c.cwiseMax(-1.0).cwiseMin(1.0);
  const Eigen::VectorXd d = p.solution - c;
  p.optimal_cost = d.dot(w.cwiseProduct(d));
  p.problem = std::make_unique<QuadraticProblem>(w, c);
  p.x0 = Eigen::VectorXd::Zero(5);
  return p;
}

std::vector<CanonicalProblem> CanonicalProblems() {
  std::vector<CanonicalProblem> v;
  v.push_back(Rosenbrock(2));
  v.push_back(Rosenbrock(6));
  v.push_back(BoundedQuadratic());
  return v;
}

}  // namespace motif::opt
