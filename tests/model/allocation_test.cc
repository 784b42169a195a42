// Evaluating kinematics does not allocate: ForwardKinematics plus two BodyJacobian calls (and
// the other Jacobian functions) make zero heap allocations once Data and the output matrices
// exist. tests/support/allocation_counter.h replaces the global operator new to count.
#include "model/kinematics.h"
#include "model/model.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "tests/support/allocation_counter.h"

namespace motif {
namespace {

// Heap allocations (operator new) made while `fn` runs.
template <class Fn>
long CountAllocations(Fn&& fn) {
  return test::CountAllocations(fn).operator_new;
}

std::vector<double>* volatile g_sink = nullptr;

TEST(AllocationTest, CounterSeesAllocations) {
  // The replacement is in effect: an allocation made while counting is counted.
  const long n = CountAllocations([] { g_sink = new std::vector<double>(100); });
  delete g_sink;
  EXPECT_GE(n, 2);  // the vector object and its buffer
}

// A small arm built in code: revolute, prismatic, continuous, a mimic joint and a branch.
Model SmallRobot() {
  Model m;
  m.set_name("small");
  auto add = [&m](const char* name, int parent, JointType type, const Vec3& axis, const Vec3& offset,
                  const char* mimic = "") {
    Body b;
    b.name = name;
    b.parent = parent;
    b.joint.name = std::string(name) + "_joint";
    b.joint.type = type;
    b.joint.axis = axis;
    b.joint.X_PJ.translation() = offset;
    b.joint.lower = -1;
    b.joint.upper = 1;
    b.joint.mimic_of = mimic;
    if (*mimic) b.joint.multiplier = 0.5;
    b.inertial.mass = 1.0;
    return m.AddBody(b);
  };
  const int base = add("base", 0, JointType::kPrismatic, Vec3::UnitX(), Vec3(0, 0, 0.1));
  const int a = add("a", base, JointType::kRevolute, Vec3::UnitZ(), Vec3(0, 0, 0.2));
  const int b = add("b", a, JointType::kContinuous, Vec3::UnitY(), Vec3(0.3, 0, 0));
  add("left_hand", b, JointType::kRevolute, Vec3::UnitX(), Vec3(0.2, 0, 0), "a_joint");
  const int c = add("c", a, JointType::kRevolute, Vec3(0, 1, 1), Vec3(0, 0.1, 0));
  add("right_hand", c, JointType::kFixed, Vec3::UnitZ(), Vec3(0.2, 0, 0));
  return m;
}

// Warm up once, then count over many evaluations at varying q.
void ExpectNoAllocations(const Model& m, const std::string& left, const std::string& right) {
  const int l = m.BodyIndex(left), r = m.BodyIndex(right);
  Data data(m);
  Eigen::MatrixXd J_left(6, m.nq()), J_right(6, m.nq()), J3(3, m.nq());
  Eigen::VectorXd q = NeutralConfiguration(m), g = Eigen::VectorXd::Zero(m.nq());
  auto evaluate = [&] {
    ForwardKinematics(m, data, q);
    BodyJacobian(m, data, l, J_left);
    BodyJacobian(m, data, r, J_right);
  };
  evaluate();
  const long fk_and_jacobians = CountAllocations([&] {
    for (int k = 0; k < 1000; ++k) {
      q[k % m.nq()] += 1e-4;
      evaluate();
    }
  });
  EXPECT_EQ(fk_and_jacobians, 0) << "ForwardKinematics + 2 BodyJacobian on " << m.name();

  // The other Jacobian functions of model/kinematics.h as well.
  const long others = CountAllocations([&] {
    for (int k = 0; k < 100; ++k) {
      PointJacobian(m, data, l, data.X_WB[l] * Vec3(0.01, 0.02, 0.03), J3);
      RotationalJacobian(m, data, r, J3);
      AddPointJacobianTransposeTimes(m, data, l, data.X_WB[l].translation(), Vec3(1, 2, 3), 0.5, g);
      const Vec3 com = CenterOfMass(m, data);
      CenterOfMassJacobian(m, data, J3);
      g[0] += com.x();
    }
  });
  EXPECT_EQ(others, 0) << "Point/Rotational/COM Jacobians on " << m.name();
  EXPECT_TRUE(J_left.allFinite() && J_right.allFinite() && g.allFinite());
}

TEST(AllocationTest, SmallRobotEvaluationDoesNotAllocate) { ExpectNoAllocations(SmallRobot(), "left_hand", "right_hand"); }

TEST(AllocationTest, BundledHumanoidEvaluationDoesNotAllocate) {
  ExpectNoAllocations(LoadUrdf(DefaultRobotPath()), "left_hand", "right_hand");
}

TEST(AllocationTest, BaxterEvaluationDoesNotAllocate) {
  const std::string path = std::string(MOTIF_SHARED_DIR) + "/robots/baxter/baxter.urdf";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not present (no ../shared)";
  ExpectNoAllocations(LoadUrdf(path), "left_hand", "right_hand");
}

}  // namespace
}  // namespace motif
