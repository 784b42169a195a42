#include "solver/movement/movement.h"

#include "model/body_schema.h"
#include "model/error.h"
#include "model/kinematics.h"
#include "solver/movement/task_frames.h"
#include "solver/optim/adjoint.h"
#include "solver/secondary_cost.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

namespace motif::movement {
namespace {

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

opt::TaskStatistics Statistics(const learning::Primitive& p) {
  opt::TaskStatistics s;
  s.time = p.time;
  s.mean = p.mean;
  s.covariance = p.covariance;
  s.wrap = p.task.WrappedComponents();
  return s;
}

ControllerOptions MovementControllerOptions(const Eigen::VectorXd& weights) {
  ControllerOptions o;
  o.ik.damping = 1e-4;
  o.ik.null_space_gain = 1.0;
  if (weights.size() > 0 && (weights.array() != 1.0).any()) o.ik.weights = weights;
  return o;
}

struct Reach {
  int hand = 0, object = 0;
  HandReach mode = HandReach::kPose;
};

// The preparatory reach: the grasp frame of every hand onto the grasp frame of the object it
// will hold, all at once: position and orientation, or position and approach axis (the angle
// between the hand's z and the object grasp frame's z, steered to 0). Returns the largest
// residual position error (m).
double PrepareGrasps(const Model& model, const std::vector<Reach>& reaches, double dt, const Eigen::VectorXd& weights,
                     Eigen::VectorXd& q) {
  Data data(model);
  ForwardKinematics(model, data, q);
  std::vector<std::shared_ptr<const Task>> tasks;
  std::vector<std::pair<std::string, Eigen::VectorXd>> targets;
  std::vector<std::pair<int, Vec3>> goals;
  for (const Reach& r : reaches) {
    const int hand = r.hand, object = r.object;
    const Body& ob = model.body(object);
    if (!ob.X_BGrasp)
      throw InputError("object '" + ob.name + "' has no grasp frame, so the start cannot be prepared; give \"q0\"");
    const Iso3 X_WG = data.X_WB[object] * *ob.X_BGrasp;
    const std::string hn = model.body(hand).name;
    tasks.push_back(std::make_shared<PositionTask>(hn + "_position", BodyRef::Of(hand), BodyRef::World(), BodyRef::World()));
    targets.emplace_back(hn + "_position", X_WG.translation());
    if (r.mode == HandReach::kPositionAxis) {
      tasks.push_back(std::make_shared<InclinationTask>(hn + "_axis", BodyRef::Of(hand), BodyRef::Of(object), Vec3::UnitZ(),
                                                        ob.X_BGrasp->linear().col(2)));
      targets.emplace_back(hn + "_axis", Eigen::VectorXd::Zero(1));
    } else {
      tasks.push_back(std::make_shared<EulerTask>(hn + "_orientation", BodyRef::Of(hand), BodyRef::World()));
      targets.emplace_back(hn + "_orientation", EulerTask::FromRotation(X_WG.linear()));
    }
    goals.emplace_back(hand, X_WG.translation());
  }
  Controller c(model, MovementControllerOptions(weights));
  c.AddSecondaryCost(std::make_shared<JointLimitCost>(model));
  c.SetTasks(tasks);
  c.Reset(q);
  c.SetViaPoints({c.MakeViaPoint(kPrepareViaTime, targets)});
  RolloutOptions ro;
  ro.dt = dt;
  ro.steps = static_cast<int>(std::lround(kPrepareDuration / dt));
  ro.record = false;
  const RolloutResult r = Rollout(c, q, ro);
  q = r.q.col(r.steps);
  ForwardKinematics(model, data, q);
  double err = 0.0;
  for (const auto& [hand, goal] : goals) err = std::max(err, (data.X_WB[hand].translation() - goal).norm());
  return err;
}

void CheckSpec(const MovementSpec& s) {
  const std::string n = "movement '" + s.name + "'";
  if (!s.robot) throw InputError(n + ": no robot");
  if (s.viapoints < 1 || s.viapoints > kMaxViaPoints)
    throw InputError(n + ": \"viapoints\": expected an integer in [1, " + std::to_string(kMaxViaPoints) + "], got " +
                     std::to_string(s.viapoints));
  const double duration = s.EffectiveDuration();
  if (!std::isfinite(duration) || duration < kMinDuration || duration > kMaxDuration)
    throw InputError(n + ": \"duration\": expected (0.001, 600] s, got " + Num(duration) +
                     (s.duration > 0 ? " s" : " s (the primitive's duration)"));
  if (!std::isfinite(s.dt) || s.dt < kMinDt || s.dt > kMaxDt)
    throw InputError(n + ": \"dt\": expected [0.0001, 0.1] s, got " + Num(s.dt));
  if (duration / s.dt > kMaxSteps) throw InputError(n + ": duration/dt gives more than 100000 steps");
  if (std::lround(duration / s.dt) < 1)
    throw InputError(n + ": duration " + Num(duration) + " s with dt " + Num(s.dt) + " s gives no rollout step");
  const CostWeights& w = s.weights;
  for (double v : {w.imitation, w.collision, w.joint_limits, w.final_target, w.smoothness})
    if (!std::isfinite(v) || v < 0) throw InputError(n + ": \"weights\": expected numbers >= 0, got " + Num(v));
  if (!std::isfinite(s.margin) || s.margin <= 0) throw InputError(n + ": \"margin\": expected > 0 m, got " + Num(s.margin));
  if (!std::isfinite(s.clearance) || s.clearance < 0)
    throw InputError(n + ": \"clearance\": expected >= 0 m, got " + Num(s.clearance));
  if (!std::isfinite(s.bound_position) || s.bound_position < 0 || !std::isfinite(s.bound_angle) || s.bound_angle < 0)
    throw InputError(n + ": \"bounds\": expected numbers >= 0");
  if (static_cast<int>(s.primitive.task.ComponentNames().size()) != s.primitive.dim())
    throw InputError(n + ": the primitive has " + std::to_string(s.primitive.dim()) + " components, its task space " +
                     std::to_string(s.primitive.task.ComponentNames().size()));
}

}  // namespace

const char* CollisionPolicyName(CollisionPolicy p) {
  switch (p) {
    case CollisionPolicy::kObstacles: return "obstacles";
    case CollisionPolicy::kEnvironment: return "environment";
    case CollisionPolicy::kAll: return "all";
  }
  return "?";
}

CollisionPolicy ParseCollisionPolicy(const std::string& name) {
  for (CollisionPolicy p : {CollisionPolicy::kObstacles, CollisionPolicy::kEnvironment, CollisionPolicy::kAll})
    if (name == CollisionPolicyName(p)) return p;
  throw InputError("collision policy: expected \"obstacles\", \"environment\" or \"all\", got \"" + name + "\"");
}

const char* MovementStatusName(MovementStatus s) {
  switch (s) {
    case MovementStatus::kConverged: return opt::SolveStatusName(opt::SolveStatus::kConverged);
    case MovementStatus::kIterationLimit: return opt::SolveStatusName(opt::SolveStatus::kIterationLimit);
    case MovementStatus::kTimeLimit: return opt::SolveStatusName(opt::SolveStatus::kTimeLimit);
    case MovementStatus::kFailed: return opt::SolveStatusName(opt::SolveStatus::kFailed);
    case MovementStatus::kInvalidInput: return opt::SolveStatusName(opt::SolveStatus::kInvalidInput);
    case MovementStatus::kStalled: return opt::SolveStatusName(opt::SolveStatus::kStalled);
    case MovementStatus::kClearance: return "clearance not held";
    case MovementStatus::kJointLimit: return "joint limit crossed";
  }
  return "?";
}

namespace {

MovementStatus FromSolver(opt::SolveStatus s) {
  switch (s) {
    case opt::SolveStatus::kConverged: return MovementStatus::kConverged;
    case opt::SolveStatus::kIterationLimit: return MovementStatus::kIterationLimit;
    case opt::SolveStatus::kTimeLimit: return MovementStatus::kTimeLimit;
    case opt::SolveStatus::kFailed: return MovementStatus::kFailed;
    case opt::SolveStatus::kInvalidInput: return MovementStatus::kInvalidInput;
    case opt::SolveStatus::kStalled: return MovementStatus::kStalled;
  }
  return MovementStatus::kFailed;
}

// Joints within 1e-3 of a limit at q (for messages).
std::string JointsAtLimits(const Model& model, const Eigen::VectorXd& q) {
  std::string out;
  for (int i = 0; i < model.nq(); ++i) {
    const Coordinate& c = model.coordinate(i);
    if (c.type == JointType::kContinuous) continue;
    if (q[i] - c.lower < 1e-3 || c.upper - q[i] < 1e-3) out += (out.empty() ? "" : ", ") + c.name;
  }
  return out;
}

}  // namespace

Movement::~Movement() = default;

Movement::Movement(MovementSpec spec) : spec_(std::move(spec)) {
  CheckSpec(spec_);
  const MovementSpec& r = spec_;
  const Robot& robot = *r.robot;
  const std::string src = "movement '" + r.name + "'";
  model_ = std::make_unique<Model>(robot.model);
  Model& model = *model_;
  AddScene(model, r.scene);

  // Linked objects from the attention list (saliency), as in the paper: the skill applies to
  // whatever objects are most salient now, not to the names it was demonstrated with.
  links_ = std::make_shared<LinkedObjects>(2, 0.1, 0.05);
  links_->Update(model);
  l1_ = links_->body(0);
  l2_ = links_->body(1);
  if (l1_ == 0) throw InputError(src + ": no scene object is salient enough to be L1");
  if (!r.primitive.task.l2.empty() && l2_ == 0)
    throw InputError(src + ": the primitive relates L1 to L2, but only one scene object is salient");
  const std::string hand_name = r.hand.empty() ? (robot.description.hands.empty() ? std::string() :
                                                   robot.description.hands.front().name) : r.hand;
  if (hand_name.empty())
    throw InputError(src + ": \"hand\": robot '" + robot.description.name + "' describes no hands; name the grasp body");
  hand_ = robot.HandBody(hand_name);

  // Body schema at the start: L1 in the hand, plus what the spec attaches.
  std::vector<std::pair<int, int>> attach;  // (body, parent)
  attach.emplace_back(l1_, hand_);
  for (const auto& [body, parent] : r.attach) {
    const int b = model.BodyIndex(body, "body to attach");
    const int p = robot.description.FindHand(parent) ? robot.HandBody(parent) : model.BodyIndex(parent, "parent to attach to");
    if (b == l1_) attach.front().second = p;
    else attach.emplace_back(b, p);
  }

  // IK metric: the description's weights, locked joints (description and spec) held still.
  Eigen::VectorXd weights = robot.joint_weights;
  for (int i : robot.locked) weights[i] = kLockedWeight;
  for (const std::string& j : r.lock) weights[robot.Joint(j, src + ": \"lock\"")] = kLockedWeight;

  // Start state: rest posture, the scene's q0 over it; then q0 as given or the preparatory
  // reach of every carrying hand to its object's grasp frame.
  Scene start_scene;
  start_scene.source = r.scene.source;
  start_scene.q0 = r.scene.q0;
  for (const auto& [j, v] : robot.description.rest_posture) start_scene.q0.emplace(j, v);
  Eigen::VectorXd q = SceneStartConfiguration(model, start_scene);
  if (r.q0) {
    for (const auto& [name, value] : *r.q0) {
      const int i = model.FindCoordinate(name);
      if (i < 0) throw InputError(src + ": \"q0\": unknown joint '" + name + "'");
      const Coordinate& c = model.coordinate(i);
      if (!std::isfinite(value) || value < c.lower || value > c.upper)
        throw InputError(src + ": \"q0\": joint '" + name + "' = " + Num(value) + " is outside its limits [" +
                         Num(c.lower) + ", " + Num(c.upper) + "]");
      q[i] = value;
    }
    // The hands must hold what they carry: each carrying hand's grasp frame at its object's.
    Data data(model);
    ForwardKinematics(model, data, q);
    for (const auto& [b, p] : attach) {
      if (!model.body(b).is_object || model.body(p).is_object || !model.body(b).X_BGrasp) continue;
      const double dist = (data.X_WB[p].translation() - (data.X_WB[b] * *model.body(b).X_BGrasp).translation()).norm();
      if (dist > kGraspTolerance)
        throw InputError(src + ": \"q0\": the grasp frame '" + model.body(p).name + "' is " + Num(dist) +
                         " m from the grasp frame of '" + model.body(b).name + "' (limit " + Num(kGraspTolerance) +
                         " m): the object is not in the hand; give a q0 that holds it, or none for the preparatory reach");
    }
  } else {
    std::vector<Reach> reaches;
    for (const auto& [b, p] : attach)
      if (model.body(b).is_object && !model.body(p).is_object) {
        Reach reach{p, b, HandReach::kPose};
        for (const HandDescription& h : robot.description.hands)
          if (h.grasp_frame == model.body(p).name) reach.mode = h.reach;
        reaches.push_back(reach);
      }
    prepare_error_ = PrepareGrasps(model, reaches, r.dt, weights, q);
    if (prepare_error_ > kPrepareTolerance) {
      const std::string limits = JointsAtLimits(model, q);
      throw InputError(src + ": the whole-body preparatory reach to the grasp frames ends " + Num(prepare_error_ * 1000) +
                       " mm away (limit " + Num(kPrepareTolerance * 1000) + " mm)" +
                       (limits.empty() ? std::string("; no joint is at a limit, so the object is out of reach or the reach ran out of time")
                                       : "; joints at their limits: " + limits) +
                       "; give \"q0\"");
    }
  }
  q_start_ = q;
  attach_ = attach;
  {
    Data data(model);
    ForwardKinematics(model, data, q);
    for (const auto& [b, p] : attach) {
      Attach(model, data, b, p);
      ForwardKinematics(model, data, q);
    }
    // The heading of L2's task frame, from the situation at the start (task_frames.h).
    if (l2_ != 0 && !r.primitive.task.l2.empty())
      heading_ = learning::TaskFrameHeading(r.primitive.task.l2_symmetry, data.X_WB[l2_], data.X_WB[l1_].translation());
  }

  // Controller: imitated tasks, the carried object kept upright unless the skill turns it,
  // gaze on L1; joint limits in the null space.
  const learning::Primitive& prim = r.primitive;
  const std::vector<std::shared_ptr<const Task>> imitated = ImitatedTasks(prim.task, heading_);
  std::vector<std::shared_ptr<const Task>> tasks = imitated;
  if (!prim.task.polar)
    tasks.push_back(std::make_shared<EulerTask>("L1_upright", BodyRef::Linked(0), BodyRef::World(), "ab"));
  // A hand carrying L2 (coordinated bimanual): L2 upright and lifted off what it stood on.
  int l2_carrier = 0;
  for (const auto& [b, p] : attach)
    if (b == l2_ && l2_ != 0 && !model.body(p).is_object) l2_carrier = p;
  double l2_height = 0.0;
  if (l2_carrier != 0) {
    Data data(model);
    ForwardKinematics(model, data, q);
    l2_height = data.X_WB[l2_].translation().z() + kCarriedLift;
    tasks.push_back(std::make_shared<PositionTask>("l2_height", BodyRef::Linked(1), BodyRef::World(), BodyRef::World(), "z"));
    tasks.push_back(std::make_shared<EulerTask>("L2_upright", BodyRef::Linked(1), BodyRef::World(), "ab"));
  }
  if (!robot.description.head_camera.empty())
    tasks.push_back(std::make_shared<GazeTask>(
        "gaze_L1", BodyRef::Of(model.BodyIndex(robot.description.head_camera, "head camera")), BodyRef::Linked(0)));
  auto controller = std::make_shared<Controller>(model, MovementControllerOptions(weights));
  controller->SetLinkedObjects(links_.get());
  controller->AddSecondaryCost(std::make_shared<JointLimitCost>(model));
  controller->SetTasks(tasks);
  controller->Reset(q);

  const int d = prim.dim();
  const int K = r.viapoints;
  const double duration = r.EffectiveDuration();
  const std::vector<bool> angle = prim.task.AngleComponents();
  const opt::TaskStatistics stats = Statistics(prim);
  Eigen::MatrixXd initial(d, K), lower(d, K), upper(d, K);
  std::vector<ViaPoint> vias;
  Eigen::VectorXd mu(d);
  Eigen::MatrixXd sigma(d, d);
  for (int k = 0; k < K; ++k) {
    const double sk = static_cast<double>(k + 1) / K;
    stats.At(sk, mu, sigma);
    initial.col(k) = mu;
    for (int i = 0; i < d; ++i) {
      const double half = std::max(3.0 * std::sqrt(sigma(i, i)), angle[i] ? r.bound_angle : r.bound_position);
      lower(i, k) = mu[i] - half;
      upper(i, k) = mu[i] + half;
    }
    std::vector<std::pair<std::string, Eigen::VectorXd>> targets;
    int row = 0;
    for (const auto& t : imitated) {
      targets.emplace_back(t->name(), mu.segment(row, t->dim()));
      row += t->dim();
    }
    if (l2_carrier != 0) targets.emplace_back("l2_height", Eigen::VectorXd::Constant(1, l2_height));
    vias.push_back(controller->MakeViaPoint(sk * duration, targets));
  }
  controller->SetViaPoints(vias);
  std::vector<int> rows;
  for (int i = 0; i < d; ++i) rows.push_back(i);  // imitated tasks come first in the stack
  for (const auto& t : imitated) components_.insert(components_.end(), t->components().begin(), t->components().end());

  // Collision pairs for the cost and the clearance.
  CollisionOptions copt;
  copt.exclude = robot.description.ignored_pairs;
  collision_ = std::make_shared<CollisionModel>(model, copt);
  // kObstacles: what the movement must keep away from: objects of role "obstacle" and the
  // other objects on the table (not L1, L2, what is carried, or the table itself).
  std::set<std::string> obstacles;
  for (const SceneObject& o : r.scene.objects) {
    const int b = model.FindBody(o.name);
    const bool linked = b == l1_ || b == l2_;
    bool carried = false;
    for (const auto& [body, parent] : attach) carried |= body == b;
    if (o.role == SceneRole::kObstacle || (o.role == SceneRole::kObject && !linked && !carried)) obstacles.insert(o.name);
  }
  for (int i = 0; i < collision_->num_pairs(); ++i) {
    const CollisionPair& p = collision_->pairs()[i];
    const bool obstacle = obstacles.count(model.body(p.body_a).name) || obstacles.count(model.body(p.body_b).name);
    if (r.collision == CollisionPolicy::kAll || (r.collision == CollisionPolicy::kEnvironment && p.kind == PairKind::kEnvironment) ||
        (r.collision == CollisionPolicy::kObstacles && obstacle))
      clearance_pairs_.push_back(i);
  }

  // The re-check also covers every carried object against every scene object (and the other
  // carried ones): L2, the table, distractors.
  for (const auto& [b, p] : attach)
    if (model.body(b).is_object && std::find(carried_.begin(), carried_.end(), b) == carried_.end()) carried_.push_back(b);
  for (int c : carried_)
    for (int e = 1; e < model.num_bodies(); ++e) {
      if (e == c || !model.body(e).is_object) continue;
      const int pair = collision_->FindPair(c, e);
      if (pair >= 0 && std::find(carried_pairs_.begin(), carried_pairs_.end(), pair) == carried_pairs_.end())
        carried_pairs_.push_back(pair);
    }

  // And every carried object against the other carrying hands (L1 against the hand holding L2):
  // the bodies below the last moving joint above each other carrier's grasp frame.
  for (const auto& [c, carrier] : attach) {
    if (!model.body(c).is_object || model.body(carrier).is_object) continue;
    for (const auto& [other_object, other] : attach) {
      if (other == carrier || model.body(other).is_object || !model.body(other_object).is_object) continue;
      int hand_root = other;
      while (hand_root > 0 && !model.body(hand_root).joint.moving()) hand_root = model.body(hand_root).parent;
      for (int e = 1; e < model.num_bodies(); ++e) {
        if (model.body(e).is_object || !model.IsAncestor(hand_root, e)) continue;
        const int pair = collision_->FindPair(c, e);
        if (pair >= 0 && std::find(carried_pairs_.begin(), carried_pairs_.end(), pair) == carried_pairs_.end())
          carried_pairs_.push_back(pair);
      }
    }
  }

  // Cost terms.
  opt::MovementSetup setup;
  setup.name = r.name;
  setup.controller = controller;
  setup.links = links_.get();
  setup.q_start = q;
  setup.rollout.dt = r.dt;
  setup.rollout.steps = static_cast<int>(std::lround(duration / r.dt));
  setup.rollout.record = r.gradient == opt::GradientMode::kAdjoint;
  setup.rows = rows;
  setup.initial = initial;
  setup.lower = lower;
  setup.upper = upper;
  setup.gradient = r.gradient;
  setup.adjoint = opt::RolloutAdjointFunction(links_.get());
  if (setup.gradient == opt::GradientMode::kAdjoint && !setup.adjoint)
    throw InputError(src + ": the adjoint gradient is not available in this build; ask for "
                     "\"solver\": {\"gradient\": \"finite-difference\"}");
  imitation_ = std::make_shared<opt::ImitationTerm>(opt::TaskStack(ImitatedTasks(prim.task, heading_)), stats);
  setup.state_terms.push_back({r.weights.imitation, imitation_});
  setup.state_terms.push_back(
      {r.weights.collision, std::make_shared<opt::CollisionTerm>(collision_, clearance_pairs_, r.margin)});
  setup.state_terms.push_back({r.weights.joint_limits, std::make_shared<opt::JointLimitTerm>(model, 0.1)});
  {
    Eigen::VectorXd target = prim.mean.row(prim.steps() - 1).transpose();
    Eigen::VectorXd tol(d);
    const Eigen::MatrixXd& S = prim.covariance.back();
    for (int i = 0; i < d; ++i) tol[i] = std::max(std::sqrt(S(i, i)), angle[i] ? 0.02 : 0.002);
    setup.state_terms.push_back({r.weights.final_target,
                                 std::make_shared<opt::FinalTargetTerm>(opt::TaskStack(ImitatedTasks(prim.task, heading_)), target, tol,
                                                                        prim.task.WrappedComponents())});
  }
  setup.trajectory_terms.push_back(
      {r.weights.smoothness, std::make_shared<opt::SmoothnessTerm>(Eigen::VectorXd::Ones(model.nq()))});
  problem_ = std::make_unique<opt::MovementProblem>(std::move(setup));
}

// Distances d (pairs × states) of `pairs` along Q, and what each must keep: the clearance, or
// −kContactTolerance in the contacts the task intends (movement.h, 8.).
void Movement::PairDistances(const std::vector<int>& pairs, const Eigen::MatrixXd& Q, Eigen::MatrixXd& d,
                             Eigen::MatrixXd& required) const {
  const int n = static_cast<int>(Q.cols());
  const double c = spec_.clearance;
  d.resize(pairs.size(), n);
  required.setConstant(pairs.size(), n, c);
  if (pairs.empty()) return;
  Data data(*model_);
  CollisionData cdata(*collision_);
  for (int t = 0; t < n; ++t) {
    ForwardKinematics(*model_, data, Q.col(t));
    ComputeDistances(*collision_, data, cdata, pairs);
    for (std::size_t k = 0; k < pairs.size(); ++k) d(k, t) = cdata.pair_results[pairs[k]].distance;
  }
  auto carried = [&](int b) { return std::find(carried_.begin(), carried_.end(), b) != carried_.end(); };
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const CollisionPair& pair = collision_->pairs()[pairs[k]];
    if (!carried(pair.body_a) && !carried(pair.body_b)) continue;
    // Intended contacts are with objects only, never with a robot body (the other hand).
    if (!model_->body(pair.body_a).is_object || !model_->body(pair.body_b).is_object) continue;
    // What a carried object stands on at the start, until it is first clear of it; what L1 is
    // put down on at the end, from the last time it is clear of it.
    for (int t = 0; t < n && d(k, t) < c; ++t) required(k, t) = -kContactTolerance;
    // (Where L1 is put down: on L2 when stacking, on the table beside L2 when placing.)
    const bool l1 = pair.body_a == l1_ || pair.body_b == l1_;
    if (l1)
      for (int t = n - 1; t >= 0 && d(k, t) < c; --t) required(k, t) = -kContactTolerance;
  }
}

