// Collision model: analytic distances of primitive pairs, signed distance on overlap, proximity
// gradient against central differences, pair configuration (adjacency, overlap at the
// reference pose, include/exclude, attach/detach, resting objects), zero allocations.
#include "model/collision.h"

#include "model/body_schema.h"
#include "model/error.h"
#include "model/kinematics.h"
#include "model/scene.h"
#include "tests/support/sanitizers.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <new>
#include <random>

// ---- operator new counting (this executable only) ----------------------------------------
// Not under AddressSanitizer, whose allocator must see every allocation (the counting test
// is skipped then). Every form of new that can reach the replaced delete is replaced.
// GCC flags free() in a replaced operator delete as mismatched with new; it is the pair here.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
}  // namespace

#if !MOTIF_TEST_SANITIZED_ALLOCATOR
void* operator new(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
#endif

namespace motif {
namespace {

constexpr double kPi = 3.14159265358979323846;

Geometry Box(double x, double y, double z, const Iso3& X = Iso3::Identity()) {
  Geometry g;
  g.kind = Geometry::Kind::kBox;
  g.size = Vec3(x, y, z);
  g.X_BG = X;
  return g;
}
Geometry Sphere(double r, const Iso3& X = Iso3::Identity()) {
  Geometry g;
  g.kind = Geometry::Kind::kSphere;
  g.size = Vec3(r, 0, 0);
  g.X_BG = X;
  return g;
}
Geometry Cylinder(double r, double length, const Iso3& X = Iso3::Identity()) {
  Geometry g;
  g.kind = Geometry::Kind::kCylinder;
  g.size = Vec3(r, length, 0);
  g.X_BG = X;
  return g;
}
Geometry Capsule(double r, double length, const Iso3& X = Iso3::Identity()) {
  Geometry g;
  g.kind = Geometry::Kind::kCapsule;
  g.size = Vec3(r, length, 0);
  g.X_BG = X;
  return g;
}
Iso3 At(double x, double y, double z) {
  Iso3 X = Iso3::Identity();
  X.translation() = Vec3(x, y, z);
  return X;
}
Iso3 Rot(double angle, const Vec3& axis, const Vec3& p = Vec3::Zero()) {
  Iso3 X = Iso3::Identity();
  X.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  X.translation() = p;
  return X;
}

// Two bodies "a" and "b" fixed in the world at X_a and X_b (with one shape each), paired
// through `include` (fixed bodies are otherwise never paired). Returns the body-pair result.
PairDistance Measure(const Geometry& ga, const Iso3& X_a, const Geometry& gb, const Iso3& X_b,
                     CollisionOptions options = {}) {
  Model model;
  Body a;
  a.name = "a";
  a.parent = 0;
  a.joint.X_PJ = X_a;
  a.collisions = {ga};
  model.AddBody(a);
  Body b;
  b.name = "b";
  b.parent = 0;
  b.joint.X_PJ = X_b;
  b.collisions = {gb};
  model.AddBody(b);
  options.include = {{"a", "b"}};
  CollisionModel cm(model, options);
  EXPECT_EQ(cm.num_pairs(), 1);
  Data data(model);
  ForwardKinematics(model, data, Eigen::VectorXd::Zero(0));
  CollisionData cd(cm);
  ComputeDistances(cm, data, cd);
  EXPECT_TRUE(cd.pair_results.at(0).exact);
  return cd.pair_results.at(0);
}

// Checks a result against the expected distance and nearest points, also with both shapes
// moved by a rigid transform T (results must move along) and with a and b swapped.
void ExpectPair(const Geometry& ga, const Iso3& X_a, const Geometry& gb, const Iso3& X_b, double d, const Vec3& p_a,
                const Vec3& p_b, double tol, CollisionOptions options = {}) {
  const Iso3 T = Rot(0.83, Vec3(0.3, -1.0, 0.6), Vec3(0.4, -0.2, 1.1));
  for (int variant = 0; variant < 3; ++variant) {
    SCOPED_TRACE("variant " + std::to_string(variant));
    const Iso3 M = variant == 0 ? Iso3::Identity() : T;
    const bool swap = variant == 2;
    const PairDistance r = swap ? Measure(gb, M * X_b, ga, M * X_a, options) : Measure(ga, M * X_a, gb, M * X_b, options);
    const Vec3 ea = M * (swap ? p_b : p_a), eb = M * (swap ? p_a : p_b);
    EXPECT_NEAR(r.distance, d, tol);
    EXPECT_LT((r.p_WA - ea).norm(), tol) << r.p_WA.transpose() << " vs " << ea.transpose();
    EXPECT_LT((r.p_WB - eb).norm(), tol) << r.p_WB.transpose() << " vs " << eb.transpose();
    const Vec3 n_expected = (eb - ea) / d;
    EXPECT_LT((r.normal - n_expected).norm(), std::max(tol / std::abs(d), 1e-9)) << r.normal.transpose();
    EXPECT_NEAR(r.normal.norm(), 1.0, 1e-12);
  }
}

TEST(CollisionDistance, SphereSphere) {
  const Vec3 c1(0.1, 0.2, 0.3), c2(1.1, 0.7, 0.0);
  const Vec3 u = (c2 - c1).normalized();
  const double d = (c2 - c1).norm() - 0.3;
  ExpectPair(Sphere(0.1), At(c1.x(), c1.y(), c1.z()), Sphere(0.2), At(c2.x(), c2.y(), c2.z()), d, c1 + 0.1 * u,
             c2 - 0.2 * u, 1e-12);
}

TEST(CollisionDistance, SphereBoxFaceAndCorner) {
  // Face region: nearest box point is the projection onto the face x = 0.2.
  ExpectPair(Box(0.4, 0.6, 0.2), Iso3::Identity(), Sphere(0.1), At(0.5, 0.1, 0.05), 0.2, Vec3(0.2, 0.1, 0.05),
             Vec3(0.4, 0.1, 0.05), 1e-12);
  // Corner region.
  const Vec3 corner(0.2, 0.3, 0.1), c(0.5, 0.6, 0.3);
  const Vec3 u = (c - corner).normalized();
  ExpectPair(Box(0.4, 0.6, 0.2), Iso3::Identity(), Sphere(0.1), At(c.x(), c.y(), c.z()), (c - corner).norm() - 0.1,
             corner, c - 0.1 * u, 1e-12);
}

TEST(CollisionDistance, BoxBoxAxisAlignedAndRotated) {
  // Corner to corner, axis-aligned.
  ExpectPair(Box(1, 1, 1), Iso3::Identity(), Box(1, 1, 1), At(1.5, 1.5, 1.5), 0.5 * std::sqrt(3.0),
             Vec3(0.5, 0.5, 0.5), Vec3(1, 1, 1), 1e-9);
  // Face to face (nearest points not unique): distance, normal and the x coordinates.
  {
    const PairDistance r = Measure(Box(1, 1, 1), Iso3::Identity(), Box(1, 1, 1), At(2.0, 0.2, 0.1));
    EXPECT_NEAR(r.distance, 1.0, 1e-9);
    EXPECT_NEAR(r.p_WA.x(), 0.5, 1e-9);
    EXPECT_NEAR(r.p_WB.x(), 1.5, 1e-9);
    EXPECT_LT((r.normal - Vec3::UnitX()).norm(), 1e-9);
  }
  // Rotated: a corner of b points at the face x = 0.5 of a. R maps b's corner direction
  // (−1,−1,−1)/√3 onto −x, so that corner sits at the centre − (√3/2, 0, 0).
  const Vec3 from = Vec3(-1, -1, -1).normalized();
  Iso3 X_b = Iso3::Identity();
  X_b.linear() = Eigen::Quaterniond::FromTwoVectors(from, -Vec3::UnitX()).toRotationMatrix();
  X_b.translation() = Vec3(2.0, 0.1, -0.2);
  const Vec3 tip = X_b.translation() - Vec3(0.5 * std::sqrt(3.0), 0, 0);
  ExpectPair(Box(1, 1, 1), Iso3::Identity(), Box(1, 1, 1), X_b, tip.x() - 0.5, Vec3(0.5, 0.1, -0.2), tip, 1e-9);
}

TEST(CollisionDistance, CylinderSphereSideCapRim) {
  const Geometry cyl = Cylinder(0.1, 0.4);
  ExpectPair(cyl, Iso3::Identity(), Sphere(0.05), At(0.3, 0, 0.1), 0.15, Vec3(0.1, 0, 0.1), Vec3(0.25, 0, 0.1), 1e-12);
  ExpectPair(cyl, Iso3::Identity(), Sphere(0.05), At(0.05, 0.02, 0.5), 0.25, Vec3(0.05, 0.02, 0.2),
             Vec3(0.05, 0.02, 0.45), 1e-12);
  const Vec3 rim(0.1, 0, 0.2), c(0.3, 0, 0.5);
  const Vec3 u = (c - rim).normalized();
  ExpectPair(cyl, Iso3::Identity(), Sphere(0.05), At(c.x(), c.y(), c.z()), (c - rim).norm() - 0.05, rim, c - 0.05 * u,
             1e-12);
}

TEST(CollisionDistance, CapsuleSphereSideAndEnd) {
  const Geometry cap = Capsule(0.05, 0.3);
  {
    const Vec3 s(0, 0, 0.1), c(0.2, 0.1, 0.1);
    const Vec3 u = (c - s).normalized();
    ExpectPair(cap, Iso3::Identity(), Sphere(0.03), At(c.x(), c.y(), c.z()), (c - s).norm() - 0.08, s + 0.05 * u,
               c - 0.03 * u, 1e-12);
  }
  {
    const Vec3 s(0, 0, 0.15), c(0, 0.1, 0.4);
    const Vec3 u = (c - s).normalized();
    ExpectPair(cap, Iso3::Identity(), Sphere(0.03), At(c.x(), c.y(), c.z()), (c - s).norm() - 0.08, s + 0.05 * u,
               c - 0.03 * u, 1e-12);
  }
}

TEST(CollisionDistance, TiltedCylinderAndCapsuleAboveBox) {
  // libccd GJK pairs. Box top face at z = 0.1; shapes tilted by θ about x.
  const double th = 0.5;
  const Vec3 a(0, -std::sin(th), std::cos(th));     // axis
  const Vec3 w(0, -std::cos(th), -std::sin(th));    // ⊥ axis, pointing down
  const Vec3 c(0.05, 0.1, 0.5);
  const Iso3 X = Rot(th, Vec3::UnitX(), c);
  const Vec3 low_cyl = c - 0.1 * a + 0.08 * w;       // rim point, half length 0.1, radius 0.08
  ExpectPair(Box(1, 1, 0.2), Iso3::Identity(), Cylinder(0.08, 0.2), X, low_cyl.z() - 0.1,
             Vec3(low_cyl.x(), low_cyl.y(), 0.1), low_cyl, 1e-6);
  const Vec3 low_cap = c - 0.1 * a - Vec3(0, 0, 0.08);
  ExpectPair(Box(1, 1, 0.2), Iso3::Identity(), Capsule(0.08, 0.2), X, low_cap.z() - 0.1,
             Vec3(low_cap.x(), low_cap.y(), 0.1), low_cap, 1e-6);
}

TEST(CollisionSignedDistance, SphereSpherePenetrationDepth) {
  const Vec3 c1(0, 0, 0), c2(0.25, 0, 0);
  // Depth 0.05: p_a is a's point deepest in b, p_b is b's point deepest in a.
  ExpectPair(Sphere(0.1), Iso3::Identity(), Sphere(0.2), At(0.25, 0, 0), -0.05, Vec3(0.1, 0, 0), Vec3(0.05, 0, 0),
             1e-12);
  // Deep and off-axis.
  const Vec3 c3(0.03, 0.04, 0.0);
  ExpectPair(Sphere(0.1), Iso3::Identity(), Sphere(0.2), At(c3.x(), c3.y(), c3.z()), 0.05 - 0.3, 0.1 * c3.normalized(),
             c3 - 0.2 * c3.normalized(), 1e-12);
  (void)c1;
  (void)c2;
}

TEST(CollisionSignedDistance, ExactDepthsSphereBoxBoxBoxCapsules) {
  // Sphere centre 0.1 outside the face x = 0.5, radius 0.2: depth 0.1; deepest points.
  ExpectPair(Box(1, 1, 1), Iso3::Identity(), Sphere(0.2), At(0.6, 0.1, 0), -0.1, Vec3(0.5, 0.1, 0), Vec3(0.4, 0.1, 0),
             1e-12);
  // Sphere centre inside the box, 0.15 from the face y = 0.5.
  ExpectPair(Box(1, 1, 1), Iso3::Identity(), Sphere(0.05), At(0.1, 0.35, 0.0), -0.2, Vec3(0.1, 0.5, 0),
             Vec3(0.1, 0.3, 0), 1e-12);
  // Sphere in the side of a cylinder (radius 0.2): depth 0.05.
  ExpectPair(Cylinder(0.2, 0.5), Iso3::Identity(), Sphere(0.1), At(0.25, 0, 0.1), -0.05, Vec3(0.2, 0, 0.1),
             Vec3(0.15, 0, 0.1), 1e-12);
  // Box–box overlap along x by 0.1 (points not unique across the face: check x and depth).
  const PairDistance r = Measure(Box(1, 1, 1), Iso3::Identity(), Box(1, 1, 1), At(0.9, 0.2, 0.1));
  EXPECT_NEAR(r.distance, -0.1, 1e-12);
  EXPECT_NEAR(r.p_WA.x(), 0.5, 1e-12);
  EXPECT_NEAR(r.p_WB.x(), 0.4, 1e-12);
  EXPECT_LT((r.normal - Vec3::UnitX()).norm(), 1e-12);
  // A small box sunk into a thin slab is pushed out through the near face (minimal depth).
  const PairDistance s = Measure(Box(0.6, 1.0, 0.04), Iso3::Identity(), Box(0.04, 0.09, 0.07), At(0.1, 0.4, 0.0));
  EXPECT_NEAR(s.distance, -(0.02 + 0.035), 1e-12);
  EXPECT_NEAR(std::abs(s.normal.z()), 1.0, 1e-12);
  // Crossed capsules (exact, signed): centre lines 0.05 apart, radii 0.04 + 0.03.
  ExpectPair(Capsule(0.04, 0.4), Iso3::Identity(), Capsule(0.03, 0.4), Rot(kPi / 2, Vec3::UnitX(), Vec3(0.05, 0, 0)),
             0.05 - 0.07, Vec3(0.04, 0, 0), Vec3(0.02, 0, 0), 1e-12);
}

TEST(CollisionSignedDistance, PenetrationMethodsOnCylinderBox) {
  // A cylinder sinking into a box through its top face: the signed distance goes smoothly
  // through 0 with every method (exact touching, where the normal falls back, is skipped).
  for (const PenetrationMethod method : {PenetrationMethod::kEpa, PenetrationMethod::kMpr, PenetrationMethod::kFclEpa}) {
    SCOPED_TRACE(static_cast<int>(method));
    CollisionOptions o;
    o.penetration = method;
    double last = 1.0;
    for (double z = 0.2505; z > 0.05; z -= 0.01) {
      const PairDistance r = Measure(Box(1, 1, 0.2), Iso3::Identity(), Cylinder(0.05, 0.2), At(0.1, 0.05, z), o);
      EXPECT_NEAR(r.distance, z - 0.2, 2e-6) << z;
      EXPECT_LT(r.distance, last);
      EXPECT_LT((r.normal - Vec3::UnitZ()).norm(), 1e-5) << z;
      if (r.distance < 0) {
        EXPECT_NEAR((r.p_WA - r.p_WB).dot(Vec3::UnitZ()), -r.distance, 2e-6);
      }
      last = r.distance;
    }
  }
  // libccd's EPA finds the minimal depth of a cylinder lying in a thin slab (through the
  // near face), MPR does not (the centre line points along the slab).
  const Iso3 lying = Rot(kPi / 2, Vec3::UnitY(), Vec3(0.05, 0.4, 0.01));
  const PairDistance e = Measure(Box(0.6, 1.0, 0.04), Iso3::Identity(), Cylinder(0.03, 0.3), lying);
  EXPECT_NEAR(e.distance, -(0.02 + 0.03 - 0.01), 1e-5);
  EXPECT_NEAR(e.normal.z(), 1.0, 1e-4);
  CollisionOptions mpr;
  mpr.penetration = PenetrationMethod::kMpr;
  EXPECT_LT(Measure(Box(0.6, 1.0, 0.04), Iso3::Identity(), Cylinder(0.03, 0.3), lying, mpr).distance, -0.1);
}

TEST(CollisionDistance, CutoffGivesLowerBound) {
  Model model;
  Body a;
  a.name = "a";
  a.parent = 0;
  a.collisions = {Box(0.2, 0.2, 0.2)};
  model.AddBody(a);
  Body b = a;
  b.name = "b";
  b.joint.X_PJ = At(2, 0, 0);
  b.collisions = {Sphere(0.1)};
  model.AddBody(b);
  CollisionOptions o;
  o.include = {{"a", "b"}};
  CollisionModel cm(model, o);
  Data data(model);
  ForwardKinematics(model, data, Eigen::VectorXd::Zero(0));
  CollisionData cd(cm);
  ComputeDistances(cm, data, cd, 0.5);
  EXPECT_FALSE(cd.pair_results[0].exact);
  EXPECT_LE(cd.pair_results[0].distance, 1.8);
  EXPECT_NEAR(cd.pair_results[0].distance, 2.0 - 0.1 - std::sqrt(3.0) * 0.1, 1e-12);
  ComputeDistances(cm, data, cd);
  EXPECT_TRUE(cd.pair_results[0].exact);
  EXPECT_NEAR(cd.pair_results[0].distance, 1.8, 1e-12);
}

// ---- meshes -------------------------------------------------------------------------------

// A cube of side s centred at the origin as 12 triangles.
std::vector<Vec3> CubeTriangles(double s) {
  const double h = 0.5 * s;
  std::vector<Vec3> c;
  for (int i = 0; i < 8; ++i) c.emplace_back(i & 1 ? h : -h, i & 2 ? h : -h, i & 4 ? h : -h);
  const int f[12][3] = {{0, 1, 3}, {0, 3, 2}, {4, 6, 7}, {4, 7, 5}, {0, 4, 5}, {0, 5, 1},
                        {2, 3, 7}, {2, 7, 6}, {0, 2, 6}, {0, 6, 4}, {1, 5, 7}, {1, 7, 3}};
  std::vector<Vec3> v;
  for (const auto& t : f)
    for (int k : t) v.push_back(c[k]);
  return v;
}
void WriteBinaryStl(const std::string& path, const std::vector<Vec3>& v, const char* header) {
  std::ofstream out(path, std::ios::binary);
  char h[80] = {};
  std::snprintf(h, sizeof h, "%s", header);
  out.write(h, 80);
  const std::uint32_t n = static_cast<std::uint32_t>(v.size() / 3);
  out.write(reinterpret_cast<const char*>(&n), 4);
  for (std::uint32_t t = 0; t < n; ++t) {
    const float zero[3] = {0, 0, 0};
    out.write(reinterpret_cast<const char*>(zero), 12);
    for (int k = 0; k < 3; ++k) {
      const float p[3] = {float(v[3 * t + k].x()), float(v[3 * t + k].y()), float(v[3 * t + k].z())};
      out.write(reinterpret_cast<const char*>(p), 12);
    }
    const std::uint16_t attr = 0;
    out.write(reinterpret_cast<const char*>(&attr), 2);
  }
}
void WriteAsciiStl(const std::string& path, const std::vector<Vec3>& v) {
  std::ofstream out(path);
  out << "solid cube\n";
  for (std::size_t t = 0; t < v.size() / 3; ++t) {
    out << " facet normal 0 0 0\n  outer loop\n";
    for (int k = 0; k < 3; ++k) out << "   vertex " << v[3 * t + k].x() << " " << v[3 * t + k].y() << " " << v[3 * t + k].z() << "\n";
    out << "  endloop\n endfacet\n";
  }
  out << "endsolid cube\n";
}

TEST(CollisionMesh, StlCubeMatchesBox) {
  const std::string dir = ::testing::TempDir() + "/motif_collision_test";
  std::filesystem::create_directories(dir);
  // A binary file whose header starts with "solid" (as many exporters write) and an ASCII one.
  WriteBinaryStl(dir + "/cube.stl", CubeTriangles(1.0), "solid but binary");
  WriteAsciiStl(dir + "/cube_ascii.STL", CubeTriangles(1.0));
  EXPECT_EQ(ReadStlVertices(dir + "/cube.stl").size(), 36u);
  EXPECT_EQ(ReadStlVertices(dir + "/cube_ascii.STL").size(), 36u);
  for (const std::string file : {"/cube.stl", "/cube_ascii.STL"}) {
    SCOPED_TRACE(file);
    Geometry mesh;
    mesh.kind = Geometry::Kind::kMesh;
    mesh.mesh = dir + file;
    mesh.size = Vec3(0.4, 0.6, 0.2);  // scaled into the box of SphereBoxFaceAndCorner
    const Vec3 corner(0.2, 0.3, 0.1), c(0.5, 0.6, 0.3);
    const Vec3 u = (c - corner).normalized();
    ExpectPair(mesh, Iso3::Identity(), Sphere(0.1), At(c.x(), c.y(), c.z()), (c - corner).norm() - 0.1, corner,
               c - 0.1 * u, 2e-6);
    // Mesh vs box, rotated: as the box–box case above.
    Geometry cube = mesh;
    cube.size = Vec3(1, 1, 1);
    const Vec3 from = Vec3(-1, -1, -1).normalized();
    Iso3 X_b = Iso3::Identity();
    X_b.linear() = Eigen::Quaterniond::FromTwoVectors(from, -Vec3::UnitX()).toRotationMatrix();
    X_b.translation() = Vec3(2.0, 0.1, -0.2);
    const Vec3 tip = X_b.translation() - Vec3(0.5 * std::sqrt(3.0), 0, 0);
    ExpectPair(Box(1, 1, 1), Iso3::Identity(), cube, X_b, tip.x() - 0.5, Vec3(0.5, 0.1, -0.2), tip, 1e-6);
    // Penetration gets a signed depth (EPA on the hull).
    const PairDistance r = Measure(cube, Iso3::Identity(), Sphere(0.2), At(0.6, 0.1, 0));
    EXPECT_NEAR(r.distance, -0.1, 2e-4);
  }
}

TEST(CollisionMesh, BadFilesAndSkippedFormats) {
  const std::string dir = ::testing::TempDir() + "/motif_collision_test";
  std::filesystem::create_directories(dir);
  {
    std::ofstream(dir + "/junk.stl") << "this is not an STL file";
  }
  Model model;
  Body a;
  a.name = "link";
  a.parent = 0;
  Geometry g;
  g.kind = Geometry::Kind::kMesh;
  g.size = Vec3(1, 1, 1);
  g.mesh = dir + "/missing.stl";
  a.collisions = {g};
  const int ia = model.AddBody(a);
  try {
    CollisionModel cm(model);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.stl"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'link'"), std::string::npos) << e.what();
  }
  model.mutable_body(ia).collisions[0].mesh = dir + "/junk.stl";
  EXPECT_THROW(CollisionModel{model}, InputError);
  // COLLADA is read (model/collada.h): a missing one is an error too; other formats are skipped.
  model.mutable_body(ia).collisions[0].mesh = dir + "/thing.dae";
  EXPECT_THROW(CollisionModel{model}, InputError);
  model.mutable_body(ia).collisions[0].mesh = dir + "/thing.obj";
  const CollisionModel cm(model);
  ASSERT_EQ(cm.skipped_shapes().size(), 1u);
  EXPECT_NE(cm.skipped_shapes()[0].find("thing.obj"), std::string::npos);
  EXPECT_TRUE(cm.shapes().empty());
}

TEST(CollisionModelInput, InvalidShapesAndNames) {
  Model model;
  Body a;
  a.name = "flat";
  a.parent = 0;
  a.collisions = {Box(0.1, 0.0, 0.1)};
  model.AddBody(a);
  try {
    CollisionModel cm(model);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'flat'"), std::string::npos) << e.what();
  }
  model.mutable_body(1).collisions = {Sphere(0.1)};
  CollisionOptions o;
  o.exclude = {{"flat", "nobody"}};
  try {
    CollisionModel cm(model, o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'nobody'"), std::string::npos) << e.what();
  }
  o = {};
  o.reference_q = Eigen::VectorXd::Zero(3);
  EXPECT_THROW(CollisionModel(model, o), InputError);
}

// ---- a small robot built in code --------------------------------------------------------

Body Link(const std::string& name, int parent, JointType type, const Vec3& axis, const Iso3& X_PJ, double lo,
          double hi, std::vector<Geometry> shapes = {}) {
  Body b;
  b.name = name;
  b.parent = parent;
  b.joint.name = name + "_joint";
  b.joint.type = type;
  b.joint.axis = axis;
  b.joint.X_PJ = X_PJ;
  b.joint.lower = lo;
  b.joint.upper = hi;
  b.joint.velocity = 1.0;
  b.collisions = std::move(shapes);
  b.inertial.mass = 1.0;
  return b;
}
Body Object(const std::string& name, int parent, const Iso3& X, std::vector<Geometry> shapes) {
  Body b;
  b.name = name;
  b.parent = parent;
  b.joint.name = name + "_fixed";
  b.joint.type = JointType::kFixed;
  b.joint.X_PJ = X;
  b.collisions = std::move(shapes);
  b.is_object = true;
  b.inertial.mass = 0.2;
  return b;
}

// Planar base (x, y, yaw), 2-DOF torso, head, two arms (2-DOF shoulder through a body without
// shapes, elbow, wrist), a finger on each hand; table, tray with a cup on it, an obstacle.
Model TestRobot() {
  Model m;
  m.set_name("test_robot");
  const auto R = JointType::kRevolute;
  const auto P = JointType::kPrismatic;
  const int bx = m.AddBody(Link("base_x", 0, P, Vec3::UnitX(), Iso3::Identity(), -1, 1));
  const int by = m.AddBody(Link("base_y", bx, P, Vec3::UnitY(), Iso3::Identity(), -1, 1));
  const int base = m.AddBody(Link("base", by, R, Vec3::UnitZ(), Iso3::Identity(), -kPi, kPi, {Box(0.4, 0.3, 0.3, At(0, 0, 0.15))}));
  const int ty = m.AddBody(Link("torso_yaw", base, R, Vec3::UnitZ(), At(0, 0, 0.3), -1, 1));
  const int torso = m.AddBody(Link("torso", ty, R, Vec3::UnitY(), Iso3::Identity(), -0.3, 0.8,
                                   {Capsule(0.12, 0.4, At(0, 0, 0.3))}));
  const int pan = m.AddBody(Link("head_pan", torso, R, Vec3::UnitZ(), At(0, 0, 0.7), -1.4, 1.4));
  m.AddBody(Link("head", pan, R, Vec3::UnitY(), Iso3::Identity(), -0.6, 0.9, {Sphere(0.1, At(0, 0, 0.1))}));
  for (const std::string side : {"l", "r"}) {
    const double s = side == "l" ? 1.0 : -1.0;
    const int sp = m.AddBody(Link(side + "_shoulder", torso, R, Vec3::UnitY(), At(0, s * 0.25, 0.55), -2.5, 1.0));
    const int up = m.AddBody(Link(side + "_upper", sp, R, Vec3::UnitX(), Iso3::Identity(), s > 0 ? -0.3 : -1.5,
                                  s > 0 ? 1.5 : 0.3, {Capsule(0.05, 0.25, At(0, 0, -0.15))}));
    const int fo = m.AddBody(Link(side + "_forearm", up, R, Vec3::UnitY(), At(0, 0, -0.3), -2.0, 0.2,
                                  {Cylinder(0.04, 0.22, At(0, 0, -0.13))}));
    const int ha = m.AddBody(Link(side + "_hand", fo, R, Vec3::UnitZ(), At(0, 0, -0.26), -1.5, 1.5,
                                  {Box(0.08, 0.06, 0.1, At(0, 0, -0.06)), Sphere(0.035, At(0.02, 0, -0.1))}));
    m.AddBody(Link(side + "_finger", ha, P, Vec3::UnitY(), At(0, 0, -0.14), -0.02, 0.02,
                   {Box(0.02, 0.01, 0.05, At(0, 0, -0.025))}));
  }
  const int table = m.AddBody(Object("table", 0, At(0.8, 0, 0.675), {Box(0.6, 1.2, 0.05)}));
  (void)table;
  const int tray = m.AddBody(Object("tray", 0, At(0.65, 0.25, 0.71), {Box(0.3, 0.3, 0.02)}));
  m.AddBody(Object("cup", tray, At(0, 0, 0.06), {Cylinder(0.04, 0.1)}));
  m.AddBody(Object("obstacle", 0, At(0.6, -0.15, 0.9), {Cylinder(0.05, 0.4), Sphere(0.06, At(0, 0, 0.2))}));
  return m;
}

Eigen::VectorXd RandomConfiguration(const Model& model, std::mt19937& rng) {
  Eigen::VectorXd q(model.nq());
  for (int i = 0; i < model.nq(); ++i) {
    const Coordinate& c = model.coordinate(i);
    std::uniform_real_distribution<double> u(c.lower, c.upper);
    q[i] = u(rng);
  }
  return q;
}

bool HasPair(const Model& m, const CollisionModel& cm, const std::string& a, const std::string& b) {
  return cm.FindPair(m.BodyIndex(a), m.BodyIndex(b)) >= 0;
}

TEST(CollisionPairs, JointGroupsAdjacencyAndEnvironment) {
  const Model m = TestRobot();
  const CollisionModel cm(m);
  EXPECT_TRUE(cm.skipped_shapes().empty());
  auto sep = [&](const char* a, const char* b) { return cm.JointSeparation(m, m.BodyIndex(a), m.BodyIndex(b)); };
  EXPECT_EQ(sep("l_upper", "torso"), 1);     // 2-DOF shoulder through a body without shapes: one group
  EXPECT_EQ(sep("l_forearm", "torso"), 2);
  EXPECT_EQ(sep("l_hand", "l_finger"), 1);
  EXPECT_EQ(sep("l_finger", "l_forearm"), 2);
  EXPECT_EQ(sep("l_hand", "r_hand"), 6);
  EXPECT_EQ(sep("base", "table"), 1);        // the planar base (x, y, yaw) counts once
  EXPECT_EQ(sep("tray", "cup"), 0);
  EXPECT_EQ(sep("table", "obstacle"), 0);
  // Adjacent groups are excluded; farther ones are kept.
  EXPECT_FALSE(HasPair(m, cm, "l_upper", "torso"));
  EXPECT_FALSE(HasPair(m, cm, "l_hand", "l_forearm"));
  EXPECT_FALSE(HasPair(m, cm, "l_hand", "l_finger"));
  EXPECT_FALSE(HasPair(m, cm, "head", "torso"));
  EXPECT_FALSE(HasPair(m, cm, "torso", "base"));
  EXPECT_TRUE(HasPair(m, cm, "l_forearm", "torso"));
  EXPECT_TRUE(HasPair(m, cm, "l_hand", "r_hand"));
  EXPECT_TRUE(HasPair(m, cm, "l_hand", "head"));
  // Robot vs environment, never environment vs environment (cup resting on the tray).
  EXPECT_TRUE(HasPair(m, cm, "l_hand", "table"));
  EXPECT_TRUE(HasPair(m, cm, "base", "obstacle"));
  EXPECT_TRUE(HasPair(m, cm, "l_hand", "cup"));
  EXPECT_FALSE(HasPair(m, cm, "cup", "tray"));
  EXPECT_FALSE(HasPair(m, cm, "table", "tray"));
  EXPECT_FALSE(HasPair(m, cm, "obstacle", "table"));
  const int p = cm.FindPair(m.BodyIndex("table"), m.BodyIndex("l_hand"));
  EXPECT_EQ(cm.pairs()[p].kind, PairKind::kEnvironment);
  EXPECT_EQ(cm.pairs()[p].body_a, m.BodyIndex("l_hand"));  // robot side first
  EXPECT_EQ(cm.pairs()[p].num_shape_pairs, 2);             // box and sphere of the hand
  EXPECT_EQ(cm.role(m.BodyIndex("cup")), BodyRole::kEnvironment);
  EXPECT_EQ(cm.role(m.BodyIndex("l_hand")), BodyRole::kRobot);
}

TEST(CollisionPairs, SeparationOption) {
  const Model m = TestRobot();
  CollisionOptions o;
  o.min_joint_separation = 0;
  const CollisionModel all(m, o);
  EXPECT_TRUE(HasPair(m, all, "l_upper", "torso"));
  EXPECT_TRUE(HasPair(m, all, "l_hand", "l_forearm"));
  EXPECT_FALSE(HasPair(m, all, "tray", "cup"));
  o.min_joint_separation = 2;
  const CollisionModel fewer(m, o);
  EXPECT_FALSE(HasPair(m, fewer, "l_forearm", "torso"));
  EXPECT_TRUE(HasPair(m, fewer, "l_hand", "torso"));
  EXPECT_GT(all.num_pairs(), fewer.num_pairs());
}

TEST(CollisionPairs, OverlapAtReferenceExcludes) {
  // Two links of a 3-link chain bent back onto the first at q = 0.
  Model m;
  const int l0 = m.AddBody(Link("l0", 0, JointType::kRevolute, Vec3::UnitZ(), Iso3::Identity(), -1, 1,
                                {Box(0.4, 0.1, 0.1, At(0.2, 0, 0))}));
  const int l1 = m.AddBody(Link("l1", l0, JointType::kRevolute, Vec3::UnitZ(), At(0.4, 0, 0), -1, 1,
                                {Capsule(0.03, 0.1, Rot(kPi / 2, Vec3::UnitY(), Vec3(0.05, 0, 0)))}));
  m.AddBody(Link("l2", l1, JointType::kRevolute, Vec3::UnitZ(), At(0.1, 0, 0), -1, 1,
                 {Sphere(0.05, At(-0.3, 0.0, 0.0))}));  // sits inside l0's box at q = 0
  const CollisionModel cm(m);
  EXPECT_FALSE(HasPair(m, cm, "l0", "l2"));
  CollisionOptions keep;
  keep.reference_clearance = -1.0;  // no exclusion by distance
  const CollisionModel cm2(m, keep);
  EXPECT_TRUE(HasPair(m, cm2, "l0", "l2"));
  // A different reference configuration where they are apart keeps the pair.
  CollisionOptions ref;
  ref.reference_q = Eigen::Vector3d(0, 1.0, 1.0);
  const CollisionModel cm3(m, ref);
  EXPECT_TRUE(HasPair(m, cm3, "l0", "l2"));
  // Clearance: the forearm–torso pair of the test robot is 0.09 apart at q = 0.
  const Model r = TestRobot();
  CollisionOptions clear;
  clear.reference_clearance = 0.1;
  EXPECT_FALSE(HasPair(r, CollisionModel(r, clear), "l_forearm", "torso"));
  EXPECT_TRUE(HasPair(r, CollisionModel(r), "l_forearm", "torso"));
}

TEST(CollisionPairs, IncludeExcludeAndFilter) {
  const Model m = TestRobot();
  CollisionOptions o;
  o.include = {{"l_hand", "l_forearm"}, {"cup", "table"}};
  o.exclude = {{"head", "*"}, {"l_hand", "r_hand"}};
  const CollisionModel cm(m, o);
  EXPECT_TRUE(HasPair(m, cm, "l_hand", "l_forearm"));
  EXPECT_TRUE(HasPair(m, cm, "cup", "table"));
  EXPECT_FALSE(HasPair(m, cm, "l_hand", "r_hand"));
  for (const CollisionPair& p : cm.pairs()) {
    EXPECT_NE(p.body_a, m.BodyIndex("head"));
    EXPECT_NE(p.body_b, m.BodyIndex("head"));
  }
  const CollisionModel plain(m);
  PairFilter f;
  f.bodies = {"l_hand"};
  f.others = {"obstacle"};
  const std::vector<int> one = plain.SelectPairs(m, f);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0], plain.FindPair(m.BodyIndex("obstacle"), m.BodyIndex("l_hand")));
  PairFilter env;
  env.self = false;
  for (int i : plain.SelectPairs(m, env)) EXPECT_EQ(plain.pairs()[i].kind, PairKind::kEnvironment);
  PairFilter self;
  self.environment = false;
  EXPECT_EQ(plain.SelectPairs(m, env).size() + plain.SelectPairs(m, self).size(), std::size_t(plain.num_pairs()));
  PairFilter involving;
  involving.bodies = {"table"};
  for (int i : plain.SelectPairs(m, involving))
    EXPECT_TRUE(plain.pairs()[i].body_b == m.BodyIndex("table") || plain.pairs()[i].body_a == m.BodyIndex("table"));
  PairFilter unknown;
  unknown.others = {"nothing"};
  EXPECT_THROW(plain.SelectPairs(m, unknown), InputError);
}

