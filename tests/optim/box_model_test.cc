// The damped model's minimiser over a box (solver/optim/box_model.h), on cases solved by hand:
// a free step, a step on a face of the box (the coupled variable re-solved, not clipped), a
// variable held at its bound by an outward gradient, and the damping.
#include "solver/optim/box_model.h"

#include <gtest/gtest.h>

namespace motif::opt {
namespace {

const Eigen::VectorXd kLo = Eigen::VectorXd::Constant(2, -1.0), kHi = Eigen::VectorXd::Constant(2, 1.0);

TEST(BoxModelStep, InsideTheBoxItIsTheNewtonStep) {
  Eigen::MatrixXd B(2, 2);
  B << 2, 1, 1, 2;
  const Eigen::VectorXd x = Eigen::VectorXd::Zero(2), g = Eigen::Vector2d(-1.5, 0.0);
  BoxModelStep box;
  Eigen::VectorXd p;
  ASSERT_TRUE(box.Compute(x, g, B, kLo, kHi, 0.0, 0.0, p));
  EXPECT_NEAR(p[0], 1.0, 1e-14);  // B⁻¹ (1.5, 0) = (1, −0.5)
  EXPECT_NEAR(p[1], -0.5, 1e-14);
  EXPECT_NEAR(BoxModelStep::PredictedDecrease(g, B, p), 0.75, 1e-14);  // ½ gᵀB⁻¹g
}

TEST(BoxModelStep, OnAFaceTheOtherVariablesAreSolvedAgain) {
  Eigen::MatrixXd B(2, 2);
  B << 2, 0.5, 0.5, 2;
  const Eigen::VectorXd x = Eigen::VectorXd::Zero(2), g = Eigen::Vector2d(-4.0, 0.0);
  BoxModelStep box;
  Eigen::VectorXd p;
  ASSERT_TRUE(box.Compute(x, g, B, kLo, kHi, 0.0, 0.0, p));
  // Newton: (2.133, −0.533), x₀ outside. x₀ goes to its bound 1; then 2 p₁ = −g₁ − B₁₀·1.
  EXPECT_DOUBLE_EQ(p[0], 1.0);
  EXPECT_NEAR(p[1], -0.25, 1e-14);  // a clipped Newton step would give −0.533
  // −(gᵀp + ½ pᵀBp) = −(−4 + ½ (2 − 0.25 + 0.125)) = 3.0625.
  EXPECT_NEAR(BoxModelStep::PredictedDecrease(g, B, p), 3.0625, 1e-14);
}

TEST(BoxModelStep, AVariableAtItsBoundWithAnOutwardGradientStays) {
  const Eigen::MatrixXd B = 2.0 * Eigen::MatrixXd::Identity(2, 2);
  const Eigen::VectorXd x = Eigen::Vector2d(1.0, 0.0), g = Eigen::Vector2d(-3.0, 1.0);
  BoxModelStep box;
  Eigen::VectorXd p;
  ASSERT_TRUE(box.Compute(x, g, B, kLo, kHi, 0.0, 0.0, p));
  EXPECT_EQ(p[0], 0.0);
  EXPECT_NEAR(p[1], -0.5, 1e-14);
}

TEST(BoxModelStep, DampingShortensTheStepAndASingularModelNeedsIt) {
  Eigen::MatrixXd B(2, 2);
  B << 1, 0, 0, 0;  // singular: the second variable unseen by the model
  const Eigen::VectorXd x = Eigen::VectorXd::Zero(2), g = Eigen::Vector2d(-0.5, 0.1);
  BoxModelStep box;
  Eigen::VectorXd p;
  EXPECT_FALSE(box.Compute(x, g, B, kLo, kHi, 0.0, 0.0, p));
  // μ = 1 with the floor 0.5: (1 + 1) p₀ = 0.5, (0 + 0.5) p₁ = −0.1.
  ASSERT_TRUE(box.Compute(x, g, B, kLo, kHi, 1.0, 0.5, p));
  EXPECT_NEAR(p[0], 0.25, 1e-14);
  EXPECT_NEAR(p[1], -0.2, 1e-14);
}

}  // namespace
}  // namespace motif::opt
