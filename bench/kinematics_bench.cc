// Kinematics/<robot> and KdlKinematics/<robot>: one evaluation = forward kinematics of every
// body plus the geometric Jacobians of both hands, on the same URDF and the same
// configurations, ours (model/kinematics.h) side by side with Orocos KDL.
//
// Fairness:
// - Both sides treat mimic joints as independent coordinates (LoadOptions::couple_mimic =
//   false, as KDL does), so both compute the same q dimension and Jacobian width.
// - The configuration changes every iteration (16 seeded random configurations in the limits,
//   in turn): KDL::Joint caches its last pose per joint value (Joint::q_previous), and a
//   constant q would let it skip all the trigonometry. Ours has no such cache.
// - "FK of all bodies" for KDL: the tree is cut into disjoint chains (each chain continues the
//   first child; every other child starts a new chain at its parent), each evaluated with one
//   ChainFkSolverPos_recursive::JntToCart(q, frames) call and placed on its parent chain's
//   tip frame. Every segment pose is computed exactly once, as in ours. The alternative,
//   TreeFkSolverPos_recursive::JntToCart once per segment, recomputes the path from the root
//   for every segment and a string lookup per call; it is registered as
//   KdlTreeFkPerSegment/<robot> for comparison (not matched by the 'Kinematics' filter).
// - Hand Jacobians for KDL: TreeJntToJacSolver::JntToJac per hand (reference point: the hand
//   frame origin, root axes, as ours). In set-up, the KDL results are checked against ours
//   in all 16 configurations (counter max_diff_vs_motif).
//
// Heap allocations: global operator new is replaced in this file (for all of motif_bench); it
// counts only while g_count_allocations is set, i.e. during the timed loop of these benchmarks,
// and the count per iteration is reported as the counter allocs_per_iter.
#include "model/kinematics.h"
#include "model/model.h"

#include <benchmark/benchmark.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <new>
#include <random>
#include <string>
#include <vector>

#ifdef MOTIF_HAVE_KDL
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/tree.hpp>
#include <kdl/treefksolverpos_recursive.hpp>
#include <kdl/treejnttojacsolver.hpp>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <map>
#endif