TEST(CollisionPairs, AttachToHandAndRelease) {
  Model m = TestRobot();
  CollisionModel cm(m);
  Data data(m);
  std::mt19937 rng(7);
  const Eigen::VectorXd q = RandomConfiguration(m, rng);
  ForwardKinematics(m, data, q);
  const int cup = m.BodyIndex("cup"), tray = m.BodyIndex("tray");
  EXPECT_TRUE(HasPair(m, cm, "cup", "l_hand"));
  EXPECT_FALSE(HasPair(m, cm, "cup", "table"));
  EXPECT_FALSE(HasPair(m, cm, "cup", "obstacle"));

  Attach(m, data, cup, m.BodyIndex("l_hand"));
  ForwardKinematics(m, data, q);
  cm.UpdatePairs(m, q);
  EXPECT_EQ(cm.role(cup), BodyRole::kAttached);
  // The carried cup is checked against the environment ...
  for (const char* env : {"table", "tray", "obstacle"}) {
    const int p = cm.FindPair(cup, m.BodyIndex(env));
    ASSERT_GE(p, 0) << env;
    EXPECT_EQ(cm.pairs()[p].kind, PairKind::kEnvironment);
    EXPECT_TRUE(cm.pairs()[p].attached);
    EXPECT_EQ(cm.pairs()[p].body_a, cup);
  }
  // ... and the robot, except the carrying hand's chain.
  EXPECT_FALSE(HasPair(m, cm, "cup", "l_hand"));
  EXPECT_FALSE(HasPair(m, cm, "cup", "l_finger"));
  EXPECT_FALSE(HasPair(m, cm, "cup", "l_forearm"));
  EXPECT_TRUE(HasPair(m, cm, "cup", "r_hand"));
  EXPECT_TRUE(HasPair(m, cm, "cup", "head"));
  const int p = cm.FindPair(cup, m.BodyIndex("r_hand"));
  EXPECT_EQ(cm.pairs()[p].kind, PairKind::kSelf);
  // "the carried object vs the obstacle" for the optimiser.
  PairFilter f;
  f.attached_only = true;
  f.self = false;
  f.others = {"obstacle"};
  const std::vector<int> sel = cm.SelectPairs(m, f);
  ASSERT_EQ(sel.size(), 1u);
  EXPECT_EQ(sel[0], cm.FindPair(cup, m.BodyIndex("obstacle")));

  // Release onto the table: back to the environment, no pairs with table or tray.
  Detach(m, data, cup, m.BodyIndex("table"));
  ForwardKinematics(m, data, q);
  cm.UpdatePairs(m, q);
  EXPECT_EQ(cm.role(cup), BodyRole::kEnvironment);
  EXPECT_FALSE(HasPair(m, cm, "cup", "table"));
  EXPECT_FALSE(HasPair(m, cm, "cup", "tray"));
  EXPECT_TRUE(HasPair(m, cm, "cup", "l_hand"));

  // Carry the tray with the cup on it: both attached, not paired with each other.
  Detach(m, data, cup, tray);
  Attach(m, data, tray, m.BodyIndex("r_hand"));
  ForwardKinematics(m, data, q);
  cm.UpdatePairs(m, q);
  EXPECT_EQ(cm.role(tray), BodyRole::kAttached);
  EXPECT_EQ(cm.role(cup), BodyRole::kAttached);
  EXPECT_FALSE(HasPair(m, cm, "cup", "tray"));
  EXPECT_TRUE(HasPair(m, cm, "cup", "table"));
  EXPECT_TRUE(HasPair(m, cm, "tray", "table"));
  EXPECT_FALSE(HasPair(m, cm, "tray", "r_hand"));
  EXPECT_FALSE(HasPair(m, cm, "cup", "r_forearm"));
}

