#include "service/execute.h"

#include "model/body_schema.h"
#include "model/error.h"
#include "model/kinematics.h"
#include "solver/collision_cost.h"
#include "solver/controller.h"
#include "solver/optim/costs.h"
#include "solver/secondary_cost.h"

#include <chrono>
#include <ctime>
#include <cmath>
#include <limits>
#include <map>
#include <set>

namespace motif {
namespace {

using nlohmann::json;

constexpr double kRadToDeg = 180.0 / M_PI;

// CPU time of the calling thread (s): the real-time factor without the other processes' load.
double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

json Finite(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json PoseJson(const Iso3& X) {
  const Eigen::Quaterniond q(X.linear());
  const Vec3 p = X.translation();
  return json{{"xyz", {p.x(), p.y(), p.z()}}, {"quat", {q.w(), q.x(), q.y(), q.z()}}};
}

std::vector<double> PoseArray(const Iso3& X) {
  const Eigen::Quaterniond q(X.linear());
  const Vec3 p = X.translation();
  return {p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z()};
}

double Angle(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

ControllerOptions ExecutionControllerOptions() {
  ControllerOptions o;  // as the movement layer's controller (service/movement_request.cc)
  o.ik.damping = 1e-4;
  o.ik.null_space_gain = 1.0;
  return o;
}

// The hand proper of a carrier frame: its nearest ancestor (itself included) hanging by a
// moving joint, e.g. left_grasp → left_hand (the wrist roll link).
int HandLink(const Model& model, int carrier) {
  int a = carrier;
  while (a > 0 && !model.body(a).joint.moving()) a = model.body(a).parent;
  return a > 0 ? a : carrier;
}

// Bodies in the subtree of `root` that are robot bodies.
std::vector<int> RobotSubtree(const Model& model, int root) {
  std::vector<int> out;
  for (int b = 1; b < model.num_bodies(); ++b)
    if (!model.body(b).is_object && model.IsAncestor(root, b)) out.push_back(b);
  return out;
}

// True if the body hangs (through objects) from a robot body in the model.
bool CarriedInModel(const Model& model, int b) {
  int p = model.body(b).parent;
  while (p > 0 && model.body(p).is_object) p = model.body(p).parent;
  return p > 0;
}

// The grippers are held open by the execution, not moved by the controller: their joint-limit
// cost would otherwise push against the held value at every step.
std::shared_ptr<JointLimitCost> LimitCostWithout(const Model& model, const std::vector<int>& excluded) {
  auto cost = std::make_shared<JointLimitCost>(model);
  for (int i : excluded) cost->Exclude(i);
  return cost;
}

struct Phase {
  std::string name;
  double start = 0.0, end = 0.0;
};

// Everything one execution needs, stepping the controller and the world together.
class Runner {
 public:
  Runner(MovementSession& s, const ExecuteOptions& o, json* record)
      : s_(s), model_(*s.model), o_(o), record_(record), data_(model_) {}

  json Run(const Eigen::MatrixXd& vias);

 private:
  void RestoreSceneSchema();
  void UpdateObjectsFromWorld();
  void ControlStep(Controller& c, const std::string& phase);
  void RunPhase(Controller& c, const std::string& name, double duration);
  void Hold(const std::string& name, double duration);
  void Observe(const std::string& phase, const Eigen::VectorXd& q_cmd);
  double Clearance();
  double Placement(Eigen::VectorXd* x);
  void ApplyPerturbations();

  MovementSession& s_;
  Model& model_;
  const ExecuteOptions& o_;
  json* record_;
  Data data_;
  std::unique_ptr<sim::World> world_;
  int substeps_ = 10;
  int l1_ = 0, l2_ = 0;
  std::vector<std::pair<int, int>> attach_;  // (object, carrier) at the start of the movement
  std::vector<std::pair<int, int>> grasps_;  // (object, robot carrier): physical grasps
  std::set<int> obstacles_;                  // clearance bodies (objects)
  std::vector<int> grippers_;                // coordinates held by the execution (none: as planned)
  std::vector<bool> tracked_;                // coordinates in the tracking error
  std::vector<Phase> phases_;
  std::map<int, Iso3> reference_pose_;       // object → pose it should keep (knocked-over check)
  std::vector<bool> perturbed_;
  Eigen::VectorXd q_meas_, qdot_meas_, q_cmd_;
  long controller_steps_ = 0, clamped_steps_ = 0;  // closed-loop steps, those with a clamped joint
  double max_violation_ = 0.0;                     // largest measured overshoot of a limit
  bool have_cmd_ = false;
  double max_tracking_ = 0.0;
  double min_clearance_ = std::numeric_limits<double>::infinity();
  double min_margin_ = std::numeric_limits<double>::infinity();
  json frames_ = json::array();
  json events_ = json::array();
};

void Runner::RestoreSceneSchema() {
  // The session's model has the body schema of the movement's start (L1 in the hand); the
  // execution starts from the scene as it is.
  for (const SceneObject& o : s_.request.scene.objects) {
    const int b = model_.BodyIndex(o.name);
    const int p = model_.BodyIndex(o.parent);
    if (model_.body(b).parent != p) model_.Reparent(b, p, o.X_PO);
  }
}

void Runner::UpdateObjectsFromWorld() {
  // Objects not held by the robot take their pose from physics (parents first).
  for (int b : model_.order()) {
    if (!model_.body(b).is_object || CarriedInModel(model_, b)) continue;
    const int p = model_.body(b).parent;
    const Iso3 X_WP = p == 0 ? Iso3::Identity() : world_->BodyPose(p);
    model_.mutable_body(b).joint.X_PJ = X_WP.inverse() * world_->BodyPose(b);
  }
}

double Runner::Clearance() {
  if (obstacles_.empty()) return std::numeric_limits<double>::infinity();
  double d = std::numeric_limits<double>::infinity();
  for (int b = 1; b < model_.num_bodies(); ++b) {
    const bool robot = !model_.body(b).is_object;
    const bool carried = !robot && world_->IsGrasped(b);
    if (!robot && !carried) continue;
    for (int ob : obstacles_)
      if (ob != b) d = std::min(d, world_->Distance(b, ob));
  }
  return d;
}

double Runner::Placement(Eigen::VectorXd* x_out) {
  // L1 in L2 with the imitated position task at the measured state.
  const Controller& c = *s_.problem->setup().controller;
  ForwardKinematics(model_, data_, q_meas_);
  Eigen::VectorXd x(3);
  c.tasks()[0]->Value(model_, data_, s_.links.get(), x);
  const learning::Primitive& p = s_.request.primitive;
  const Eigen::Vector3d goal = p.mean.row(p.steps() - 1).head(3).transpose();
  if (x_out) *x_out = x;
  return (x - goal).norm();
}

void Runner::Observe(const std::string& phase, const Eigen::VectorXd& q_cmd) {
  const double clearance = Clearance();
  min_clearance_ = std::min(min_clearance_, clearance);
  for (int i = 0; i < model_.nq(); ++i) {
    const Coordinate& c = model_.coordinate(i);
    if (c.type == JointType::kContinuous || !tracked_[i]) continue;  // grippers are held open on purpose
    min_margin_ = std::min(min_margin_, std::min(q_meas_[i] - c.lower, c.upper - q_meas_[i]));
  }
  if (!record_) return;
  json objects = json::array();
  for (int b : world_->objects()) objects.push_back(PoseArray(world_->BodyPose(b)));
  frames_.push_back({{"t", world_->time()},
                     {"phase", phase},
                     {"q", std::vector<double>(q_meas_.data(), q_meas_.data() + q_meas_.size())},
                     {"q_cmd", std::vector<double>(q_cmd.data(), q_cmd.data() + q_cmd.size())},
                     {"objects", objects},
                     {"clearance", Finite(clearance)},
                     {"placement", Finite(Placement(nullptr))}});
}

void Runner::ApplyPerturbations() {
  for (size_t k = 0; k < o_.perturbations.size(); ++k) {
    const Perturbation& p = o_.perturbations[k];
    if (perturbed_[k] || world_->time() + 1e-9 < p.time) continue;
    perturbed_[k] = true;
    const int b = model_.BodyIndex(p.object, "object to move");
    Iso3 X = world_->BodyPose(b);
    X.translation() += p.offset;
    world_->MoveObject(b, X);
    reference_pose_[b] = X;
    // Children of a moved object (a tray's cups) come along.
    for (int c : world_->objects())
      if (c != b && model_.IsAncestor(b, c) && !CarriedInModel(model_, c)) {
        Iso3 Xc = world_->BodyPose(c);
        Xc.translation() += p.offset;
        world_->MoveObject(c, Xc);
        reference_pose_[c] = Xc;
      }
  }
}

void Runner::ControlStep(Controller& c, const std::string& phase) {
  ApplyPerturbations();
  q_meas_ = world_->JointPositions();
  qdot_meas_ = world_->JointVelocities();
  if (have_cmd_)
    for (int i = 0; i < model_.nq(); ++i)
      if (tracked_[i]) max_tracking_ = std::max(max_tracking_, std::abs(q_cmd_[i] - q_meas_[i]));
  UpdateObjectsFromWorld();
  // The controller steps from the measured joint state (it clamps a joint that overshot a
  // limit slightly and reports it).
  const StepReport& report = c.Step(q_meas_, qdot_meas_, o_.control_dt);
  ++controller_steps_;
  if (report.clamped_joints > 0) ++clamped_steps_;
  max_violation_ = std::max(max_violation_, report.max_violation);
  q_cmd_ = c.q();
  Eigen::VectorXd qdot = c.qdot();
  for (int g : grippers_) {
    q_cmd_[g] = model_.coordinate(g).upper;
    qdot[g] = 0.0;
  }
  have_cmd_ = true;
  world_->SetTargets(q_cmd_, qdot);
  world_->Step(substeps_);
  q_meas_ = world_->JointPositions();
  Observe(phase, q_cmd_);
}

void Runner::RunPhase(Controller& c, const std::string& name, double duration) {
  Phase ph{name, world_->time(), 0.0};
  const int steps = static_cast<int>(std::lround(duration / o_.control_dt));
  for (int k = 0; k < steps; ++k) ControlStep(c, name);
  ph.end = world_->time();
  phases_.push_back(ph);
}

void Runner::Hold(const std::string& name, double duration) {
  Phase ph{name, world_->time(), 0.0};
  const int steps = static_cast<int>(std::lround(duration / o_.control_dt));
  for (int k = 0; k < steps; ++k) {
    ApplyPerturbations();
    world_->SetTargets(q_cmd_);
    world_->Step(substeps_);
    q_meas_ = world_->JointPositions();
    UpdateObjectsFromWorld();
    Observe(name, q_cmd_);
  }
  ph.end = world_->time();
  phases_.push_back(ph);
}

json Runner::Run(const Eigen::MatrixXd& vias) {
  const MovementRequest& r = s_.request;
  const auto wall_start = std::chrono::steady_clock::now();
  const double cpu_start = ThreadCpuSeconds();
  substeps_ = static_cast<int>(std::lround(o_.control_dt / o_.world.time_step));
  if (substeps_ < 1 || std::abs(substeps_ * o_.world.time_step - o_.control_dt) > 1e-12 || o_.control_dt > 0.01 + 1e-12)
    throw InputError("execute: control_dt must be a multiple of the physics step and at most 0.01 s (100 Hz), got " +
                     std::to_string(o_.control_dt));
  opt::MovementProblem& problem = *s_.problem;
  if (vias.rows() != problem.via_point_dim() || vias.cols() != problem.num_via_points() || !vias.allFinite())
    throw InputError("execute: expected finite via-points of " + std::to_string(problem.via_point_dim()) + " x " +
                     std::to_string(problem.num_via_points()) + ", got " + std::to_string(vias.rows()) + " x " +
                     std::to_string(vias.cols()));

  // Who carries what at the start of the movement (as the session: L1 in the hand, plus "attach").
  l1_ = s_.links->body(0);
  l2_ = s_.links->body(1);
  attach_ = s_.attach;  // resolved by the movement layer (hands named through the robot description)
  std::set<int> carried;
  for (const auto& [b, p] : attach_) {
    carried.insert(b);
    if (!model_.body(p).is_object) grasps_.emplace_back(b, p);
  }
  for (const SceneObject& o : r.scene.objects) {
    const int b = model_.BodyIndex(o.name);
    if (o.role == SceneRole::kObstacle || (o.role == SceneRole::kObject && b != l1_ && b != l2_ && !carried.count(b))) obstacles_.insert(b);
  }

  // Start: the scene as it is, the scene's q0 (or the request's q0 with L1 already held).
  Eigen::VectorXd q0 = SceneStartConfiguration(model_, r.scene);
  if (r.have_q0)
    q0 = s_.q_start;
  else
    RestoreSceneSchema();
  world_ = std::make_unique<sim::World>(model_, r.scene, q0, o_.world);
  perturbed_.assign(o_.perturbations.size(), false);
  for (const Perturbation& p : o_.perturbations) model_.BodyIndex(p.object, "object to move");
  for (int b : world_->objects()) reference_pose_[b] = world_->BodyPose(b);
  tracked_.assign(model_.nq(), true);
  for (const auto& [object, carrier] : grasps_) {
    const int h = HandLink(model_, carrier);
    for (int b : RobotSubtree(model_, h)) {
      world_->IgnoreContacts(b, object);
    }
  }
  q_meas_ = world_->JointPositions();
  q_cmd_ = q_meas_;
  for (int g : grippers_) q_cmd_[g] = model_.coordinate(g).upper;
  world_->SetTargets(q_cmd_);
  Observe("start", q_cmd_);

  // Preparatory reach (skipped when the request starts with the objects in the hands).
  double reach_error = 0.0;
  if (!r.have_q0 && !grasps_.empty()) {
    Controller c(model_, ExecutionControllerOptions());
    c.AddSecondaryCost(LimitCostWithout(model_, grippers_));
    std::vector<std::shared_ptr<const Task>> tasks;
    for (const auto& [object, carrier] : grasps_) {
      if (!model_.body(object).X_BGrasp)
        throw InputError("object '" + model_.body(object).name + "' has no grasp frame; give \"q0\"");
      const std::string hn = model_.body(carrier).name;
      tasks.push_back(std::make_shared<PositionTask>(hn + "_position", BodyRef::Of(carrier), BodyRef::World(),
                                                     BodyRef::World()));
      tasks.push_back(std::make_shared<EulerTask>(hn + "_orientation", BodyRef::Of(carrier), BodyRef::World()));
    }
    c.SetTasks(tasks);
    c.Reset(q_meas_, world_->JointVelocities());
    // Three via-points per hand: lift (straight up from where the hand hangs to above the grasp
    // height, so it does not sweep under the table top), pre-grasp (back along the approach axis
    // and a little up) and the grasp frame, all in the world, re-read from the objects.
    std::vector<Vec3> lift;
    for (const auto& [object, carrier] : grasps_) {
      const Vec3 p = world_->BodyPose(carrier).translation();
      const Iso3 X_WG = world_->BodyPose(object) * *model_.body(object).X_BGrasp;
      lift.emplace_back(p.x(), p.y(), std::max(p.z(), X_WG.translation().z() + o_.lift_height));
    }
    auto targets = [&] {
      Eigen::MatrixXd t(c.task_dim(), 3);
      int row = 0;
      for (size_t h = 0; h < grasps_.size(); ++h) {
        const auto& [object, carrier] = grasps_[h];
        const Iso3 X_WG = world_->BodyPose(object) * *model_.body(object).X_BGrasp;
        const Vec3 euler = EulerTask::FromRotation(X_WG.linear());
        t.block<3, 1>(row, 0) = lift[h];
        t.block<3, 1>(row + 3, 0) = euler;
        t.block<3, 1>(row, 1) =
            X_WG.translation() - o_.pregrasp_distance * X_WG.linear().col(2) + o_.pregrasp_lift * Vec3::UnitZ();
        t.block<3, 1>(row + 3, 1) = euler;
        t.block<3, 1>(row, 2) = X_WG.translation();
        t.block<3, 1>(row + 3, 2) = euler;
        row += 6;
      }
      return t;
    };
    {
      const Eigen::MatrixXd t = targets();
      std::vector<ViaPoint> points;
      const double times[3] = {o_.reach_time * 0.35, o_.reach_time * 0.7, o_.reach_time};
      for (int k = 0; k < 3; ++k) {
        std::vector<std::pair<std::string, Eigen::VectorXd>> named;
        for (size_t i = 0; i < tasks.size(); ++i)
          if (k > 0 || i % 2 == 0) named.emplace_back(tasks[i]->name(), t.block(6 * (i / 2) + 3 * (i % 2), k, 3, 1));
        points.push_back(c.MakeViaPoint(times[k], named));
      }
      c.SetViaPoints(points);
    }
    Phase ph{"reach", world_->time(), 0.0};
    const int steps = static_cast<int>(std::lround(o_.reach_duration / o_.control_dt));
    for (int k = 0; k < steps; ++k) {
      c.SetViaPointTargets(targets());  // follow the objects as they are now
      ControlStep(c, "reach");
    }
    ph.end = world_->time();
    phases_.push_back(ph);
    for (const auto& [object, carrier] : grasps_) {
      const Iso3 X_WG = world_->BodyPose(object) * *model_.body(object).X_BGrasp;
      reach_error = std::max(reach_error, (world_->BodyPose(carrier).translation() - X_WG.translation()).norm());
    }
  }

  // Grasp: body schema and physics at the same instant.
  ClampToLimits(model_, q_meas_);
  UpdateObjectsFromWorld();
  for (const auto& [b, p] : attach_) {
    if (!r.have_q0) {
      ForwardKinematics(model_, data_, q_meas_);
      Attach(model_, data_, b, p);
    }
    if (!model_.body(p).is_object) {
      if (!world_->IsGrasped(b)) world_->Grasp(b, p);
      events_.push_back({{"t", world_->time()}, {"type", "grasp"}, {"object", model_.body(b).name},
                         {"hand", model_.body(p).name}});
    }
  }

  // The optimised movement with the session's controller (its tasks, linked objects, costs).
  {
    Controller& c = *problem.setup().controller;
    for (const auto& cost : c.secondary_costs())
      if (auto* jl = dynamic_cast<JointLimitCost*>(cost.get()))
        for (int g : grippers_) jl->Exclude(g);
    std::shared_ptr<CollisionCost> collision;
    if (o_.null_space_collision && !s_.clearance_pairs.empty()) {
      collision = std::make_shared<CollisionCost>(*s_.collision, r.margin, 1.0, s_.clearance_pairs);
      c.AddSecondaryCost(collision);
    }
    // Coordinated bimanual (a hand holds L2): that hand also keeps L2 l2_lift above where it was
    // grasped. The relative movement alone lets the IK share it between both arms, and the
    // share of the arm holding L2 would push L2 into the table (the plan's rollout does: its
    // re-check reports it), where physics stops it and L1 lags behind its reference.
    int l2_holder = -1;
    for (const auto& [object, carrier] : grasps_)
      if (object == l2_) l2_holder = carrier;
    double l2_height = 0.0;
    if (l2_holder > 0 && o_.l2_lift >= 0) {
      std::vector<std::shared_ptr<const Task>> tasks = c.tasks();
      // The movement layer's plan has this task already (movement.h, 4.); its height target
      // is set again here from the measured pose.
      bool planned = false;
      for (const auto& t : tasks) planned |= t->name() == "l2_height";
      if (!planned) {
        tasks.push_back(std::make_shared<PositionTask>("l2_height", BodyRef::Of(l2_), BodyRef::World(), BodyRef::World(), "z"));
        c.SetTasks(tasks);
      }
      l2_height = world_->BodyPose(l2_).translation().z() + o_.l2_lift;
    }
    c.Reset(q_meas_, world_->JointVelocities());
    std::vector<ViaPoint> points;
    int rows = 0, ntask = 0;
    while (rows < vias.rows() && ntask < static_cast<int>(c.tasks().size())) rows += c.tasks()[ntask++]->dim();
    if (rows != vias.rows()) throw InputError("execute: via-point rows do not match the imitated tasks");
    const double duration = r.duration > 0 ? r.duration : r.primitive.duration;  // 0: the primitive's
    for (int k = 0; k < vias.cols(); ++k) {
      std::vector<std::pair<std::string, Eigen::VectorXd>> named;
      int o = 0;
      for (int i = 0; i < ntask; ++i) {
        const int d = c.tasks()[i]->dim();
        named.emplace_back(c.tasks()[i]->name(), vias.col(k).segment(o, d));
        o += d;
      }
      if (l2_holder > 0 && o_.l2_lift >= 0) named.emplace_back("l2_height", Eigen::VectorXd::Constant(1, l2_height));
      points.push_back(c.MakeViaPoint(duration * (k + 1) / vias.cols(), named));
    }
    c.SetViaPoints(points);
    RunPhase(c, "move", duration + o_.hold_time);
  }

  // Put L2 down (the paper's bimanual experiment: L2 is got with the right hand and put on the
  // table): an L2 that a hand still holds goes back upright to where it was picked up (its
  // pose at the start, or where an experimenter moved it), first above it, then onto it, with
  // L1 kept where it is relative to L2; then both are released.
  int l2_carrier = -1;
  for (const auto& [object, carrier] : grasps_)
    if (object == l2_) l2_carrier = carrier;
  if (l2_ > 0 && l2_carrier > 0) {
    Controller c(model_, ExecutionControllerOptions());
    c.AddSecondaryCost(LimitCostWithout(model_, grippers_));
    if (o_.null_space_collision && !s_.clearance_pairs.empty())
      c.AddSecondaryCost(std::make_shared<CollisionCost>(*s_.collision, r.margin, 1.0, s_.clearance_pairs));
    const std::string hn = model_.body(l2_carrier).name;
    std::vector<std::shared_ptr<const Task>> tasks{
        std::make_shared<PositionTask>(hn + "_position", BodyRef::Of(l2_carrier), BodyRef::World(), BodyRef::World()),
        std::make_shared<EulerTask>(hn + "_orientation", BodyRef::Of(l2_carrier), BodyRef::World())};
    // L1 stays on L2: the movement's own L1-in-L2 task at the primitive's final mean, its
    // orientation task (if any) at its current value.
    const Controller& session_controller = *problem.setup().controller;
    const int imitated = std::min<int>(2, static_cast<int>(session_controller.tasks().size()));
    for (int i = 0; i < imitated; ++i) tasks.push_back(session_controller.tasks()[i]);
    c.SetLinkedObjects(s_.links.get());
    c.SetTasks(tasks);
    c.Reset(q_meas_, world_->JointVelocities());
    const learning::Primitive& prim = r.primitive;
    const Eigen::VectorXd l1_goal = prim.mean.row(prim.steps() - 1).head(3).transpose();
    const Iso3 X_2H = world_->BodyPose(l2_).inverse() * world_->BodyPose(l2_carrier);
    const Iso3 X_WH = reference_pose_[l2_] * X_2H;  // the hand where L2 stands at its place
    const Vec3 euler = EulerTask::FromRotation(X_WH.linear());
    const Vec3 down = X_WH.translation() + o_.place_height * Vec3::UnitZ();
    const Vec3 above = X_WH.translation() + o_.place_lift * Vec3::UnitZ();
    const std::string l1_task = session_controller.tasks()[0]->name();
    c.SetViaPoints({c.MakeViaPoint(0.5 * o_.place_duration,
                                   {{hn + "_position", above}, {hn + "_orientation", euler}, {l1_task, l1_goal}}),
                    c.MakeViaPoint(0.85 * o_.place_duration,
                                   {{hn + "_position", down}, {hn + "_orientation", euler}, {l1_task, l1_goal}})});
    RunPhase(c, "place", o_.place_duration);
  }

  // Release: under the world, constraint off.
  ClampToLimits(model_, q_meas_);
  for (const auto& [b, p] : attach_) {
    if (model_.body(p).is_object) continue;
    ForwardKinematics(model_, data_, q_meas_);
    Detach(model_, data_, b);
    world_->Release(b);
    events_.push_back({{"t", world_->time()}, {"type", "release"}, {"object", model_.body(b).name},
                       {"hand", model_.body(p).name}});
  }
  UpdateObjectsFromWorld();

  // Retract every hand back along its approach axis and up.
  if (!grasps_.empty()) {
    Controller c(model_, ExecutionControllerOptions());
    c.AddSecondaryCost(LimitCostWithout(model_, grippers_));
    std::vector<std::shared_ptr<const Task>> tasks;
    std::vector<std::pair<std::string, Eigen::VectorXd>> named, named_back;
    for (const auto& [object, carrier] : grasps_) {
      const std::string hn = model_.body(carrier).name;
      const Iso3 X = world_->BodyPose(carrier);
      tasks.push_back(std::make_shared<PositionTask>(hn + "_position", BodyRef::Of(carrier), BodyRef::World(),
                                                     BodyRef::World()));
      tasks.push_back(std::make_shared<EulerTask>(hn + "_orientation", BodyRef::Of(carrier), BodyRef::World()));
      const Vec3 back = X.translation() - o_.retract_distance * X.linear().col(2);
      named_back.emplace_back(hn + "_position", back);
      named_back.emplace_back(hn + "_orientation", EulerTask::FromRotation(X.linear()));
      named.emplace_back(hn + "_position", Vec3(back + o_.retract_lift * Vec3::UnitZ()));
      named.emplace_back(hn + "_orientation", EulerTask::FromRotation(X.linear()));
    }
    c.SetTasks(tasks);
    c.Reset(q_meas_, world_->JointVelocities());
    // Straight back first (the fingers leave the object at the height they held it), then up.
    c.SetViaPoints({c.MakeViaPoint(0.5 * o_.retract_duration, named_back), c.MakeViaPoint(0.9 * o_.retract_duration, named)});
    RunPhase(c, "retract", o_.retract_duration);
  }
  Hold("settle", o_.settle_time);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  const double cpu = ThreadCpuSeconds() - cpu_start;

  // ---- outcome, measured in physics.
  Eigen::VectorXd x;
  const double placement = Placement(&x);
  double tilt = 0.0;
  const learning::Primitive& prim = r.primitive;
  const Iso3 X_W1 = world_->BodyPose(l1_);
  const Iso3 X_W2 = l2_ > 0 ? world_->BodyPose(l2_) : Iso3::Identity();
  if (prim.task.polar && prim.dim() == 5) {
    const Vec3 axis = prim.task.axis == 0 ? Vec3::UnitX() : prim.task.axis == 1 ? Vec3::UnitY() : Vec3::UnitZ();
    const Vec3 d = X_W2.linear().transpose() * X_W1.linear() * axis;
    const double th = prim.mean(prim.steps() - 1, 3), ph = prim.mean(prim.steps() - 1, 4);
    const Vec3 goal(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
    tilt = Angle(d, goal) * kRadToDeg;
  } else {
    tilt = Angle(X_W1.linear().col(2), X_W2.linear().col(2)) * kRadToDeg;
  }

  json unplanned = json::array();
  std::set<std::string> obstacle_names, robot_side;
  for (int b : obstacles_) obstacle_names.insert(model_.body(b).name);
  for (const auto& [b, p] : attach_) robot_side.insert(model_.body(b).name);
  for (const sim::ContactEvent& e : world_->events()) {
    json ej{{"t", e.time}, {"type", e.begin ? "begin" : "end"}, {"a", e.a}, {"b", e.b}, {"kind", e.kind}};
    events_.push_back(ej);
    if (!e.begin) continue;
    const bool a_robot = e.kind.rfind("robot-", 0) == 0 || robot_side.count(e.a);
    const bool b_robot = robot_side.count(e.b) > 0;
    if ((a_robot && obstacle_names.count(e.b)) || (b_robot && obstacle_names.count(e.a)))
      unplanned.push_back({{"t", e.time}, {"what", "contact"}, {"a", e.a}, {"b", e.b}});
  }
  json poses = json::object();
  for (int b : world_->objects()) {
    const Iso3 X = world_->BodyPose(b);
    poses[model_.body(b).name] = PoseJson(X);
    if (b == l1_ || carried.count(b)) continue;
    const Iso3& X0 = reference_pose_[b];
    const double moved = (X.translation() - X0.translation()).norm();
    const double turned = Angle(X.linear().col(2), X0.linear().col(2)) * kRadToDeg;
    if (moved > o_.knocked_distance || turned > o_.knocked_tilt_deg)
      unplanned.push_back({{"t", world_->time()}, {"what", "knocked_over"}, {"a", model_.body(b).name},
                           {"b", nullptr}, {"moved_m", moved}, {"tilted_deg", turned}});
  }

  std::string why;
  if (placement > o_.placement_tolerance)
    why += "placement error " + std::to_string(placement * 1000) + " mm > " + std::to_string(o_.placement_tolerance * 1000) +
           " mm; ";
  if (tilt > o_.tilt_tolerance_deg) why += "tilt " + std::to_string(tilt) + " deg > " + std::to_string(o_.tilt_tolerance_deg) + " deg; ";
  if (!unplanned.empty()) why += std::to_string(unplanned.size()) + " unplanned contact(s); ";
  if (reach_error > o_.reach_tolerance) why += "reach ended " + std::to_string(reach_error * 1000) + " mm from the grasp; ";
  const bool success = why.empty();
  if (!why.empty()) why.resize(why.size() - 2);

  json phases = json::array();
  for (const Phase& p : phases_) phases.push_back({{"name", p.name}, {"start", p.start}, {"end", p.end}});
  const double sim_time = world_->time();
  json outcome{{"name", r.name},
               {"success", success},
               {"status", success ? "success" : "failed"},
               {"message", success ? "placed" : why},
               {"final_object_poses", poses},
               {"placement_error_m", placement},
               {"tilt_deg", tilt},
               {"min_clearance_m", Finite(min_clearance_)},
               {"unplanned_contacts", unplanned},
               {"max_tracking_error_rad", max_tracking_},
               {"controller", {{"steps", controller_steps_},
                               {"clamped_steps", clamped_steps_},
                               {"max_limit_violation", max_violation_}}},
               {"joint_limit_margin", Finite(min_margin_)},
               {"reach_error_m", reach_error},
               {"final_l1_in_l2", std::vector<double>(x.data(), x.data() + x.size())},
               {"sim_time_s", sim_time},
               {"wall_time_s", wall},
               {"real_time_factor", wall > 0 ? sim_time / wall : 0.0},
               {"cpu_time_s", cpu},
               {"cpu_real_time_factor", cpu > 0 ? sim_time / cpu : 0.0},
               {"control_rate_hz", 1.0 / o_.control_dt},
               {"physics_rate_hz", 1.0 / o_.world.time_step},
               {"phases", phases},
               {"thresholds", {{"placement_m", o_.placement_tolerance}, {"tilt_deg", o_.tilt_tolerance_deg}}}};
  if (record_) {
    std::vector<std::string> joints, objects;
    for (int i = 0; i < model_.nq(); ++i) joints.push_back(model_.coordinate(i).name);
    for (int b : world_->objects()) objects.push_back(model_.body(b).name);
    std::stable_sort(events_.begin(), events_.end(),
                     [](const json& a, const json& b) { return a["t"].get<double>() < b["t"].get<double>(); });
    *record_ = json{{"format", "motif-execution-record"},
                    {"version", 1},
                    {"name", r.name},
                    {"request", r.source},
                    {"joints", joints},
                    {"objects", objects},
                    {"control_dt", o_.control_dt},
                    {"physics_dt", o_.world.time_step},
                    {"frames", std::move(frames_)},
                    {"events", events_},
                    {"phases", phases},
                    {"outcome", outcome}};
  }
  return outcome;
}

}  // namespace

Eigen::MatrixXd MeanViaPoints(const MovementSession& session) {
  return session.problem->Unflatten(session.problem->initial());
}

Eigen::MatrixXd ViaPointsFromResult(const MovementSession& session, const json& result) {
  const opt::MovementProblem& p = *session.problem;
  if (!result.is_object() || !result.contains("viapoints") || !result["viapoints"].is_object())
    throw InputError("result: expected an object with \"viapoints\" (the output of motif solve)");
  const json& v = result["viapoints"];
  if (!v.contains("components") || v["components"] != json(session.components))
    throw InputError("result: \"viapoints\": \"components\" do not match the request's (" + json(session.components).dump() +
                     ")");
  if (!v.contains("values") || !v["values"].is_array() || static_cast<int>(v["values"].size()) != p.num_via_points())
    throw InputError("result: \"viapoints\": expected " + std::to_string(p.num_via_points()) + " via-points in \"values\"");
  Eigen::MatrixXd m(p.via_point_dim(), p.num_via_points());
  for (int k = 0; k < p.num_via_points(); ++k) {
    const json& col = v["values"][k];
    if (!col.is_array() || static_cast<int>(col.size()) != p.via_point_dim())
      throw InputError("result: \"viapoints\": \"values\"[" + std::to_string(k) + "]: expected " +
                       std::to_string(p.via_point_dim()) + " numbers");
    for (int i = 0; i < p.via_point_dim(); ++i) {
      if (!col[i].is_number() || !std::isfinite(col[i].get<double>()))
        throw InputError("result: \"viapoints\": \"values\"[" + std::to_string(k) + "][" + std::to_string(i) +
                         "]: expected a finite number");
      m(i, k) = col[i].get<double>();
    }
  }
  return m;
}

json ExecuteRequest(const MovementRequest& request, const Eigen::MatrixXd& via_points, const ExecuteOptions& options,
                    json* record) {
  auto session = BuildSession(request);
  Runner runner(*session, options, record);
  return runner.Run(via_points);
}

int ExecuteExitStatus(const json& outcome) {
  if (outcome.value("status", "") == opt::SolveStatusName(opt::SolveStatus::kInvalidInput)) return 2;
  return outcome.value("success", false) ? 0 : 1;
}

}  // namespace motif