std::vector<double> Movement::ClearanceTrajectory(const Eigen::MatrixXd& Q) const {
  std::vector<double> out(Q.cols(), std::numeric_limits<double>::infinity());
  Eigen::MatrixXd d, required;
  PairDistances(clearance_pairs_, Q, d, required);
  for (int k = 0; k < d.rows(); ++k)
    for (int t = 0; t < d.cols(); ++t)
      if (required(k, t) == spec_.clearance) out[t] = std::min(out[t], d(k, t));
  return out;
}

double Movement::MinimumClearance(const Eigen::MatrixXd& Q) const {
  double m = std::numeric_limits<double>::infinity();
  for (double d : ClearanceTrajectory(Q)) m = std::min(m, d);
  return m;
}

ClearanceFinding Movement::CheckClearance(const Eigen::MatrixXd& Q) const {
  ClearanceFinding worst;
  worst.distance = std::numeric_limits<double>::infinity();
  worst.required = spec_.clearance;
  std::vector<int> pairs = clearance_pairs_;
  for (int p : carried_pairs_)
    if (std::find(pairs.begin(), pairs.end(), p) == pairs.end()) pairs.push_back(p);
  worst.pairs = static_cast<int>(pairs.size());
  if (pairs.empty() || Q.cols() == 0) return worst;
  worst.checked = true;
  Eigen::MatrixXd d, required;
  PairDistances(pairs, Q, d, required);
  double slack = std::numeric_limits<double>::infinity();
  for (int k = 0; k < d.rows(); ++k)
    for (int t = 0; t < d.cols(); ++t) {
      if (d(k, t) - required(k, t) >= slack) continue;
      slack = d(k, t) - required(k, t);
      const CollisionPair& pair = collision_->pairs()[pairs[k]];
      worst.body_a = model_->body(pair.body_a).name;
      worst.body_b = model_->body(pair.body_b).name;
      worst.distance = d(k, t);
      worst.required = required(k, t);
      worst.contact = required(k, t) != spec_.clearance;
      worst.time = t * spec_.dt;
    }
  return worst;
}