TEST(CollisionPairs, AttachedOverlapTestedAtAttachConfiguration) {
  // A cup grasped by the left hand while the right hand touches it (bimanual grasp): the
  // cup–right-hand pair overlaps at the attach configuration and is left out.
  Model m = TestRobot();
  Data data(m);
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(m.nq());
  ForwardKinematics(m, data, q);
  const int cup = m.BodyIndex("cup");
  // Put the cup between the hands: re-hang it under the world right at the right hand.
  Iso3 X_W = data.X_WB[m.BodyIndex("r_hand")] * At(0, 0.02, -0.06);
  m.Reparent(cup, 0, X_W);
  ForwardKinematics(m, data, q);
  Attach(m, data, cup, m.BodyIndex("l_hand"));
  ForwardKinematics(m, data, q);
  CollisionModel cm(m);
  cm.UpdatePairs(m, q);
  EXPECT_FALSE(HasPair(m, cm, "cup", "r_hand"));
  CollisionOptions keep;
  keep.reference_clearance = -1;
  CollisionModel cm2(m, keep);
  cm2.UpdatePairs(m, q);
  EXPECT_TRUE(HasPair(m, cm2, "cup", "r_hand"));
}

// ---- proximity cost and its gradient -----------------------------------------------------

TEST(ProximityPenalty, SmoothAtMarginAndGrowing) {
  const double ds = 0.1;
  double dh = 1;
  EXPECT_EQ(ProximityPenalty(0.1, ds, &dh), 0.0);
  EXPECT_EQ(dh, 0.0);
  EXPECT_EQ(ProximityPenalty(0.3, ds, &dh), 0.0);
  EXPECT_NEAR(ProximityPenalty(0.0, ds), 1.0, 1e-15);
  EXPECT_NEAR(ProximityPenalty(-0.1, ds), 8.0, 1e-12);
  // C² at d_s: from below, h, h′ and h″ vanish as (d_s − d)³, ², ¹.
  for (double e : {1e-2, 1e-3, 1e-4}) {
    double g1 = 0, g2 = 0;
    const double v = ProximityPenalty(ds - e, ds, &g1);
    ProximityPenalty(ds - e - 1e-7, ds, &g2);
    const double u = e / ds;
    EXPECT_NEAR(v, u * u * u, 1e-15);
    EXPECT_NEAR(g1, -3 * u * u / ds, 1e-12);
    EXPECT_NEAR((g2 - g1) / -1e-7, 6 * u / (ds * ds), 1e-3 + 1e-4 * u / (ds * ds));
  }
  // Monotone decreasing, derivative matches differences.
  for (double d = -0.2; d < 0.1; d += 0.01) {
    double g = 0;
    ProximityPenalty(d, ds, &g);
    EXPECT_LT(g, 0.0);
    EXPECT_NEAR(g, (ProximityPenalty(d + 1e-7, ds) - ProximityPenalty(d - 1e-7, ds)) / 2e-7, 1e-5);
  }
}