namespace {
std::atomic<bool> g_count_allocations{false};
std::atomic<long> g_allocations{0};

void* CountedAlloc(std::size_t size, std::size_t align) {
  if (g_count_allocations.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (size == 0) size = 1;
  return align > alignof(std::max_align_t) ? std::aligned_alloc(align, (size + align - 1) / align * align)
                                           : std::malloc(size);
}
}  // namespace

void* operator new(std::size_t size) {
  if (void* p = CountedAlloc(size, 0)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  if (void* p = CountedAlloc(size, 0)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t size, std::align_val_t align) {
  if (void* p = CountedAlloc(size, static_cast<std::size_t>(align))) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t align) {
  if (void* p = CountedAlloc(size, static_cast<std::size_t>(align))) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept { return CountedAlloc(size, 0); }
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept { return CountedAlloc(size, 0); }
// GCC 12 flags free() in a replaced operator delete as mismatched with new, although the
// replaced operator new above allocates with malloc: a known false positive of the warning.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace motif {
namespace {

constexpr int kNumConfigurations = 16;  // a power of two (index by & mask)

struct RobotSpec {
  std::string name, urdf, left, right;
};

std::vector<RobotSpec> BenchRobots() {
  std::vector<RobotSpec> robots;
  if (std::filesystem::exists(DefaultRobotPath()))
    robots.push_back({"humanoid", DefaultRobotPath(), "left_hand", "right_hand"});
  const std::string baxter = std::string(MOTIF_SHARED_DIR) + "/robots/baxter/baxter.urdf";
  if (std::filesystem::exists(baxter)) robots.push_back({"baxter", baxter, "left_hand", "right_hand"});
  return robots;
}

Model LoadBenchModel(const RobotSpec& spec) {
  LoadOptions options;
  options.couple_mimic = false;  // KDL's convention: same coordinates on both sides
  return LoadUrdf(spec.urdf, options);
}

// Seeded random configurations within the limits (continuous joints in [−π, π]).
std::vector<Eigen::VectorXd> BenchConfigurations(const Model& model) {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::VectorXd> qs;
  for (int k = 0; k < kNumConfigurations; ++k) {
    Eigen::VectorXd q(model.nq());
    for (int i = 0; i < model.nq(); ++i) {
      const Coordinate& c = model.coordinate(i);
      const bool bounded = std::isfinite(c.lower) && std::isfinite(c.upper);
      const double lo = bounded ? c.lower : -M_PI, hi = bounded ? c.upper : M_PI;
      q[i] = lo + u(rng) * (hi - lo);
    }
    qs.push_back(q);
  }
  return qs;
}

void BM_Kinematics(benchmark::State& state, const RobotSpec& spec) {
  const Model model = LoadBenchModel(spec);
  const int left = model.BodyIndex(spec.left), right = model.BodyIndex(spec.right);
  const std::vector<Eigen::VectorXd> qs = BenchConfigurations(model);
  Data data(model);
  Eigen::MatrixXd J_left(6, model.nq()), J_right(6, model.nq());
  std::size_t k = 0;
  g_allocations = 0;
  g_count_allocations = true;
  for (auto _ : state) {
    const Eigen::VectorXd& q = qs[k++ & (kNumConfigurations - 1)];
    ForwardKinematics(model, data, q);
    BodyJacobian(model, data, left, J_left);
    BodyJacobian(model, data, right, J_right);
    benchmark::DoNotOptimize(data.X_WB.data());
    benchmark::DoNotOptimize(J_left.data());
    benchmark::DoNotOptimize(J_right.data());
    benchmark::ClobberMemory();
  }
  g_count_allocations = false;
  state.counters["allocs_per_iter"] =
      benchmark::Counter(static_cast<double>(g_allocations.load()) / static_cast<double>(state.iterations()));
  state.counters["bodies"] = model.num_bodies();
  state.counters["dof"] = model.nq();
}

#ifdef MOTIF_HAVE_KDL

KDL::Frame ToKdl(const urdf::Pose& pose) {
  double x, y, z, w;
  pose.rotation.getQuaternion(x, y, z, w);
  return KDL::Frame(KDL::Rotation::Quaternion(x, y, z, w),
                    KDL::Vector(pose.position.x, pose.position.y, pose.position.z));
}

// The segment of a URDF link: its parent joint (origin frame, axis in the parent frame)
// followed by the joint origin as the tip frame. Fixed (and unsupported) joints: Joint::None.
KDL::Segment ToSegment(const urdf::Link& link) {
  const urdf::Joint& j = *link.parent_joint;
  const KDL::Frame X_PJ = ToKdl(j.parent_to_joint_origin_transform);
  const KDL::Vector axis = X_PJ.M * KDL::Vector(j.axis.x, j.axis.y, j.axis.z);
  switch (j.type) {
    case urdf::Joint::REVOLUTE:
    case urdf::Joint::CONTINUOUS:
      return KDL::Segment(link.name, KDL::Joint(j.name, X_PJ.p, axis, KDL::Joint::RotAxis), X_PJ);
    case urdf::Joint::PRISMATIC:
      return KDL::Segment(link.name, KDL::Joint(j.name, X_PJ.p, axis, KDL::Joint::TransAxis), X_PJ);
    default:
      return KDL::Segment(link.name, KDL::Joint(j.name, KDL::Joint::None), X_PJ);
  }
}

void AddChildren(KDL::Tree& tree, const urdf::Link& link) {
  for (const auto& child : link.child_links) {
    if (!tree.addSegment(ToSegment(*child), link.name)) std::abort();
    AddChildren(tree, *child);
  }
}

// KDL side of one robot: the tree, the disjoint chains, their solvers and all buffers.
struct KdlRobot {
  struct Piece {
    std::unique_ptr<KDL::Chain> chain;
    std::unique_ptr<KDL::ChainFkSolverPos_recursive> solver;  // holds a reference to *chain
    int base = -1;                 // our body index of the segment the chain hangs from (0: root)
    std::vector<int> q_tree;       // tree joint index of each moving joint of the chain
    std::vector<int> bodies;       // our body index of each chain segment
    KDL::JntArray q;
    std::vector<KDL::Frame> frames;
  };
  KDL::Tree tree;
  std::vector<Piece> pieces;
  std::vector<KDL::Frame> X_WB;    // indexed by our body index
  std::unique_ptr<KDL::TreeJntToJacSolver> jac_solver;
  std::vector<KDL::JntArray> qs;   // the benchmark configurations in tree joint order
};

std::unique_ptr<KdlRobot> BuildKdl(const RobotSpec& spec, const Model& model, const std::vector<Eigen::VectorXd>& qs) {
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDFFile(spec.urdf);
  if (!urdf) return nullptr;
  auto kdl = std::make_unique<KdlRobot>();
  kdl->tree = KDL::Tree(urdf->getRoot()->name);
  AddChildren(kdl->tree, *urdf->getRoot());

  // Tree joint index of every moving joint, by joint name.
  const KDL::SegmentMap& segments = kdl->tree.getSegments();
  std::map<std::string, int> q_nr;
  for (const auto& [name, element] : segments) {
    const KDL::Segment& seg = GetTreeElementSegment(element);
    if (seg.getJoint().getType() != KDL::Joint::None)
      q_nr[seg.getJoint().getName()] = static_cast<int>(GetTreeElementQNr(element));
  }
  for (const Eigen::VectorXd& q : qs) {
    KDL::JntArray qk(kdl->tree.getNrOfJoints());
    for (const auto& [joint, index] : q_nr) qk(index) = q[model.CoordinateIndex(joint)];
    kdl->qs.push_back(qk);
  }

  // Disjoint chains: start at the root; the first child continues a chain, the others start
  // new ones at their parent.
  std::vector<std::pair<std::string, std::string>> starts{{urdf->getRoot()->name, ""}};  // (base, first segment)
  for (std::size_t s = 0; s < starts.size(); ++s) {
    const std::string base = starts[s].first;
    std::string tip = starts[s].second;
    const KDL::TreeElement* element = nullptr;
    if (tip.empty()) {
      // The root: its children start chains.
      for (const auto& child : GetTreeElementChildren(segments.find(base)->second))
        starts.push_back({base, child->first});
      continue;
    }
    element = &segments.find(tip)->second;
    while (!GetTreeElementChildren(*element).empty()) {
      const auto& children = GetTreeElementChildren(*element);
      for (std::size_t c = 1; c < children.size(); ++c) starts.push_back({tip, children[c]->first});
      tip = children[0]->first;
      element = &children[0]->second;
    }
    KdlRobot::Piece piece;
    piece.chain = std::make_unique<KDL::Chain>();
    if (!kdl->tree.getChain(base, tip, *piece.chain)) return nullptr;
    piece.solver = std::make_unique<KDL::ChainFkSolverPos_recursive>(*piece.chain);
    piece.base = model.BodyIndex(base);
    for (const KDL::Segment& seg : piece.chain->segments) {
      piece.bodies.push_back(model.BodyIndex(seg.getName()));
      if (seg.getJoint().getType() != KDL::Joint::None) piece.q_tree.push_back(q_nr.at(seg.getJoint().getName()));
    }
    piece.q.resize(piece.chain->getNrOfJoints());
    piece.frames.resize(piece.chain->getNrOfSegments());
    kdl->pieces.push_back(std::move(piece));
  }
  // Chains are evaluated in creation order: each base is the tip-side segment of an earlier chain.
  kdl->X_WB.assign(model.num_bodies(), KDL::Frame::Identity());
  kdl->jac_solver = std::make_unique<KDL::TreeJntToJacSolver>(kdl->tree);
  return kdl;
}

// FK of every segment, once each.
void KdlForwardKinematics(KdlRobot& kdl, const KDL::JntArray& q) {
  for (KdlRobot::Piece& p : kdl.pieces) {
    for (std::size_t j = 0; j < p.q_tree.size(); ++j) p.q(j) = q(p.q_tree[j]);
    p.solver->JntToCart(p.q, p.frames);
    const KDL::Frame base = kdl.X_WB[p.base];
    for (std::size_t s = 0; s < p.bodies.size(); ++s) kdl.X_WB[p.bodies[s]] = base * p.frames[s];
  }
}

// Largest difference between the KDL results and ours at configuration q; +inf if
// a body was not covered.
double KdlDisagreement(KdlRobot& kdl, const Model& model, const RobotSpec& spec, const Eigen::VectorXd& q,
                       const KDL::JntArray& q_kdl) {
  Data data(model);
  ForwardKinematics(model, data, q);
  KdlForwardKinematics(kdl, q_kdl);
  std::vector<bool> covered(model.num_bodies(), false);
  covered[0] = true;
  for (const auto& p : kdl.pieces)
    for (int b : p.bodies) covered[b] = true;
  double worst = 0.0;
  for (int b = 0; b < model.num_bodies(); ++b) {
    if (!covered[b]) return INFINITY;
    const KDL::Frame& F = kdl.X_WB[b];
    for (int r = 0; r < 3; ++r) {
      worst = std::max(worst, std::abs(F.p(r) - data.X_WB[b].translation()[r]));
      for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(F.M(r, c) - data.X_WB[b].linear()(r, c)));
    }
  }
  for (const std::string& hand : {spec.left, spec.right}) {
    Eigen::MatrixXd J(6, model.nq());
    BodyJacobian(model, data, model.BodyIndex(hand), J);
    KDL::Jacobian Jk(kdl.tree.getNrOfJoints());
    if (kdl.jac_solver->JntToJac(q_kdl, Jk, hand) < 0) return INFINITY;
    for (const auto& [name, element] : kdl.tree.getSegments()) {
      const KDL::Joint& joint = GetTreeElementSegment(element).getJoint();
      if (joint.getType() == KDL::Joint::None) continue;
      const int ours = model.CoordinateIndex(joint.getName());
      for (int r = 0; r < 6; ++r)
        worst = std::max(worst, std::abs(Jk(r, GetTreeElementQNr(element)) - J(r, ours)));
    }
  }
  return worst;
}

void BM_KdlKinematics(benchmark::State& state, const RobotSpec& spec) {
  const Model model = LoadBenchModel(spec);
  const std::vector<Eigen::VectorXd> qs = BenchConfigurations(model);
  const std::unique_ptr<KdlRobot> kdl = BuildKdl(spec, model, qs);
  if (!kdl) {
    state.SkipWithError("could not build the KDL tree");
    return;
  }
  double err = 0.0;
  for (int c = 0; c < kNumConfigurations; ++c) err = std::max(err, KdlDisagreement(*kdl, model, spec, qs[c], kdl->qs[c]));
  state.counters["max_diff_vs_motif"] = err;
  if (!(err < 1e-9)) {
    state.SkipWithError(("KDL and motif disagree by " + std::to_string(err)).c_str());
    return;
  }
  KDL::Jacobian J_left(kdl->tree.getNrOfJoints()), J_right(kdl->tree.getNrOfJoints());
  std::size_t k = 0;
  g_allocations = 0;
  g_count_allocations = true;
  for (auto _ : state) {
    const KDL::JntArray& q = kdl->qs[k++ & (kNumConfigurations - 1)];
    KdlForwardKinematics(*kdl, q);
    kdl->jac_solver->JntToJac(q, J_left, spec.left);
    kdl->jac_solver->JntToJac(q, J_right, spec.right);
    benchmark::DoNotOptimize(kdl->X_WB.data());
    benchmark::DoNotOptimize(J_left.data.data());
    benchmark::DoNotOptimize(J_right.data.data());
    benchmark::ClobberMemory();
  }
  g_count_allocations = false;
  state.counters["allocs_per_iter"] =
      benchmark::Counter(static_cast<double>(g_allocations.load()) / static_cast<double>(state.iterations()));
  state.counters["chains"] = static_cast<double>(kdl->pieces.size());
}

// The per-segment alternative for "FK of all bodies": TreeFkSolverPos_recursive once per segment.
void BM_KdlTreeFkPerSegment(benchmark::State& state, const RobotSpec& spec) {
  const Model model = LoadBenchModel(spec);
  const std::vector<Eigen::VectorXd> qs = BenchConfigurations(model);
  const std::unique_ptr<KdlRobot> kdl = BuildKdl(spec, model, qs);
  if (!kdl) {
    state.SkipWithError("could not build the KDL tree");
    return;
  }
  KDL::TreeFkSolverPos_recursive fk(kdl->tree);
  std::vector<std::pair<std::string, int>> segments;
  for (const auto& [name, element] : kdl->tree.getSegments())
    if (name != kdl->tree.getRootSegment()->first) segments.push_back({name, model.BodyIndex(name)});
  KDL::Jacobian J_left(kdl->tree.getNrOfJoints()), J_right(kdl->tree.getNrOfJoints());
  std::size_t k = 0;
  g_allocations = 0;
  g_count_allocations = true;
  for (auto _ : state) {
    const KDL::JntArray& q = kdl->qs[k++ & (kNumConfigurations - 1)];
    for (const auto& [name, body] : segments) fk.JntToCart(q, kdl->X_WB[body], name);
    kdl->jac_solver->JntToJac(q, J_left, spec.left);
    kdl->jac_solver->JntToJac(q, J_right, spec.right);
    benchmark::DoNotOptimize(kdl->X_WB.data());
    benchmark::DoNotOptimize(J_left.data.data());
    benchmark::DoNotOptimize(J_right.data.data());
    benchmark::ClobberMemory();
  }
  g_count_allocations = false;
  state.counters["allocs_per_iter"] =
      benchmark::Counter(static_cast<double>(g_allocations.load()) / static_cast<double>(state.iterations()));
}

#endif  // MOTIF_HAVE_KDL

const bool kRegistered = [] {
  for (const RobotSpec& spec : BenchRobots()) {
    benchmark::RegisterBenchmark(("Kinematics/" + spec.name).c_str(),
                                 [spec](benchmark::State& state) { BM_Kinematics(state, spec); });
#ifdef MOTIF_HAVE_KDL
    benchmark::RegisterBenchmark(("KdlKinematics/" + spec.name).c_str(),
                                 [spec](benchmark::State& state) { BM_KdlKinematics(state, spec); });
    benchmark::RegisterBenchmark(("KdlTreeFkPerSegment/" + spec.name).c_str(),
                                 [spec](benchmark::State& state) { BM_KdlTreeFkPerSegment(state, spec); });
#endif
  }
  return true;
}();

}  // namespace
}  // namespace motif