std::vector<GroupMargin> Movement::JointLimitMargins(const Eigen::MatrixXd& Q) const {
  const Robot& robot = *spec_.robot;
  std::vector<GroupMargin> out(robot.group_names.size());
  for (std::size_t g = 0; g < out.size(); ++g) {
    out[g].group = robot.group_names[g];
    out[g].margin = std::numeric_limits<double>::infinity();
  }
  for (int i = 0; i < robot.model.nq(); ++i) {
    const Coordinate& c = robot.model.coordinate(i);
    if (c.type == JointType::kContinuous) continue;
    GroupMargin& g = out[robot.group_of[i]];
    for (int t = 0; t < Q.cols(); ++t) {
      const double m = std::min(Q(i, t) - c.lower, c.upper - Q(i, t));
      if (m < g.margin) {
        g.margin = m;
        g.joint = c.name;
        g.time = t * spec_.dt;
      }
    }
  }
  return out;
}

MovementResult Movement::Solve() {
  opt::MovementProblem& p = *problem_;
  MovementResult out;
  out.name = spec_.name;
  out.seed = spec_.seed;
  out.gradient = p.setup().gradient;
  out.clearance = spec_.clearance;
  out.margin = spec_.margin;
  out.prepare_error = prepare_error_;
  out.components = components_;
  {
    const learning::TaskSpace& ts = spec_.primitive.task;
    out.task_frame = ts.l2.empty() ? std::string("world")
                                   : "L2 (" + std::string(learning::SymmetryName(ts.l2_symmetry)) +
                                         (ts.l2_symmetry == learning::Symmetry::kNone ? "" : ", heading " + Num(heading_) + " rad") + ")";
  }
  out.has_clearance_pairs = !clearance_pairs_.empty();

  const Eigen::VectorXd theta0 = p.initial();
  const opt::MovementEvaluation initial = p.EvaluateDetailed(theta0);
  const opt::SolveResult sr = opt::Solve(p, theta0, spec_.solver);
  const Eigen::VectorXd theta = sr.x.size() == theta0.size() && sr.x.allFinite() ? sr.x : theta0;
  const opt::MovementEvaluation final = p.EvaluateDetailed(theta);
  const RolloutResult& ro = final.rollout;

  out.solver_status = sr.status;
  out.status = FromSolver(sr.status);
  out.message = sr.message;
  out.solver = sr.solver;
  out.total = final.total;
  out.initial_total = initial.total;
  out.cost = final.terms;
  out.initial_cost = initial.terms;
  out.viapoints = p.Unflatten(theta);
  const double duration = spec_.EffectiveDuration();
  for (int k = 0; k < p.num_via_points(); ++k) out.via_times.push_back(duration * (k + 1) / p.num_via_points());
  for (int i = 0; i < model_->nq(); ++i) out.joints.push_back(model_->coordinate(i).name);
  const int d = p.via_point_dim();
  out.time = ro.time;
  out.q = ro.q;
  out.x = ro.x.topRows(d);
  out.initial_x = initial.rollout.x.topRows(d);
  out.mean.resize(d, ro.steps + 1);
  out.stddev.resize(d, ro.steps + 1);
  {
    Eigen::VectorXd mu(d);
    Eigen::MatrixXd sigma(d, d);
    for (int t = 0; t <= ro.steps; ++t) {
      imitation_->statistics().At(ro.steps ? static_cast<double>(t) / ro.steps : 1.0, mu, sigma);
      out.mean.col(t) = mu;
      out.stddev.col(t) = sigma.diagonal().cwiseSqrt();
    }
  }
  out.clearance_initial = ClearanceTrajectory(initial.rollout.q);
  out.clearance_optimised = ClearanceTrajectory(ro.q);
  out.initial_min_clearance = std::numeric_limits<double>::infinity();
  for (double v : out.clearance_initial) out.initial_min_clearance = std::min(out.initial_min_clearance, v);
  out.min_clearance = std::numeric_limits<double>::infinity();
  for (double v : out.clearance_optimised) out.min_clearance = std::min(out.min_clearance, v);
  out.joint_limit_margin = opt::JointLimitMargin(*model_, ro.q);
  out.joint_limit_margins = JointLimitMargins(ro.q);
  out.worst = CheckClearance(ro.q);
  // Usable: converged only if the re-check holds; say what failed either way.
  std::string failed;
  if (out.worst.checked && out.worst.distance < out.worst.required) {
    failed = std::string(out.worst.contact ? "intended contact " : "clearance ") + out.worst.body_a + "–" +
             out.worst.body_b + " at t = " + Num(out.worst.time) + " s: " + Num(out.worst.distance) + " m, required " +
             Num(out.worst.required) + " m";
    if (out.status == MovementStatus::kConverged) out.status = MovementStatus::kClearance;
  }
  for (const GroupMargin& g : out.joint_limit_margins)
    if (g.margin < 0) {
      failed += (failed.empty() ? "" : "; ") + ("joint '" + g.joint + "' (" + g.group + ") " + Num(-g.margin) +
                                                " beyond its limit at t = " + Num(g.time) + " s");
      if (out.status == MovementStatus::kConverged) out.status = MovementStatus::kJointLimit;
    }
  if (!failed.empty()) out.message = failed + " (solver: " + sr.message + ")";
  out.iterations = sr.iterations;
  out.evaluations = sr.evaluations;
  out.gradient_evaluations = sr.gradient_evaluations;
  out.wall_time_s = sr.wall_time_s;
  out.history = sr.history;
  out.steps = ro.steps;
  out.dt = ro.dt;
  out.scaled_steps = ro.scaled_steps;
  out.saturated_steps = ro.saturated_steps;
  out.clamped_steps = ro.clamped_steps;
  return out;
}

}  // namespace motif::movement