// Central differences of H at q, compared to the analytic gradient. Returns false (and does
// not compare) when some evaluated shape pair is too close to contact for unique points.
bool IsSwept(Geometry::Kind k) { return k == Geometry::Kind::kSphere || k == Geometry::Kind::kCapsule; }

struct GradientCheck {
  int active = 0;
  bool checked = false;
};
GradientCheck CheckGradient(const Model& m, const CollisionModel& cm, std::span<const int> pairs, const Eigen::VectorXd& q,
                            double margin, double min_abs_d, double h, double rtol) {
  Data data(m);
  CollisionData cd(cm);
  ForwardKinematics(m, data, q);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(m.nq());
  const double H = ProximityCost(cm, m, data, cd, pairs, margin, g);
  GradientCheck out;
  for (int i : pairs) {
    const CollisionPair& p = cm.pairs()[i];
    for (int k = p.first_shape_pair; k < p.first_shape_pair + p.num_shape_pairs; ++k) {
      const PairDistance& r = cd.shape_results[k];
      if (!r.exact) continue;
      const ShapePair& sp = cm.shape_pairs()[k];
      const bool exact_signed = IsSwept(cm.shapes()[sp.shape_a].kind) && IsSwept(cm.shapes()[sp.shape_b].kind);
      if (r.distance < min_abs_d && !(exact_signed && r.distance < -min_abs_d)) return out;
      if (std::abs(r.distance - margin) < 1e-3) return out;
      if (r.distance < margin) ++out.active;
    }
  }
  if (out.active == 0) return out;
  Eigen::VectorXd fd(m.nq());
  Eigen::VectorXd empty;
  for (int j = 0; j < m.nq(); ++j) {
    Eigen::VectorXd qp = q, qm = q;
    qp[j] += h;
    qm[j] -= h;
    ForwardKinematics(m, data, qp);
    const double Hp = ProximityCost(cm, m, data, cd, pairs, margin, empty);
    ForwardKinematics(m, data, qm);
    const double Hm = ProximityCost(cm, m, data, cd, pairs, margin, empty);
    fd[j] = (Hp - Hm) / (2 * h);
  }
  EXPECT_GT(H, 0.0);
  EXPECT_LE((g - fd).norm(), rtol * std::max(1.0, g.norm()))
      << "q = " << q.transpose() << "\nanalytic " << g.transpose() << "\nnumeric  " << fd.transpose();
  out.checked = true;
  return out;
}

std::vector<int> AllPairs(const CollisionModel& cm) {
  std::vector<int> v(cm.num_pairs());
  for (int i = 0; i < cm.num_pairs(); ++i) v[i] = i;
  return v;
}

TEST(ProximityGradient, TestRobotMatchesCentralDifferences) {
  const Model m = TestRobot();
  const CollisionModel cm(m);
  std::mt19937 rng(42);
  int checked = 0, active = 0;
  for (int trial = 0; trial < 60 && checked < 20; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(m, rng);
    const GradientCheck c = CheckGradient(m, cm, AllPairs(cm), q, 0.25, 0.003, 1e-5, 2e-5);
    checked += c.checked;
    active += c.active;
  }
  EXPECT_GE(checked, 10);
  EXPECT_GE(active, 50);
}

TEST(ProximityGradient, PenetratingSweptShapes) {
  // Capsule and sphere pairs have exact signed distances, also in penetration.
  Model m;
  const int a = m.AddBody(Link("a", 0, JointType::kRevolute, Vec3::UnitZ(), Iso3::Identity(), -3, 3,
                               {Capsule(0.05, 0.3, Rot(kPi / 2, Vec3::UnitY(), Vec3(0.25, 0, 0)))}));
  m.AddBody(Link("b", a, JointType::kRevolute, Vec3::UnitY(), At(0.4, 0, 0), -3, 3,
                 {Capsule(0.04, 0.2, At(0, 0, 0.1)), Sphere(0.05, At(0, 0, 0.25))}));
  m.AddBody(Object("post", 0, At(0.3, 0.12, 0), {Capsule(0.06, 0.6)}));
  m.AddBody(Object("ball", 0, At(0.45, -0.1, 0.2), {Sphere(0.08)}));
  CollisionOptions o;
  o.min_joint_separation = 0;
  const CollisionModel cm(m, o);
  std::mt19937 rng(3);
  int checked = 0, penetrating = 0;
  for (int trial = 0; trial < 200 && checked < 20; ++trial) {
    Eigen::VectorXd q(2);
    q << std::uniform_real_distribution<double>(-0.6, 0.6)(rng), std::uniform_real_distribution<double>(-1.5, 1.5)(rng);
    Data data(m);
    ForwardKinematics(m, data, q);
    CollisionData cd(cm);
    if (MinimumDistance(cm, data, cd) > -0.005) continue;
    ++penetrating;
    checked += CheckGradient(m, cm, AllPairs(cm), q, 0.1, 0.003, 1e-5, 1e-6).checked;
  }
  EXPECT_GE(checked, 5) << penetrating;
}

TEST(ProximityGradient, CarriedObjectGetsArmGradient) {
  Model m = TestRobot();
  Data data(m);
  std::mt19937 rng(11);
  CollisionModel cm(m);
  int checked = 0;
  for (int trial = 0; trial < 80 && checked < 8; ++trial) {
    Model mm = m;
    const Eigen::VectorXd q = RandomConfiguration(mm, rng);
    Data d(mm);
    ForwardKinematics(mm, d, q);
    // Put the cup into the left hand (wherever the hand is) and carry it.
    mm.Reparent(mm.BodyIndex("cup"), mm.BodyIndex("l_hand"), At(0.0, 0.0, -0.2));
    ForwardKinematics(mm, d, q);
    CollisionModel c(mm);
    c.UpdatePairs(mm, q);
    PairFilter f;
    f.bodies = {"cup"};
    const std::vector<int> pairs = c.SelectPairs(mm, f);
    ASSERT_FALSE(pairs.empty());
    checked += CheckGradient(mm, c, pairs, q, 0.3, 0.003, 1e-5, 2e-5).checked;
  }
  EXPECT_GE(checked, 4);
}

// Temporal coherence (CollisionData::BeginSequence): along a trajectory, and across jumps
// between unrelated configurations, the cost, the gradient and every result within the margin
// are bit-identical to independent queries, while pairs far from the margin are skipped.
TEST(ProximityCost, SequenceSkipsFarPairsWithIdenticalResults) {
  const Model m = TestRobot();
  const CollisionModel cm(m);
  const std::vector<int> pairs = AllPairs(cm);
  const double margin = 0.08;
  std::mt19937 rng(5);
  Data data(m);
  CollisionData plain(cm), seq(cm);
  seq.BeginSequence();
  Eigen::VectorXd g0(m.nq()), g1(m.nq());
  int skips = 0, active = 0, states = 0;
  for (int leg = 0; leg < 6; ++leg) {
    // A straight line between two random configurations in 60 steps; the sequence goes on
    // across the jump to the next leg's start.
    const Eigen::VectorXd a = RandomConfiguration(m, rng), b = RandomConfiguration(m, rng);
    for (int t = 0; t <= 60; ++t, ++states) {
      const Eigen::VectorXd q = a + (b - a) * (t / 60.0);
      ForwardKinematics(m, data, q);
      g0.setZero();
      g1.setZero();
      const double H0 = ProximityCost(cm, m, data, plain, pairs, margin, g0);
      const double H1 = ProximityCost(cm, m, data, seq, pairs, margin, g1);
      ASSERT_EQ(H0, H1) << "leg " << leg << " step " << t;
      ASSERT_TRUE(g0 == g1) << "leg " << leg << " step " << t;
      for (std::size_t k = 0; k < cm.shape_pairs().size(); ++k) {
        const PairDistance& r0 = plain.shape_results[k];
        const PairDistance& r1 = seq.shape_results[k];
        const bool within = r0.exact && r0.distance < margin;
        active += within;
        ASSERT_EQ(within, r1.exact && r1.distance < margin) << "shape pair " << k;
        if (within) ASSERT_EQ(r0.distance, r1.distance) << "shape pair " << k;
        if (!r1.exact) ASSERT_GE(r1.distance, margin) << "a skipped pair's bound";
        if (r0.exact && !r1.exact) ASSERT_GE(r0.distance, margin) << "skipped although within the margin";
      }
      skips += seq.coherence_skips();
      EXPECT_EQ(plain.coherence_skips(), 0);
    }
  }
  EXPECT_GT(active, 0);
  EXPECT_GT(skips, static_cast<int>(cm.shape_pairs().size()) * states / 4)
      << "few far pairs skipped: " << skips << " of " << cm.shape_pairs().size() * states;
  seq.EndSequence();
  EXPECT_FALSE(seq.in_sequence());
}

TEST(ProximityCost, InputErrors) {
  const Model m = TestRobot();
  const CollisionModel cm(m);
  Data data(m);
  ForwardKinematics(m, data, Eigen::VectorXd::Zero(m.nq()));
  CollisionData cd(cm);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(3);
  EXPECT_THROW(ProximityCost(cm, m, data, cd, 0.1, g), InputError);
  Eigen::VectorXd g2 = Eigen::VectorXd::Zero(m.nq());
  EXPECT_THROW(ProximityCost(cm, m, data, cd, 0.0, g2), InputError);
  const std::vector<int> bad = {cm.num_pairs()};
  EXPECT_THROW(ProximityCost(cm, m, data, cd, bad, 0.1, g2), InputError);
  Model other;
  Data other_data(other);
  EXPECT_THROW(ComputeDistances(cm, other_data, cd), InputError);
  const CollisionModel cm2(m);
  CollisionData cd2(cm2);
  EXPECT_THROW(ComputeDistances(cm, data, cd2), InputError);
}

TEST(CollisionQueries, MinimumDistanceAndClosestPairs) {
  const Model m = TestRobot();
  const CollisionModel cm(m);
  Data data(m);
  std::mt19937 rng(5);
  CollisionData cd(cm);
  for (int trial = 0; trial < 10; ++trial) {
    ForwardKinematics(m, data, RandomConfiguration(m, rng));
    int best = -1;
    const double dmin = MinimumDistance(cm, data, cd, &best);
    ComputeDistances(cm, data, cd);
    double ref = std::numeric_limits<double>::infinity();
    for (const PairDistance& r : cd.pair_results) ref = std::min(ref, r.distance);
    EXPECT_DOUBLE_EQ(dmin, ref);
    EXPECT_DOUBLE_EQ(cd.pair_results[best].distance, ref);
    // Against every shape pair computed exactly (ProximityCost with a margin beyond all
    // bounds skips nothing).
    Eigen::VectorXd none;
    ProximityCost(cm, m, data, cd, 100.0, none);
    CollisionData pruned_data(cm);
    ComputeDistances(cm, data, pruned_data);
    for (int i = 0; i < cm.num_pairs(); ++i) {
      const CollisionPair& p = cm.pairs()[i];
      double brute = std::numeric_limits<double>::infinity();
      for (int k = p.first_shape_pair; k < p.first_shape_pair + p.num_shape_pairs; ++k) {
        ASSERT_TRUE(cd.shape_results[k].exact);
        brute = std::min(brute, cd.shape_results[k].distance);
      }
      const PairDistance& pruned = pruned_data.pair_results[i];
      EXPECT_TRUE(pruned.exact);
      EXPECT_DOUBLE_EQ(pruned.distance, brute) << i;
    }
    const std::vector<ClosestPair> top = ClosestPairs(cm, m, data, cd, 5);
    ASSERT_EQ(top.size(), 5u);
    EXPECT_DOUBLE_EQ(top[0].result.distance, ref);
    for (int i = 1; i < 5; ++i) EXPECT_LE(top[i - 1].result.distance, top[i].result.distance);
  }
}

TEST(CollisionAllocation, NoneOnTestRobot) {
  if (MOTIF_TEST_SANITIZED_ALLOCATOR) GTEST_SKIP() << "allocation counting is off under sanitizers";
  const Model m = TestRobot();
  const CollisionModel cm(m);
  Data data(m);
  CollisionData cd(cm);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(m.nq());
  std::mt19937 rng(9);
  int measured = 0, penetrating = 0;
  for (int trial = 0; trial < 30; ++trial) {
    ForwardKinematics(m, data, RandomConfiguration(m, rng));
    ++measured;
    penetrating += MinimumDistance(cm, data, cd) < 0.0;
    g_allocations = 0;
    g_counting = true;
    ComputeDistances(cm, data, cd);
    const double H = ProximityCost(cm, m, data, cd, 0.3, g);
    const double d = MinimumDistance(cm, data, cd);
    g_counting = false;
    EXPECT_EQ(g_allocations.load(), 0);
    EXPECT_GE(H, 0.0);
    EXPECT_LT(d, 1.0);
  }
  EXPECT_EQ(measured, 30);
  EXPECT_GE(penetrating, 3);
}

// ---- the bundled humanoid and its scenes ---------------------------------------------------

TEST(CollisionHumanoid, DefaultSceneGradientAndPairs) {
  Model m = LoadUrdf(DefaultRobotPath());
  const Scene scene = LoadScene(DefaultScenePath());
  AddScene(m, scene);
  const CollisionModel cm(m);
  EXPECT_TRUE(cm.skipped_shapes().empty());
  EXPECT_GT(cm.num_pairs(), 50);
  // Adjacent links are not paired; the two hands, hand and table, hand and cups are.
  EXPECT_FALSE(HasPair(m, cm, "left_hand", "left_forearm"));
  EXPECT_FALSE(HasPair(m, cm, "left_hand", "left_finger_a"));
  EXPECT_FALSE(HasPair(m, cm, "left_finger_a", "left_finger_b"));  // mimic: one joint group
  EXPECT_EQ(cm.JointSeparation(m, m.BodyIndex("left_finger_a"), m.BodyIndex("left_finger_b")), 1);
  EXPECT_EQ(cm.JointSeparation(m, m.BodyIndex("left_finger_a"), m.BodyIndex("left_forearm")), 2);
  EXPECT_EQ(cm.JointSeparation(m, m.BodyIndex("left_hand"), m.BodyIndex("left_forearm")), 1);  // 3-DOF wrist
  EXPECT_TRUE(HasPair(m, cm, "left_hand", "right_hand"));
  EXPECT_TRUE(HasPair(m, cm, "left_hand", "table"));
  EXPECT_TRUE(HasPair(m, cm, "left_forearm", "cup_red"));
  EXPECT_FALSE(HasPair(m, cm, "cup_red", "table"));
  // Nothing of the robot overlaps at the start configuration.
  Data data(m);
  const Eigen::VectorXd q0 = SceneStartConfiguration(m, scene);
  ForwardKinematics(m, data, q0);
  CollisionData cd(cm);
  EXPECT_GT(MinimumDistance(cm, data, cd), 0.0);

  std::mt19937 rng(2024);
  int checked = 0;
  Eigen::VectorXd g = Eigen::VectorXd::Zero(m.nq());
  for (int trial = 0; trial < 80 && checked < 12; ++trial) {
    Eigen::VectorXd q = RandomConfiguration(m, rng);
    q.head(3) *= 0.1;  // keep the base near the table
    checked += CheckGradient(m, cm, AllPairs(cm), q, 0.15, 0.003, 1e-5, 2e-5).checked;
    // No operator new in the queries (penetrating configurations included).
    ForwardKinematics(m, data, q);
    g_allocations = 0;
    g_counting = true;
    ComputeDistances(cm, data, cd);
    ProximityCost(cm, m, data, cd, 0.05, g);
    MinimumDistance(cm, data, cd);
    g_counting = false;
    EXPECT_EQ(g_allocations.load(), 0);
  }
  EXPECT_GE(checked, 6);
}

TEST(CollisionHumanoid, SeparatingAxisBoundCullsAndNeverExceedsTheDistance) {
  // ShapeQuery::Distance with a finite cutoff returns a bound (exact = false) only if that bound
  // is at least the cutoff and at most the true distance; a shape pair closer than the cutoff
  // is always computed exactly. The separating-axis bound culls pairs the bounding spheres let
  // through.
  Model m = LoadUrdf(DefaultRobotPath());
  const Scene scene = LoadScene(SceneDirectory() + "/stack_obstacle.json");
  AddScene(m, scene);
  const CollisionModel cm(m);
  CollisionData cd(cm);
  ShapeQuery& query = cd.narrow_phase;
  Data data(m);
  std::mt19937 rng(11);
  int culled_by_axes = 0, near = 0, checked = 0;
  for (int trial = 0; trial < 6; ++trial) {
    Eigen::VectorXd q = trial == 0 ? SceneStartConfiguration(m, scene) : RandomConfiguration(m, rng);
    if (trial > 0) q.head(3) *= 0.1;  // keep the base near the table
    ForwardKinematics(m, data, q);
    for (const double cutoff : {0.02, 0.06, 0.1}) {
      for (const ShapePair& sp : cm.shape_pairs()) {
        query.NewQuery();
        PairDistance exact, r;
        query.Distance(data, sp.shape_a, sp.shape_b, std::numeric_limits<double>::infinity(), exact);
        query.Distance(data, sp.shape_a, sp.shape_b, cutoff, r);
        ASSERT_TRUE(exact.exact);
        ++checked;
        if (exact.distance < cutoff) {
          ++near;
          EXPECT_TRUE(r.exact) << "shape pair " << sp.shape_a << "-" << sp.shape_b << " at " << exact.distance;
        }
        if (r.exact) {
          EXPECT_NEAR(r.distance, exact.distance, 1e-12);
        } else {
          EXPECT_GE(r.distance, cutoff);
          EXPECT_LE(r.distance, exact.distance + 1e-9) << "shape pair " << sp.shape_a << "-" << sp.shape_b;
          if (query.Bound(data, sp.shape_a, sp.shape_b) < cutoff) ++culled_by_axes;
        }
      }
    }
  }
  std::printf("%d shape-pair queries, %d closer than the cutoff, %d culled by a separating axis\n", checked, near,
              culled_by_axes);
  EXPECT_GT(near, 0);
  EXPECT_GT(culled_by_axes, 0);
}

TEST(CollisionHumanoid, CarryCupAndTray) {
  Model m = LoadUrdf(DefaultRobotPath());
  const Scene scene = LoadScene(SceneDirectory() + "/bimanual_stack.json");
  AddScene(m, scene);
  CollisionModel cm(m);
  EXPECT_FALSE(HasPair(m, cm, "cup_green", "tray"));
  EXPECT_FALSE(HasPair(m, cm, "tray", "table"));
  Data data(m);
  const Eigen::VectorXd q = SceneStartConfiguration(m, scene);
  ForwardKinematics(m, data, q);

  Attach(m, data, "cup_red", "left_grasp");
  ForwardKinematics(m, data, q);
  cm.UpdatePairs(m, q);
  EXPECT_TRUE(HasPair(m, cm, "cup_red", "table"));
  EXPECT_TRUE(HasPair(m, cm, "cup_red", "cup_blue"));
  EXPECT_TRUE(HasPair(m, cm, "cup_red", "right_hand"));
  EXPECT_FALSE(HasPair(m, cm, "cup_red", "left_hand"));
  EXPECT_FALSE(HasPair(m, cm, "cup_red", "left_finger_a"));
  EXPECT_FALSE(HasPair(m, cm, "cup_red", "left_finger_b"));
  EXPECT_FALSE(HasPair(m, cm, "cup_red", "left_forearm"));

  Attach(m, data, "tray", "right_grasp");
  ForwardKinematics(m, data, q);
  cm.UpdatePairs(m, q);
  EXPECT_EQ(cm.role(m.BodyIndex("cup_green")), BodyRole::kAttached);
  EXPECT_FALSE(HasPair(m, cm, "cup_green", "tray"));
  EXPECT_FALSE(HasPair(m, cm, "cup_green", "cup_yellow"));
  EXPECT_TRUE(HasPair(m, cm, "tray", "table"));
  EXPECT_TRUE(HasPair(m, cm, "cup_green", "table"));
  EXPECT_TRUE(HasPair(m, cm, "cup_green", "cup_red"));  // carried by different hands
  EXPECT_FALSE(HasPair(m, cm, "tray", "right_hand"));
}

// ---- a robot with STL meshes (../shared/robots/panda) --------------------------------------

TEST(CollisionMesh, PandaStlHullsGradient) {
  const std::string path = std::string(MOTIF_SHARED_DIR) + "/robots/panda/panda.urdf";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not present";
  Model m = LoadUrdf(path);
  // The README maps package://example-robot-data/robots/panda_description/ to the folder.
  const std::string prefix = "robots/panda_description/";
  for (int b = 0; b < m.num_bodies(); ++b)
    for (Geometry& g : m.mutable_body(b).collisions) {
      const auto at = g.mesh.find(prefix);
      if (at != std::string::npos) g.mesh = std::string(MOTIF_SHARED_DIR) + "/robots/panda/" + g.mesh.substr(at + prefix.size());
    }
  const CollisionModel cm(m);
  EXPECT_TRUE(cm.skipped_shapes().empty()) << cm.skipped_shapes().front();
  int meshes = 0;
  for (const CollisionShape& s : cm.shapes()) meshes += s.kind == Geometry::Kind::kMesh;
  EXPECT_GE(meshes, 8);
  EXPECT_GT(cm.num_pairs(), 5);
  std::mt19937 rng(17);
  int checked = 0;
  for (int trial = 0; trial < 80 && checked < 8; ++trial)
    checked += CheckGradient(m, cm, AllPairs(cm), RandomConfiguration(m, rng), 0.1, 0.003, 1e-5, 2e-5).checked;
  EXPECT_GE(checked, 4);
}

}  // namespace
}  // namespace motif
