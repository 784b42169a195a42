#include "service/execute.h"

#include "service/walking.h"
#include "solver/gaze_cost.h"
#include "model/body_schema.h"
#include "model/error.h"
#include "model/kinematics.h"
#include "model/linked_objects.h"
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

// The execution's own controllers (reach, place, retract) with the IK metric of the movement's:
// the robot description's joint weights, its locked joints and the request's "lock" held still.
ControllerOptions ExecutionControllerOptions(const MovementSession& s) {
  ControllerOptions o = ExecutionControllerOptions();
  o.ik.weights = s.problem->setup().controller->options().ik.weights;
  return o;
}

// How the robot description says the hand with grasp frame `carrier` reaches (kPose for a body
// that is no hand of the description).
movement::HandReach ReachMode(const MovementSession& s, int carrier) {
  for (const movement::HandDescription& h : s.movement->spec().robot->description.hands)
    if (s.model->FindBody(h.grasp_frame) == carrier) return h.reach;
  return movement::HandReach::kPose;
}

// The orientation part of a hand's task: its Euler angles in the world (3-D), or, for a hand
// whose description says "position_axis", the angle between its approach axis z and the axis
// `axis_R` of `reference` (1-D, target 0; the turn about z is left free, as in the movement
// layer's preparatory reach).
std::shared_ptr<const Task> HandOrientationTask(const MovementSession& s, int carrier, BodyRef reference, const Vec3& axis_R) {
  const std::string hn = s.model->body(carrier).name;
  if (ReachMode(s, carrier) == movement::HandReach::kPositionAxis)
    return std::make_shared<InclinationTask>(hn + "_axis", BodyRef::Of(carrier), reference, Vec3::UnitZ(), axis_R);
  return std::make_shared<EulerTask>(hn + "_orientation", BodyRef::Of(carrier), BodyRef::World());
}
// The target of HandOrientationTask for the hand's rotation R_W (world): Euler angles, or 0.
Eigen::VectorXd HandOrientationTarget(const Task& task, const Eigen::Matrix3d& R_W) {
  if (task.dim() == 1) return Eigen::VectorXd::Zero(1);
  return EulerTask::FromRotation(R_W);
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

// A reach node's share of the whole reach (lift 0–0.35, pre-grasp 0.35–0.7, grasp 0.7–1 of
// reach_time; its duration the same share of reach_duration, or the node's own).
double ReachStartFraction(const ChartNode& n) {
  const std::string& first = n.via.front();
  return first == "lift" ? 0.0 : first == "pregrasp" ? 0.35 : 0.7;
}
double ReachEndFraction(const ChartNode& n) {
  const std::string& last = n.via.back();
  return last == "lift" ? 0.35 : last == "pregrasp" ? 0.7 : 1.0;
}

struct Phase {
  std::string name;
  double start = 0.0, end = 0.0;
};

// The active leaf of the chart and what it runs.
struct ActiveNode {
  const ChartNode* node = nullptr;
  double entered = 0.0;    // sim time
  double duration = 0.0;   // planned length (s) behind target_reached
  std::unique_ptr<Controller> c;             // reach, place, retract
  Controller* session_c = nullptr;           // imitate: the session's controller
  std::function<Eigen::MatrixXd()> targets;  // reach: re-read from the objects every step
  bool done = false;       // the node's own movement has nothing left to do (instant nodes)
  bool holding = false;    // imitate: waiting for the optimiser
  bool moving = false;     // imitate: the movement runs
  double move_start = 0.0;
  bool walking = false;    // approach: the base walks to the stance first (WalkOptions)
  double walk_end = 0.0;   // sim time the walk ends
  double walk_time = 0.0;  // s of the node spent walking (its timeouts count after it)
  GazeCost* gaze = nullptr;  // the null-space gaze of the node's controller (GazeOptions)
};

// Everything one execution needs, stepping the controller and the world together.
class Runner {
 public:
  Runner(MovementSession& s, const ExecuteOptions& o, json* record, const StateChart& chart, const ChartHooks& hooks,
         bool look_only = false)
      : s_(s), model_(*s.model), o_(o), record_(record), chart_(chart), hooks_(hooks), data_(model_), look_only_(look_only) {}

  json Run(const Eigen::MatrixXd& vias);

 private:
  void RestoreSceneSchema();
  void UpdateObjectsFromWorld();
  // Perception: the camera's observations and the body schema into the memory, the estimates
  // into the model.
  void Perceive();
  // The pose of an object as the controller knows it (memory estimate with perception).
  Iso3 ObjectPose(int b) const;
  json PerceptionJson() const;
  void ControlStep(Controller& c, const std::string& phase);
  void HoldStep(const std::string& name);
  void Observe(const std::string& phase, const Eigen::VectorXd& q_cmd);
  double Clearance();
  double Placement(Eigen::VectorXd* x);
  void ApplyPerturbations();
  void AfterStep();

  // The chart.
  void Event(json e);
  void Enter(const std::string& name);
  void EnterLeaf(const ChartNode& n);
  void LeaveLeaf();
  void StepActive();
  bool Fires(const ChartNode& n, const ChartTransition& t);
  int Body(const std::string& linked) const;
  int Carrier(int object) const;
  std::unique_ptr<Controller> ReachController(const ChartNode& n, std::function<Eigen::MatrixXd()>* targets,
                                              std::vector<double>* times);
  void Predict(const ChartNode& from);
  void StartImitation(const ImitationChoice& choice);
  void RecordImitation();
  void Grasp(const ChartNode& n);
  void Release(const ChartNode& n);
  void StartPlace(const ChartNode& n);
  void StartRetract(const ChartNode& n);
  void Abort(const std::string& why);
  json ImitationJson() const;
  // Walking (WalkOptions): the start-reach probe and the stance; the walk at the approach.
  void PlanWalk();
  void StartWalk();
  void EndWalk(const ChartNode& n);
  // Gaze (GazeOptions): a null-space gaze cost on a controller; its target; L1 in view.
  GazeCost* AddGaze(Controller& c);
  int GazeTarget() const;
  void CountGaze();
  json GazeJson() const;
  // The reach nodes' controller options: the execution's, with the base held at its stance
  // after a walk.
  ControllerOptions ReachOptions() const;
  // Up to its last via-point; the node that ends on the grasp frame also gets the settling
  // time of the whole reach (reach_duration − reach_time).
  double DefaultReachDuration(const ChartNode& n) const {
    const double d = (ReachEndFraction(n) - ReachStartFraction(n)) * o_.reach_time;
    return n.via.back() == "grasp" ? d + (o_.reach_duration - o_.reach_time) : d;
  }
  double ReachDuration(const ChartNode& n) const { return n.duration < 0 ? DefaultReachDuration(n) : n.duration; }

  MovementSession& s_;
  Model& model_;
  const ExecuteOptions& o_;
  json* record_;
  const StateChart& chart_;
  const ChartHooks& hooks_;
  Data data_;
  std::unique_ptr<sim::World> world_;
  int substeps_ = 10;
  int l1_ = 0, l2_ = 0;
  std::vector<std::pair<int, int>> attach_;  // (object, carrier) at the start of the movement
  std::vector<std::pair<int, int>> grasps_;  // (object, robot carrier): physical grasps
  std::set<int> grasped_, released_;         // objects grasped / released by the chart so far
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
  // Chart state.
  const Eigen::MatrixXd* given_vias_ = nullptr;
  ActiveNode active_;
  std::set<std::string> pending_;            // events fired since the last transition check
  std::size_t contact_seen_ = 0;             // world events already turned into chart events
  std::vector<sim::ContactEvent> new_contacts_;
  json chart_events_ = json::array();
  std::string final_node_, abort_why_;
  bool finished_ = false, answer_seen_ = false, request_sent_ = false, critical_ = false;
  double stall_ = 0.0;
  double reach_error_ = 0.0;
  std::string imitation_source_;
  int l2_holder_ = -1;
  double l2_height_ = 0.0;
  Eigen::Vector3d final_target_ = Eigen::Vector3d::Zero();
  std::shared_ptr<CollisionCost> move_collision_;
  std::vector<double> imit_t_, imit_maha_;
  std::vector<Eigen::VectorXd> imit_x_, imit_mu_, imit_sd_;
  // Perception.
  bool look_only_ = false;
  std::unique_ptr<sim::HeadCamera> camera_;
  std::unique_ptr<ObjectMemory> memory_;
  std::map<int, Iso3> scene_pose_;           // object → pose at the start (unknown objects)
  std::set<int> furniture_;                  // role "table": known from the scene, not perceived
  std::map<int, double> min_confidence_;     // object → smallest confidence after its first observation
  std::set<int> lost_ever_;
  std::vector<double> perc_t_;
  std::map<int, std::vector<double>> perc_conf_;
  double next_sample_ = 0.0;
  json attention_ = json::object();
  std::map<size_t, Iso3> occlusion_home_;
  std::set<size_t> occlusion_done_;
  // Walking and gaze.
  PlanarBase base_;
  std::string base_why_;                     // why the robot cannot walk
  bool walk_pending_ = false;
  WalkPlan walk_plan_;
  json walk_ = nullptr;
  int camera_body_ = 0;                      // the description's head camera (0: none)
  std::vector<int> keep_;                    // the hands' grasp frames (the gaze does not move them)
  std::vector<int> head_joints_;
  bool chart_running_ = false;
  long gaze_steps_ = 0, in_view_steps_ = 0;
  int last_gaze_target_ = 0;
  bool hold_base_ = false;                   // after a walk: the reaches keep the base at the stance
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

Iso3 Runner::ObjectPose(int b) const {
  if (!memory_) return world_->BodyPose(b);
  const MemoryEntry& e = memory_->entry(b);
  if (e.known() && !furniture_.count(b)) {
    // The estimate's position and heading (objects stand upright on the table): the reach's
    // Euler-angle targets stay continuous although the grasp frame is at pitch 90°, where the
    // estimate's small tilt noise would swing roll and yaw.
    Iso3 X = Iso3::Identity();
    X.translation() = e.pose.translation();
    X.linear() = Eigen::AngleAxisd(std::atan2(e.pose.linear()(1, 0), e.pose.linear()(0, 0)), Vec3::UnitZ()).toRotationMatrix();
    return X;
  }
  const auto it = scene_pose_.find(b);
  return it == scene_pose_.end() ? world_->BodyPose(b) : it->second;
}

void Runner::Perceive() {
  const double t = world_->time();
  memory_->Advance(t);
  for (const sim::Observation& ob : camera_->Observe(*world_)) memory_->Observe(ob.body, ob.time, ob.pose);
  Data d(model_);
  ForwardKinematics(model_, d, q_meas_);
  for (const MemoryEntry& e : memory_->entries())
    if (CarriedInModel(model_, e.body)) memory_->Carry(e.body, t, d.X_WB[e.body]);  // the body schema
  memory_->WriteTo(model_, d);
  // Objects standing in the world: the estimate's position and heading (ObjectPose), so that
  // the tasks, the obstacles and the body schema at a grasp do not take the estimate's tilt
  // noise.
  for (const MemoryEntry& e : memory_->entries())
    if (e.known() && !e.carried && model_.body(e.body).parent == 0) model_.mutable_body(e.body).joint.X_PJ = ObjectPose(e.body);
  for (const MemoryEntry& e : memory_->entries()) {
    if (e.total_observations == 0) continue;
    auto [it, fresh] = min_confidence_.emplace(e.body, e.confidence);
    if (!fresh) it->second = std::min(it->second, e.confidence);
    if (memory_->lost(e.body)) lost_ever_.insert(e.body);
  }
  if (t + 1e-9 >= next_sample_) {
    next_sample_ += 0.1;
    perc_t_.push_back(t);
    for (const MemoryEntry& e : memory_->entries()) perc_conf_[e.body].push_back(e.confidence);
  }
}

json Runner::PerceptionJson() const {
  json objects = json::object(), timeline{{"t", perc_t_}};
  for (const MemoryEntry& e : memory_->entries()) {
    const auto it = min_confidence_.find(e.body);
    objects[e.name] = {{"observations", e.total_observations},
                       {"confidence", e.confidence},
                       {"min_confidence", it == min_confidence_.end() ? json(nullptr) : json(it->second)},
                       {"lost", lost_ever_.count(e.body) > 0},
                       {"saliency", memory_->saliency(e.body)},
                       {"estimate_error_m", e.known() ? json((e.pose.translation() - world_->BodyPose(e.body).translation()).norm())
                                                      : json(nullptr)}};
    timeline[e.name] = perc_conf_.count(e.body) ? json(perc_conf_.at(e.body)) : json::array();
  }
  const sim::CameraOptions& c = camera_->options();
  return {{"camera",
           {{"body", o_.perception.camera_body},
            {"horizontal_fov_deg", c.horizontal_fov_deg},
            {"vertical_fov_deg", c.vertical_fov_deg},
            {"rate_hz", c.rate},
            {"position_sigma_m", c.position_sigma},
            {"angle_sigma_deg", c.angle_sigma_deg},
            {"seed", c.seed}}},
          {"look_time_s", o_.perception.look_time},
          {"attention", attention_},
          {"linked", {model_.body(l1_).name, l2_ > 0 ? json(model_.body(l2_).name) : json(nullptr)}},
          {"objects", objects},
          {"timeline", timeline}};
}

void Runner::UpdateObjectsFromWorld() {
  if (memory_) {
    Perceive();
    return;
  }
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
  for (size_t k = 0; k < o_.occlusions.size(); ++k) {
    const Occlusion& oc = o_.occlusions[k];
    const int b = model_.BodyIndex(oc.object, "occluding object"), target = model_.BodyIndex(oc.target, "occluded object");
    const double t = world_->time();
    if (t + 1e-9 >= oc.from && t + 1e-9 < oc.to) {
      if (!occlusion_home_.count(k)) occlusion_home_[k] = world_->BodyPose(b);
      const Vec3 c = world_->BodyPose(model_.BodyIndex(o_.perception.camera_body, "camera body")).translation();
      const Vec3 g = world_->BodyPose(target).translation() + Vec3(0, 0, 0.04);
      // The centre of the object's first collision shape on the line.
      Iso3 X = occlusion_home_[k];
      const Vec3 centre = model_.body(b).collisions.empty() ? Vec3(Vec3::Zero()) : Vec3(model_.body(b).collisions[0].X_BG.translation());
      X.translation() = c + 0.6 * (g - c) - X.linear() * centre;
      world_->MoveObject(b, X);
      reference_pose_[b] = X;
    } else if (t + 1e-9 >= oc.to && occlusion_home_.count(k) && !occlusion_done_.count(k)) {
      occlusion_done_.insert(k);
      world_->MoveObject(b, occlusion_home_[k]);
      reference_pose_[b] = occlusion_home_[k];
    }
  }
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

void Runner::AfterStep() {
  // New contact events become chart events.
  const auto& ev = world_->events();
  for (; contact_seen_ < ev.size(); ++contact_seen_) {
    const sim::ContactEvent& e = ev[contact_seen_];
    new_contacts_.push_back(e);
    pending_.insert(e.begin ? "contact_begun" : "contact_ended");
  }
  if (hooks_.on_step) {
    StepInfo info;
    info.t = world_->time();
    info.q = &q_meas_;
    info.qdot = &qdot_meas_;
    info.node = active_.node ? active_.node->name : "";
    info.world = world_.get();
    info.model = &model_;
    hooks_.on_step(info);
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
  qdot_meas_ = world_->JointVelocities();
  Observe(phase, q_cmd_);
  CountGaze();
  AfterStep();
}

void Runner::HoldStep(const std::string& name) {
  ApplyPerturbations();
  world_->SetTargets(q_cmd_);
  world_->Step(substeps_);
  q_meas_ = world_->JointPositions();
  qdot_meas_ = world_->JointVelocities();
  UpdateObjectsFromWorld();
  Observe(name, q_cmd_);
  CountGaze();
  AfterStep();
}

// ---- the chart

void Runner::Event(json e) {
  e["t"] = world_->time();
  chart_events_.push_back(e);
  if (hooks_.on_event) hooks_.on_event(e);
}

int Runner::Body(const std::string& linked) const { return linked == "L2" ? l2_ : l1_; }

int Runner::Carrier(int object) const {
  for (const auto& [b, p] : grasps_)
    if (b == object) return p;
  return -1;
}

void Runner::Abort(const std::string& why) {
  if (abort_why_.empty()) abort_why_ = why;
  Event({{"type", "abort"}, {"node", active_.node ? active_.node->name : ""}, {"why", why}});
  LeaveLeaf();
  finished_ = true;
  final_node_ = "(aborted)";
}

void Runner::Enter(const std::string& name) {
  // Leave the active leaf; enter `name` and, for a composite, its initial children.
  LeaveLeaf();
  const ChartNode* n = &chart_.node(name);
  auto entered = [&](const ChartNode& x) {
    Event({{"type", "entered"}, {"node", x.name}, {"parent", x.parent}, {"primitive", x.composite() ? "composite" : x.primitive}});
  };
  entered(*n);
  while (n->composite()) {
    n = &chart_.node(n->initial);
    entered(*n);
  }
  pending_.clear();
  new_contacts_.clear();
  EnterLeaf(*n);
}

void Runner::LeaveLeaf() {
  if (!active_.node) return;
  if (world_->time() > active_.entered + 1e-9) phases_.push_back({active_.node->name, active_.entered, world_->time()});
  active_ = ActiveNode{};
}

std::unique_ptr<Controller> Runner::ReachController(const ChartNode& n, std::function<Eigen::MatrixXd()>* targets,
                                                    std::vector<double>* times_out) {
  auto c = std::make_unique<Controller>(model_, ReachOptions());
  c->AddSecondaryCost(LimitCostWithout(model_, grippers_));
  std::vector<std::pair<int, int>> hands;  // (object, carrier) in the node's order
  for (const std::string& o : n.objects) {
    const int b = Body(o);
    const int carrier = Carrier(b);
    if (carrier < 0) throw InputError(chart_.source + ": node \"" + n.name + "\": " + o + " is not grasped by a hand");
    if (!model_.body(b).X_BGrasp)
      throw InputError("object '" + model_.body(b).name + "' has no grasp frame; give \"q0\"");
    hands.emplace_back(b, carrier);
  }
  const bool pos = n.HasTask("hand_position"), rot = n.HasTask("hand_orientation");
  std::vector<std::shared_ptr<const Task>> tasks;
  std::vector<int> rot_dim;  // per hand: 3 (Euler angles) or 1 (approach axis, "position_axis")
  for (const auto& [object, carrier] : hands) {
    const std::string hn = model_.body(carrier).name;
    if (pos)
      tasks.push_back(std::make_shared<PositionTask>(hn + "_position", BodyRef::Of(carrier), BodyRef::World(), BodyRef::World()));
    rot_dim.push_back(0);
    if (rot) {
      tasks.push_back(HandOrientationTask(s_, carrier, BodyRef::Of(object), model_.body(object).X_BGrasp->linear().col(2)));
      rot_dim.back() = tasks.back()->dim();
    }
  }
  c->SetTasks(tasks);
  c->Reset(q_meas_, qdot_meas_);
  // Via-points per hand: lift (straight up from where the hand hangs to above the grasp height,
  // so it does not sweep under the table top), pre-grasp (back along the approach axis and a
  // little up) and the grasp frame, all in the world, re-read from the objects.
  std::vector<Vec3> lift;
  Data at_q(model_);
  ForwardKinematics(model_, at_q, q_meas_);  // the state the node starts from (measured or predicted)
  for (const auto& [object, carrier] : hands) {
    const Vec3 p = at_q.X_WB[carrier].translation();
    const Iso3 X_WG = ObjectPose(object) * *model_.body(object).X_BGrasp;
    lift.emplace_back(p.x(), p.y(), std::max(p.z(), X_WG.translation().z() + o_.lift_height));
  }
  // The whole reach has its via-points at 0.35, 0.7 and 1 × reach_time; a node with a part of
  // them starts where the part before it ended (DefaultReachDuration; a node's own "duration"
  // scales its times).
  const double scale = ReachDuration(n) / DefaultReachDuration(n);
  const std::map<std::string, double> at{{"lift", 0.35}, {"pregrasp", 0.7}, {"grasp", 1.0}};
  const double f0 = ReachStartFraction(n);
  std::vector<double> times;
  for (const std::string& v : n.via) times.push_back((at.at(v) - f0) * o_.reach_time * scale);
  const std::vector<std::string> via = n.via;
  const ExecuteOptions& o = o_;
  const Model* model = &model_;
  *targets = [this, hands, lift, via, pos, rot_dim, &o, model] {
    int rows = 0;
    for (int d : rot_dim) rows += 3 * pos + d;
    Eigen::MatrixXd t = Eigen::MatrixXd::Zero(rows, via.size());  // an approach axis' target: 0
    int first = 0;
    for (size_t h = 0; h < hands.size(); ++h) {
      const auto& [object, carrier] = hands[h];
      const Iso3 X_WG = ObjectPose(object) * *model->body(object).X_BGrasp;
      const Vec3 euler = EulerTask::FromRotation(X_WG.linear());
      for (size_t k = 0; k < via.size(); ++k) {
        Vec3 p = X_WG.translation();
        if (via[k] == "lift") p = lift[h];
        if (via[k] == "pregrasp") p = X_WG.translation() - o.pregrasp_distance * X_WG.linear().col(2) + o.pregrasp_lift * Vec3::UnitZ();
        int row = first;
        if (pos) t.block<3, 1>(row, k) = p, row += 3;
        if (rot_dim[h] == 3) t.block<3, 1>(row, k) = euler;
      }
      first += 3 * pos + rot_dim[h];
    }
    return t;
  };
  const Eigen::MatrixXd t = (*targets)();
  std::vector<ViaPoint> points;
  for (size_t k = 0; k < via.size(); ++k) {
    std::vector<std::pair<std::string, Eigen::VectorXd>> named;
    int row = 0;
    for (size_t i = 0; i < tasks.size(); ++i) {
      const bool orientation = dynamic_cast<const PositionTask*>(tasks[i].get()) == nullptr;
      // At the lift the orientation is left as it is (unspecified: the current value).
      if (!(orientation && via[k] == "lift")) named.emplace_back(tasks[i]->name(), t.block(row, k, tasks[i]->dim(), 1));
      row += tasks[i]->dim();
    }
    points.push_back(c->MakeViaPoint(times[k], named));
  }
  c->SetViaPoints(points);
  if (times_out) *times_out = times;
  return c;
}

// The kinematic rollout of the preparatory nodes from `from` to the imitation node: the same
// controllers without physics, the objects where they are now. Gives the predicted start
// state of the imitation and flags critical states (unreachable grasp, joint limit).
void Runner::Predict(const ChartNode& from) {
  Eigen::VectorXd q = q_meas_;
  double reach_err = 0.0, margin = std::numeric_limits<double>::infinity();
  bool predict_hold = false;  // the predicted walk is over: the predicted reaches hold the base
  const ChartNode* n = &from;
  std::set<std::string> visited;
  while (n->primitive != "imitate" && visited.insert(n->name).second) {
    if (n->primitive == "reach" && !s_.request.have_q0) {
      auto track_margin = [&](const Eigen::VectorXd& qk) {
        for (int i = 0; i < model_.nq(); ++i) {
          const Coordinate& co = model_.coordinate(i);
          if (co.type == JointType::kContinuous || !tracked_[i]) continue;
          margin = std::min(margin, std::min(qk[i] - co.lower, co.upper - qk[i]));
        }
      };
      if (walk_pending_ && n->via.front() == "lift") {  // the approach walks first (EnterLeaf)
        auto w = WalkController(model_, base_, walk_plan_, q, Eigen::VectorXd::Zero(q.size()), ExecutionControllerOptions(), grippers_);
        AddGaze(*w);
        const int ws = static_cast<int>(std::lround(walk_plan_.duration / o_.control_dt));
        for (int k = 0; k < ws; ++k) track_margin(q = w->Step(o_.control_dt));
        predict_hold = true;  // then the base is held, as in EndWalk
      }
      const bool keep_hold = hold_base_;
      hold_base_ = hold_base_ || predict_hold;
      const Eigen::VectorXd keep_q = q_meas_, keep_qd = qdot_meas_;
      q_meas_ = q;
      qdot_meas_ = Eigen::VectorXd::Zero(q.size());
      std::function<Eigen::MatrixXd()> targets;
      auto c = ReachController(*n, &targets, nullptr);
      hold_base_ = keep_hold;
      AddGaze(*c);
      q_meas_ = keep_q;
      qdot_meas_ = keep_qd;
      const double duration = ReachDuration(*n);
      const int steps = static_cast<int>(std::lround(duration / o_.control_dt));
      for (int k = 0; k < steps; ++k) track_margin(q = c->Step(o_.control_dt));
      Data d(model_);
      ForwardKinematics(model_, d, q);
      for (const std::string& o : n->objects) {
        if (n->via.back() != "grasp") break;  // a node that ends before the grasp frame
        const int b = Body(o), carrier = Carrier(b);
        const Iso3 X_WG = ObjectPose(b) * *model_.body(b).X_BGrasp;
        reach_err = std::max(reach_err, (d.X_WB[carrier].translation() - X_WG.translation()).norm());
      }
    }
    // Follow the chart: the first transition that is not a failure path.
    const ChartNode* next = nullptr;
    for (const ChartNode* cur = n; cur && !next; cur = cur->parent.empty() ? nullptr : &chart_.node(cur->parent))
      for (const ChartTransition& t : cur->transitions)
        if (t.event != "timeout" && t.event != "prediction_critical" && t.event.rfind("contact", 0) != 0) {
          next = &chart_.node(chart_.Leaf(t.to));
          break;
        }
    if (!next) break;
    n = next;
  }
  std::string critical;
  if (reach_err > o_.reach_tolerance)
    critical = "unreachable target: the predicted reach ends " + std::to_string(reach_err * 1000) + " mm from the grasp";
  if (margin < 0) critical += (critical.empty() ? "" : "; ") + std::string("joint limit crossed in the predicted reach");
  json e{{"type", "prediction"},
         {"node", from.name},
         {"reach_error_m", reach_err},
         {"joint_limit_margin", Finite(margin)},
         {"critical", critical.empty() ? json(nullptr) : json(critical)},
         {"walk_m", walk_pending_ ? json(walk_plan_.distance) : json(nullptr)}};
  if (base_.can_walk()) {  // where the prediction has the base at the imitation's start
    const Eigen::Vector3d b = BasePose(model_, base_, q);
    e["predicted_base"] = {b.x(), b.y(), b.z()};
  }
  if (hooks_.on_request) {
    // The request as the controller knows the scene: the memory's estimates of the objects.
    MovementRequest perceived = s_.request;
    if (memory_)
      for (SceneObject& so : perceived.scene.objects) {
        const int b = model_.BodyIndex(so.name);
        if (so.parent != "world" || !model_.body(b).is_object || furniture_.count(b)) continue;
        const MemoryEntry& me = memory_->entry(b);
        if (me.known() && !me.carried) so.X_PO = ObjectPose(b);  // position and heading
      }
    const json extra = hooks_.on_request(perceived, q, world_->time());
    for (auto it = extra.begin(); it != extra.end(); ++it) e[it.key()] = *it;
  }
  request_sent_ = true;
  Event(e);
  pending_.insert(critical.empty() ? "prediction_ok" : "prediction_critical");
  if (!critical.empty()) {
    critical_ = true;
    if (o_.confirm_critical) {
      Event({{"type", "confirmation"}, {"confirmed", true}, {"by", "--yes"}, {"why", critical}});
    } else {
      Event({{"type", "confirmation"}, {"confirmed", false}, {"why", critical}});
    }
  }
}

void Runner::Grasp(const ChartNode& n) {
  // Body schema and physics at the same instant.
  ClampToLimits(model_, q_meas_);
  UpdateObjectsFromWorld();
  std::set<int> now;
  for (const std::string& o : n.objects) now.insert(Body(o));
  const bool first = grasped_.empty();
  for (const auto& [b, p] : attach_) {
    // The node's objects, and (at the first grasp) bodies the request attaches to an object.
    const bool mine = now.count(b) || (model_.body(p).is_object && first);
    if (!mine || grasped_.count(b)) continue;
    if (!s_.request.have_q0) {
      ForwardKinematics(model_, data_, q_meas_);
      Attach(model_, data_, b, p);
    }
    grasped_.insert(b);
    if (!model_.body(p).is_object) {
      if (!world_->IsGrasped(b)) world_->Grasp(b, p);
      events_.push_back({{"t", world_->time()}, {"type", "grasp"}, {"object", model_.body(b).name},
                         {"hand", model_.body(p).name}});
      Event({{"type", "grasp_closed"}, {"node", n.name}, {"object", model_.body(b).name}, {"hand", model_.body(p).name}});
    }
  }
  pending_.insert("grasp_closed");
}

void Runner::Release(const ChartNode& n) {
  ClampToLimits(model_, q_meas_);
  for (const std::string& o : n.objects) {
    const int b = Body(o);
    const int p = Carrier(b);
    if (p < 0 || released_.count(b) || !grasped_.count(b)) continue;
    ForwardKinematics(model_, data_, q_meas_);
    Detach(model_, data_, b);
    world_->Release(b);
    released_.insert(b);
    events_.push_back({{"t", world_->time()}, {"type", "release"}, {"object", model_.body(b).name},
                       {"hand", model_.body(p).name}});
    Event({{"type", "released"}, {"node", n.name}, {"object", model_.body(b).name}, {"hand", model_.body(p).name}});
  }
  UpdateObjectsFromWorld();
  pending_.insert("released");
}

void Runner::StartImitation(const ImitationChoice& choice) {
  const MovementRequest& r = s_.request;
  opt::MovementProblem& problem = *s_.problem;
  const Eigen::MatrixXd& vias = choice.via_points;
  if (vias.rows() != problem.via_point_dim() || vias.cols() != problem.num_via_points() || !vias.allFinite())
    throw InputError("execute: expected finite via-points of " + std::to_string(problem.via_point_dim()) + " x " +
                     std::to_string(problem.num_via_points()) + ", got " + std::to_string(vias.rows()) + " x " +
                     std::to_string(vias.cols()));
  imitation_source_ = choice.source;
  Event({{"type", "imitation"}, {"node", active_.node->name}, {"source", choice.source},
         {"why", choice.why.empty() ? json(nullptr) : json(choice.why)}});
  // The optimised movement with the session's controller (its tasks, linked objects, costs).
  Controller& c = *problem.setup().controller;
  for (const auto& cost : c.secondary_costs())
    if (auto* jl = dynamic_cast<JointLimitCost*>(cost.get()))
      for (int g : grippers_) jl->Exclude(g);
  if (o_.null_space_collision && !s_.clearance_pairs.empty() && !move_collision_) {
    move_collision_ = std::make_shared<CollisionCost>(*s_.collision, r.margin, 1.0, s_.clearance_pairs);
    c.AddSecondaryCost(move_collision_);
  }
  // Coordinated bimanual (a hand holds L2): that hand also keeps L2 l2_lift above where it was
  // grasped. The relative movement alone lets the IK share it between both arms, and the
  // share of the arm holding L2 would push L2 into the table (the plan's rollout does: its
  // re-check reports it), where physics stops it and L1 lags behind its reference.
  l2_holder_ = -1;
  for (const auto& [object, carrier] : grasps_)
    if (object == l2_ && grasped_.count(object)) l2_holder_ = carrier;
  const bool l2_task = l2_holder_ > 0 && o_.l2_lift >= 0 && active_.node->HasTask("l2_height");
  if (l2_task) {
    std::vector<std::shared_ptr<const Task>> tasks = c.tasks();
    // The movement layer's plan has this task already (movement.h, 4.); its height target is
    // set again here from the measured pose.
    bool planned = false;
    for (const auto& t : tasks) planned |= t->name() == "l2_height";
    if (!planned) {
      tasks.push_back(std::make_shared<PositionTask>("l2_height", BodyRef::Of(l2_), BodyRef::World(), BodyRef::World(), "z"));
      c.SetTasks(tasks);
    }
    l2_height_ = world_->BodyPose(l2_).translation().z() + o_.l2_lift;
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
    if (l2_task) named.emplace_back("l2_height", Eigen::VectorXd::Constant(1, l2_height_));
    points.push_back(c.MakeViaPoint(duration * (k + 1) / vias.cols(), named));
  }
  final_target_ = vias.col(vias.cols() - 1).head(3);
  // The hold after the movement (hold_time) goes on towards the primitive's final mean, where
  // the optimised rollout ends (the final-target cost's goal), not towards the last via-point:
  // the optimiser may put that well beyond the goal so that the attractor arrives in time (on
  // Baxter 2 cm sideways), and L1, resting on L2 by then, would push L2 along the table. Only
  // for an L2 that stands in the world (with L2 in a hand the shipped bimanual chart's place
  // did not reach its targets in time after such a hold: it keeps the last via-point).
  const learning::Primitive& prim = r.primitive;
  if (o_.hold_time > 0 && prim.dim() == vias.rows() && l2_holder_ <= 0) {
    const Eigen::VectorXd goal = prim.mean.row(prim.steps() - 1).transpose();
    std::vector<std::pair<std::string, Eigen::VectorXd>> named;
    int o = 0;
    for (int i = 0; i < ntask; ++i) {
      const int d = c.tasks()[i]->dim();
      named.emplace_back(c.tasks()[i]->name(), goal.segment(o, d));
      o += d;
    }
    points.push_back(c.MakeViaPoint(duration + o_.hold_time, named));
    final_target_ = goal.head(3);
  }
  c.SetViaPoints(points);
  active_.session_c = &c;
  active_.moving = true;
  active_.holding = false;
  active_.move_start = world_->time();
  active_.duration = duration + o_.hold_time;
}

void Runner::RecordImitation() {
  // Task values at the measured state against μ_t, Σ_t at the normalised time.
  const learning::Primitive& p = s_.request.primitive;
  const int d = p.dim();
  const Controller& c = *active_.session_c;
  Eigen::VectorXd x(d);
  ForwardKinematics(model_, data_, q_meas_);
  int row = 0;
  for (int i = 0; row < d && i < static_cast<int>(c.tasks().size()); ++i) {
    Eigen::VectorXd v(c.tasks()[i]->dim());
    c.tasks()[i]->Value(model_, data_, s_.links.get(), v);
    for (int k = 0; k < v.size() && row < d; ++k) x[row++] = v[k];
  }
  const double duration = active_.duration - o_.hold_time;
  const double t = world_->time() - active_.move_start;
  const double sn = duration > 0 ? std::clamp(t / duration, 0.0, 1.0) : 1.0;
  Eigen::VectorXd mu(d);
  Eigen::MatrixXd sigma(d, d);
  s_.movement->imitation().statistics().At(sn, mu, sigma);
  const Eigen::VectorXd e = x - mu;
  const double m2 = e.dot(sigma.ldlt().solve(e));
  imit_t_.push_back(t);
  imit_x_.push_back(x);
  imit_mu_.push_back(mu);
  imit_sd_.push_back(sigma.diagonal().cwiseSqrt());
  imit_maha_.push_back(std::sqrt(std::max(0.0, m2)));
}

json Runner::ImitationJson() const {
  auto rows = [](const std::vector<Eigen::VectorXd>& v) {
    json a = json::array();
    for (const Eigen::VectorXd& x : v) a.push_back(std::vector<double>(x.data(), x.data() + x.size()));
    return a;
  };
  double mean = 0.0;
  for (double m : imit_maha_) mean += m;
  return {{"source", imitation_source_.empty() ? json(nullptr) : json(imitation_source_)},
          {"components", s_.components},
          {"t", imit_t_},
          {"x", rows(imit_x_)},
          {"mean", rows(imit_mu_)},
          {"std", rows(imit_sd_)},
          {"mahalanobis", imit_maha_},
          {"error", imit_maha_.empty() ? json(nullptr) : json(mean / static_cast<double>(imit_maha_.size()))}};
}

void Runner::StartPlace(const ChartNode& n) {
  // Put L2 down (the paper's bimanual experiment: L2 is got with the right hand and put on the
  // table): an L2 that a hand still holds goes back upright to where it was picked up (its
  // pose at the start, or where an experimenter moved it), first above it, then onto it, with
  // L1 kept where it is relative to L2.
  const MovementRequest& r = s_.request;
  const int l2_carrier = grasped_.count(l2_) && !released_.count(l2_) ? Carrier(l2_) : -1;
  active_.duration = n.duration < 0 ? o_.place_duration : n.duration;
  if (l2_ <= 0 || l2_carrier <= 0) {
    active_.done = true;  // nothing to put down
    active_.duration = 0.0;
    return;
  }
  auto c = std::make_unique<Controller>(model_, ExecutionControllerOptions(s_));
  c->AddSecondaryCost(LimitCostWithout(model_, grippers_));
  if (o_.null_space_collision && !s_.clearance_pairs.empty())
    c->AddSecondaryCost(std::make_shared<CollisionCost>(*s_.collision, r.margin, 1.0, s_.clearance_pairs));
  const std::string hn = model_.body(l2_carrier).name;
  std::vector<std::shared_ptr<const Task>> tasks;
  if (n.HasTask("hand_position"))
    tasks.push_back(std::make_shared<PositionTask>(hn + "_position", BodyRef::Of(l2_carrier), BodyRef::World(), BodyRef::World()));
  const Iso3 X_2H = world_->BodyPose(l2_).inverse() * world_->BodyPose(l2_carrier);
  const Iso3 X_WH = reference_pose_[l2_] * X_2H;  // the hand where L2 stands at its place
  std::shared_ptr<const Task> orientation;
  if (n.HasTask("hand_orientation"))
    tasks.push_back(orientation = HandOrientationTask(s_, l2_carrier, BodyRef::World(), X_WH.linear().col(2)));
  // L1 stays on L2: the movement's own L1-in-L2 task at the primitive's final mean, its
  // orientation task (if any) at its current value.
  const Controller& session_controller = *s_.problem->setup().controller;
  const bool l1_task = n.HasTask("l1_in_l2");
  if (l1_task) {
    const int imitated = std::min<int>(2, static_cast<int>(session_controller.tasks().size()));
    for (int i = 0; i < imitated; ++i) tasks.push_back(session_controller.tasks()[i]);
  }
  c->SetLinkedObjects(s_.links.get());
  c->SetTasks(tasks);
  c->Reset(q_meas_, world_->JointVelocities());
  const learning::Primitive& prim = r.primitive;
  const Eigen::VectorXd l1_goal = prim.mean.row(prim.steps() - 1).head(3).transpose();
  const Vec3 down = X_WH.translation() + o_.place_height * Vec3::UnitZ();
  const Vec3 above = X_WH.translation() + o_.place_lift * Vec3::UnitZ();
  const std::string l1_name = session_controller.tasks()[0]->name();
  auto targets = [&](const Vec3& p) {
    std::vector<std::pair<std::string, Eigen::VectorXd>> named;
    if (n.HasTask("hand_position")) named.emplace_back(hn + "_position", p);
    if (orientation) named.emplace_back(orientation->name(), HandOrientationTarget(*orientation, X_WH.linear()));
    if (l1_task) named.emplace_back(l1_name, l1_goal);
    return named;
  };
  const double D = active_.duration;
  c->SetViaPoints({c->MakeViaPoint(0.5 * D, targets(above)), c->MakeViaPoint(0.85 * D, targets(down))});
  active_.c = std::move(c);
}

void Runner::StartRetract(const ChartNode& n) {
  // Every hand that grasped goes back along its approach axis and up.
  active_.duration = n.duration < 0 ? o_.retract_duration : n.duration;
  if (grasps_.empty()) {
    active_.done = true;
    active_.duration = 0.0;
    return;
  }
  auto c = std::make_unique<Controller>(model_, ExecutionControllerOptions(s_));
  c->AddSecondaryCost(LimitCostWithout(model_, grippers_));
  std::vector<std::shared_ptr<const Task>> tasks;
  std::vector<std::pair<std::string, Eigen::VectorXd>> named, named_back;
  for (const auto& [object, carrier] : grasps_) {
    const std::string hn = model_.body(carrier).name;
    const Iso3 X = world_->BodyPose(carrier);
    const Vec3 back = X.translation() - o_.retract_distance * X.linear().col(2);
    if (n.HasTask("hand_position")) {
      tasks.push_back(std::make_shared<PositionTask>(hn + "_position", BodyRef::Of(carrier), BodyRef::World(), BodyRef::World()));
      named_back.emplace_back(hn + "_position", back);
      named.emplace_back(hn + "_position", Vec3(back + o_.retract_lift * Vec3::UnitZ()));
    }
    if (n.HasTask("hand_orientation")) {
      tasks.push_back(HandOrientationTask(s_, carrier, BodyRef::World(), X.linear().col(2)));
      named_back.emplace_back(tasks.back()->name(), HandOrientationTarget(*tasks.back(), X.linear()));
      named.emplace_back(tasks.back()->name(), HandOrientationTarget(*tasks.back(), X.linear()));
    }
  }
  c->SetTasks(tasks);
  c->Reset(q_meas_, world_->JointVelocities());
  // Straight back first (the fingers leave the object at the height they held it), then up.
  const double D = active_.duration;
  c->SetViaPoints({c->MakeViaPoint(0.5 * D, named_back), c->MakeViaPoint(0.9 * D, named)});
  active_.c = std::move(c);
}

void Runner::EnterLeaf(const ChartNode& n) {
  active_ = ActiveNode{};
  active_.node = &n;
  active_.entered = world_->time();
  const std::string& p = n.primitive;
  if (chart_.Imitation().optimise_on_entering == n.name && !request_sent_) {
    Predict(n);
    if (critical_ && !o_.confirm_critical) {
      Abort("critical prediction not confirmed (run with --yes to confirm): " +
            chart_events_.back()["why"].get<std::string>());
      return;
    }
  }
  if (p == "reach") {
    if (s_.request.have_q0) {  // the request starts with the objects in the hands
      active_.done = true;
      return;
    }
    if (walk_pending_ && n.via.front() == "lift") {  // the approach walks to the stance first
      StartWalk();
      active_.duration = walk_plan_.duration + ReachDuration(n);
      return;
    }
    active_.c = ReachController(n, &active_.targets, nullptr);
    active_.gaze = AddGaze(*active_.c);
    active_.duration = ReachDuration(n);
  } else if (p == "grasp") {
    Grasp(n);
    active_.done = true;
  } else if (p == "release") {
    Release(n);
    active_.done = true;
  } else if (p == "imitate") {
    if (!request_sent_) Predict(n);
    ImitationChoice choice;
    if (hooks_.imitation) {
      choice = hooks_.imitation(world_->time());
    } else {
      choice.via_points = *given_vias_;
      choice.source = "given";
    }
    if (choice.kind == ImitationChoice::Kind::kExecute) {
      StartImitation(choice);
    } else if (choice.kind == ImitationChoice::Kind::kHold) {
      active_.holding = true;
      Event({{"type", "holding"}, {"node", n.name}, {"why", choice.why}});
    } else {
      Abort(choice.why);
    }
  } else if (p == "place") {
    StartPlace(n);
    if (active_.c) active_.gaze = AddGaze(*active_.c);
  } else if (p == "retract") {
    StartRetract(n);
    if (active_.c) active_.gaze = AddGaze(*active_.c);
  } else if (p == "hold") {
    active_.duration = n.duration < 0 ? o_.settle_time : n.duration;
  } else if (p == "final") {
    final_node_ = n.name;
    finished_ = true;
  } else if (p == "abort") {
    Abort("the chart entered its abort node \"" + n.name + "\"");
    final_node_ = n.name;
  }
}

void Runner::StepActive() {
  ActiveNode& a = active_;
  const std::string& name = a.node->name;
  if (a.c) {
    if (a.walking && world_->time() + 1e-9 >= a.walk_end) EndWalk(*a.node);
    if (a.gaze) {  // the most salient object now
      last_gaze_target_ = GazeTarget();
      if (last_gaze_target_ != a.gaze->target()) a.gaze->set_target(last_gaze_target_);
    }
    if (a.targets) a.c->SetViaPointTargets(a.targets());  // follow the objects as they are now
    ControlStep(*a.c, name);
  } else if (a.moving) {
    ControlStep(*a.session_c, name);
    RecordImitation();
  } else if (a.holding) {
    HoldStep(name);
    stall_ += o_.control_dt;
    const ImitationChoice choice = hooks_.imitation(world_->time());
    if (choice.kind == ImitationChoice::Kind::kExecute) {
      Event({{"type", "holding_ended"}, {"node", name}, {"stall_s", stall_}});
      StartImitation(choice);
    } else if (choice.kind == ImitationChoice::Kind::kAbort) {
      Abort(choice.why);
    }
  } else {
    HoldStep(name);
  }
  if (hooks_.answer_ready && !answer_seen_ && hooks_.answer_ready()) {
    answer_seen_ = true;
    pending_.insert("answer");
    Event({{"type", "answer"}, {"node", name}});
  }
}

bool Runner::Fires(const ChartNode& n, const ChartTransition& t) {
  const double in_node = world_->time() - active_.entered;
  // A walking approach's timeouts count from the walk's end.
  if (t.event == "timeout") return !active_.walking && in_node - active_.walk_time + 1e-9 >= t.after;
  if (t.event == "target_reached") {
    const ChartNode& leaf = *active_.node;
    if (&n != &leaf) return false;  // a composite's own target: none
    if (active_.done) return true;
    if (leaf.primitive == "imitate") {
      if (!active_.moving) return false;
      // The movement's time (its duration and the hold time) is over and L1 is within the
      // tolerance of the last via-point's position in L2 (the task the primitive imitates; the
      // other components may be held off by contact with L2).
      if (world_->time() - active_.move_start + 1e-9 < active_.duration) return false;
      const Controller& c = *active_.session_c;
      ForwardKinematics(model_, data_, q_meas_);
      Eigen::VectorXd x(c.tasks()[0]->dim());
      c.tasks()[0]->Value(model_, data_, s_.links.get(), x);
      return (x.head(3) - final_target_).norm() <= t.tolerance;
    }
    if (in_node + 1e-9 < active_.duration) return false;
    return !active_.c || active_.c->Reached(t.tolerance);
  }
  if (t.event == "contact_begun" || t.event == "contact_ended") {
    const bool begin = t.event == "contact_begun";
    for (const sim::ContactEvent& e : new_contacts_) {
      if (e.begin != begin) continue;
      if (t.objects.empty()) {
        const int ba = model_.FindBody(e.a);
        if (e.kind.rfind("robot-", 0) == 0 || (ba > 0 && world_->IsGrasped(ba))) return true;
        continue;
      }
      auto name = [&](const std::string& x) { return x == "L1" || x == "L2" ? model_.body(Body(x)).name : x; };
      const std::string a = name(t.objects[0]), b = name(t.objects[1]);
      if ((e.a == a && e.b == b) || (e.a == b && e.b == a)) return true;
    }
    return false;
  }
  return pending_.count(t.event) > 0;
}

// ---- walking and gaze

std::string ProbeText(const Model& model, const ReachProbe& p, int l1) {
  char b[256];
  std::snprintf(b, sizeof b, "%s '%s' (the whole-body reach of '%s' with the base held ends %.3f m from it)",
                p.object == l1 ? "L1" : "L2", model.body(p.object).name.c_str(), model.body(p.hand).name.c_str(), p.error_m);
  return b;
}

void Runner::PlanWalk() {
  if (s_.request.have_q0) return;  // the objects start in the hands
  std::vector<std::pair<int, int>> pairs;
  const int hand1 = Carrier(l1_);
  if (hand1 > 0 && !model_.body(hand1).is_object) pairs.emplace_back(l1_, hand1);
  if (l2_ > 0) {
    const int hand2 = Carrier(l2_) > 0 ? Carrier(l2_) : hand1;
    if (hand2 > 0 && !model_.body(hand2).is_object) pairs.emplace_back(l2_, hand2);
  }
  if (pairs.empty()) return;
  const movement::Robot& robot = *s_.movement->spec().robot;
  std::vector<int> held = base_.coordinates;
  for (int i : robot.locked) held.push_back(i);
  for (const std::string& j : s_.request.lock) held.push_back(robot.Joint(j, "lock"));
  const std::vector<ReachProbe> probes = ProbeReach(model_, q_meas_, pairs, held, robot.joint_weights, o_.walk.reach_tolerance, o_.control_dt);
  json pj = json::array();
  std::string out;
  std::vector<Vec3> targets;
  for (const ReachProbe& p : probes) {
    pj.push_back({{"object", model_.body(p.object).name}, {"hand", model_.body(p.hand).name}, {"error_m", p.error_m}, {"in_reach", p.in_reach}});
    if (!p.in_reach) out += (out.empty() ? "" : "; ") + ProbeText(model_, p, l1_);
    targets.push_back(ObjectPose(p.object).translation());
  }
  if (out.empty()) return;  // in reach: no walk
  if (!o_.walk.enabled || !base_.can_walk()) {
    const std::string why = "out of reach at the start: " + out + ", and robot '" + robot.description.name +
                            "' cannot walk (" + (o_.walk.enabled ? base_why_ : std::string("walking is off")) + ")";
    Event({{"type", "out_of_reach"}, {"probes", pj}, {"can_walk", false}, {"why", why}});
    Abort(why);
    return;
  }
  walk_plan_ = PlanStance(model_, base_, q_meas_, targets, o_.walk.standoff, o_.walk.speed, o_.walk.turn_rate, o_.walk.settle);
  walk_pending_ = true;
  auto v3 = [](const Eigen::Vector3d& v) { return std::vector<double>{v.x(), v.y(), v.z()}; };
  walk_ = {{"from", v3(walk_plan_.from)}, {"to", v3(walk_plan_.to)}, {"reached", nullptr}, {"distance_m", walk_plan_.distance},
           {"walked_m", nullptr}, {"turn_rad", walk_plan_.turn}, {"planned_time_s", walk_plan_.duration},
           {"start_s", nullptr}, {"end_s", nullptr}, {"probes", pj}};
  Event({{"type", "out_of_reach"}, {"probes", pj}, {"can_walk", true}, {"why", "out of reach at the start: " + out + "; walking to the table first"}});
}

void Runner::StartWalk() {
  active_.c = WalkController(model_, base_, walk_plan_, q_meas_, qdot_meas_, ExecutionControllerOptions(), grippers_);
  active_.gaze = AddGaze(*active_.c);
  active_.walking = true;
  active_.walk_end = world_->time() + walk_plan_.duration;
  if (memory_) memory_->Freeze(true);  // object locations frozen in the world while walking
  walk_["start_s"] = world_->time();
  Event({{"type", "walk_started"}, {"node", active_.node->name}, {"from", walk_["from"]}, {"to", walk_["to"]},
         {"distance_m", walk_plan_.distance}, {"planned_time_s", walk_plan_.duration}, {"memory_frozen", memory_ != nullptr}});
}

void Runner::EndWalk(const ChartNode& n) {
  if (memory_) memory_->Freeze(false);
  const Eigen::Vector3d reached = BasePose(model_, base_, q_meas_);
  const double walked = (reached.head<2>() - walk_plan_.from.head<2>()).norm();
  walk_["reached"] = {reached.x(), reached.y(), reached.z()};
  walk_["walked_m"] = walked;
  walk_["end_s"] = world_->time();
  walk_pending_ = false;
  active_.walking = false;
  active_.walk_time = world_->time() - active_.entered;
  Event({{"type", "walk_ended"}, {"node", n.name}, {"walked_m", walked}, {"reached", walk_["reached"]},
         {"time_s", active_.walk_time}});
  // The node reaches from where the robot stands now, the base held there.
  hold_base_ = true;
  active_.c = ReachController(n, &active_.targets, nullptr);
  active_.gaze = AddGaze(*active_.c);
  active_.duration = active_.walk_time + ReachDuration(n);
}

ControllerOptions Runner::ReachOptions() const {
  ControllerOptions o = ExecutionControllerOptions(s_);  // the request's weights (its locked joints)
  if (hold_base_) {
    if (o.ik.weights.size() != model_.nq()) o.ik.weights = Eigen::VectorXd::Ones(model_.nq());
    for (int i : base_.coordinates) o.ik.weights[i] = movement::kLockedWeight;
  }
  return o;
}

GazeCost* Runner::AddGaze(Controller& c) {
  if (!o_.gaze.enabled || camera_body_ <= 0 || head_joints_.empty()) return nullptr;
  auto g = std::make_shared<GazeCost>(model_, camera_body_, keep_, o_.gaze.weight, o_.gaze.saturation);
  g->set_target(GazeTarget());
  c.AddSecondaryCost(g);
  return g.get();
}

int Runner::GazeTarget() const {
  if (!memory_) return l1_;
  // The most salient object the memory knows (furniture aside); L1 until it knows one.
  int best = 0;
  double top = -1.0;
  for (const MemoryEntry& e : memory_->entries()) {
    if (!e.known() || furniture_.count(e.body)) continue;
    const double v = memory_->saliency(e.body);
    if (v > top) top = v, best = e.body;
  }
  return best > 0 ? best : l1_;
}

void Runner::CountGaze() {
  if (!chart_running_ || camera_body_ <= 0) return;
  ++gaze_steps_;
  const Iso3 X_WC = world_->BodyPose(camera_body_);
  const motif::Body& b = model_.body(l1_);
  const Vec3 centre = world_->BodyPose(l1_) * (b.collisions.empty() ? Vec3(Vec3::Zero()) : Vec3(b.collisions[0].X_BG.translation()));
  const Vec3 v = X_WC.linear().transpose() * (centre - X_WC.translation());
  const double az = std::atan2(v.y(), v.x()), el = std::atan2(v.z(), std::hypot(v.x(), v.y()));
  const sim::CameraOptions& c = o_.perception.camera;
  if (v.x() > 0 && std::abs(az) * kRadToDeg <= 0.5 * c.horizontal_fov_deg && std::abs(el) * kRadToDeg <= 0.5 * c.vertical_fov_deg)
    ++in_view_steps_;
}

json Runner::GazeJson() const {
  if (camera_body_ <= 0) return nullptr;
  std::vector<std::string> joints;
  for (int i : head_joints_) joints.push_back(model_.coordinate(i).name);
  return {{"camera", model_.body(camera_body_).name},
          {"enabled", o_.gaze.enabled && !head_joints_.empty()},
          {"head_joints", joints},
          {"target", last_gaze_target_ > 0 ? json(model_.body(last_gaze_target_).name) : json(nullptr)},
          {"steps", gaze_steps_},
          {"l1_in_view_steps", in_view_steps_},
          {"l1_in_view_fraction", gaze_steps_ > 0 ? json(double(in_view_steps_) / double(gaze_steps_)) : json(nullptr)}};
}

json Runner::Run(const Eigen::MatrixXd& vias) {
  const MovementRequest& r = s_.request;
  given_vias_ = &vias;
  const auto wall_start = std::chrono::steady_clock::now();
  const double cpu_start = ThreadCpuSeconds();
  substeps_ = static_cast<int>(std::lround(o_.control_dt / o_.world.time_step));
  if (substeps_ < 1 || std::abs(substeps_ * o_.world.time_step - o_.control_dt) > 1e-12 || o_.control_dt > 0.01 + 1e-12)
    throw InputError("execute: control_dt must be a multiple of the physics step and at most 0.01 s (100 Hz), got " +
                     std::to_string(o_.control_dt));
  opt::MovementProblem& problem = *s_.problem;
  if (!hooks_.imitation && !look_only_ &&
      (vias.rows() != problem.via_point_dim() || vias.cols() != problem.num_via_points() || !vias.allFinite()))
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
  // The chart's hands must be the request's.
  {
    const bool l2_in_hand = l2_ > 0 && Carrier(l2_) > 0;
    const std::string req_hand = r.hand.empty() ? "left" : r.hand;
    if (chart_.hands.at("L1") != req_hand)
      throw InputError(chart_.source + ": \"hands\": L1 is grasped by \"" + chart_.hands.at("L1") +
                       "\" but the request's hand is \"" + req_hand + "\"");
    if (chart_.hands.count("L2") != (l2_in_hand ? 1u : 0u))
      throw InputError(chart_.source + (l2_in_hand ? ": \"hands\": no L2, but the request attaches L2 to a hand"
                                                   : ": \"hands\": L2 has a hand, but the request does not attach L2 to a hand"));
  }
  for (const SceneObject& o : r.scene.objects) {
    const int b = model_.BodyIndex(o.name);
    if (o.role == SceneRole::kObstacle || (o.role == SceneRole::kObject && b != l1_ && b != l2_ && !carried.count(b))) obstacles_.insert(b);
  }

  // Start: the scene as it is, the scene's q0 over the description's rest posture (as the
  // movement layer's start), or the request's q0 with L1 already held.
  Scene start_scene;
  start_scene.source = r.scene.source;
  start_scene.q0 = r.scene.q0;
  for (const auto& [j, v] : s_.movement->spec().robot->description.rest_posture) start_scene.q0.emplace(j, v);
  Eigen::VectorXd q0 = SceneStartConfiguration(model_, start_scene);
  if (r.have_q0)
    q0 = s_.q_start;
  else
    RestoreSceneSchema();
  world_ = std::make_unique<sim::World>(model_, r.scene, q0, o_.world);
  perturbed_.assign(o_.perturbations.size(), false);
  for (const Perturbation& p : o_.perturbations) model_.BodyIndex(p.object, "object to move");
  for (int b : world_->objects()) reference_pose_[b] = world_->BodyPose(b);
  tracked_.assign(model_.nq(), true);
  {  // walking and gaze: what the robot description says the robot has
    const movement::RobotDescription& d = s_.movement->spec().robot->description;
    base_ = FindPlanarBase(model_, d.base_joints, &base_why_);
    if (!d.head_camera.empty()) {
      camera_body_ = model_.BodyIndex(d.head_camera, "head camera");
      for (const movement::HandDescription& h : d.hands) keep_.push_back(model_.BodyIndex(h.grasp_frame, "grasp frame"));
      head_joints_ = GazeCost::HeadCoordinates(model_, camera_body_, keep_);
    }
  }
  for (const auto& [object, carrier] : grasps_) {
    const int h = HandLink(model_, carrier);
    for (int b : RobotSubtree(model_, h)) {
      world_->IgnoreContacts(b, object);
    }
  }
  q_meas_ = world_->JointPositions();
  qdot_meas_ = world_->JointVelocities();
  q_cmd_ = q_meas_;
  for (int g : grippers_) q_cmd_[g] = model_.coordinate(g).upper;
  world_->SetTargets(q_cmd_);
  Observe("start", q_cmd_);

  // Perception: look before the chart starts; the tutor's shakes; attention from the memory.
  if (o_.perception.enabled) {
    const PerceptionOptions& po = o_.perception;
    if (!(po.look_time >= 0.0) || !std::isfinite(po.look_time)) throw InputError("perception: look_time: expected a time >= 0 s");
    camera_ = std::make_unique<sim::HeadCamera>(model_, model_.BodyIndex(po.camera_body, "camera body"), po.camera);
    memory_ = std::make_unique<ObjectMemory>(model_, po.memory);
    for (int b : world_->objects()) scene_pose_[b] = world_->BodyPose(b);
    for (const SceneObject& so : r.scene.objects)
      if (so.role == SceneRole::kTable) furniture_.insert(model_.BodyIndex(so.name));
    json excited = json::array();
    for (const auto& [name, amount] : po.excite) {
      const int b = model_.BodyIndex(name, "object the tutor shakes");
      if (!model_.body(b).is_object) throw InputError("--tutor-shake: \"" + name + "\" is not an object of the scene");
      memory_->Excite(b, amount, 0.0);
      excited.push_back(name);
      Event({{"type", "tutor_shake"}, {"object", name}, {"saliency_added", amount}});
    }
    Perceive();
    // The look: the head pans once to each side and back (scan_amplitude · sin(2π t / look_time)
    // about its start), so objects beside the camera's field of view are seen too.
    const int pan = po.scan_joint.empty() ? -1 : model_.FindCoordinate(po.scan_joint);
    const double pan0 = pan >= 0 ? q_cmd_[pan] : 0.0;
    while (world_->time() + 1e-9 < po.look_time) {
      if (pan >= 0) {
        const double t = world_->time() + o_.control_dt;
        q_cmd_[pan] = std::clamp(pan0 + po.scan_amplitude * std::sin(2 * M_PI * std::min(1.0, t / po.look_time)),
                                 model_.coordinate(pan).lower, model_.coordinate(pan).upper);
      }
      HoldStep("look");
    }
    if (pan >= 0) q_cmd_[pan] = pan0;
    if (world_->time() > 1e-9) phases_.push_back({"look", 0.0, world_->time()});
    LinkedObjects attention(2, 0.1, 0.05);  // the movement layer's attention rules
    attention.Update(model_, memory_->Saliency(model_.num_bodies()));
    const int a1 = attention.body(0), a2 = attention.body(1);
    auto nm = [&](int b) { return b > 0 ? json(model_.body(b).name) : json(nullptr); };
    json sal = json::object();
    for (const MemoryEntry& e : memory_->entries()) sal[e.name] = memory_->saliency(e.body);
    attention_ = {{"L1", nm(a1)}, {"L2", nm(a2)}, {"saliency", sal}, {"excited", excited}};
    Event({{"type", "attention"}, {"L1", nm(a1)}, {"L2", nm(a2)}, {"saliency", sal}});
    if (look_only_) return attention_;
    if (a1 != l1_ || a2 != l2_)
      Abort("the memory's attention binds L1 " + nm(a1).dump() + ", L2 " + nm(a2).dump() + " but the request binds " +
            model_.body(l1_).name + ", " + (l2_ > 0 ? model_.body(l2_).name : std::string("none")));
  }

  // Out of reach at the start: walk first, or (no planar base) stop here saying why.
  if (!finished_) PlanWalk();
  // Run the chart.
  chart_running_ = true;
  if (!finished_) Enter(chart_.initial);
  int instant = 0;  // transitions without a control step in between
  while (!finished_) {
    if (world_->time() > o_.max_sim_time) {
      Abort("the chart did not end within " + std::to_string(o_.max_sim_time) + " s");
      break;
    }
    // Instant nodes (grasp, release; a reach with the objects already in the hands) hand over
    // without a control step when a transition takes their event.
    if (!active_.done || instant > 100) {
      instant = 0;
      StepActive();
    } else {
      ++instant;
    }
    if (finished_) break;
    // Contacts of the robot or a carried object are logged as chart events.
    for (const sim::ContactEvent& e : new_contacts_) {
      const int ba = model_.FindBody(e.a), bb = model_.FindBody(e.b);
      const bool robot_side = e.kind.rfind("robot-", 0) == 0 || (ba > 0 && world_->IsGrasped(ba)) ||
                              (bb > 0 && world_->IsGrasped(bb));
      if (robot_side)
        Event({{"type", e.begin ? "contact_begun" : "contact_ended"}, {"node", active_.node->name}, {"a", e.a},
               {"b", e.b}, {"kind", e.kind}});
    }
    // Transitions: the active leaf's first, then its composites'.
    const ChartTransition* fire = nullptr;
    for (const ChartNode* n = active_.node; n && !fire; n = n->parent.empty() ? nullptr : &chart_.node(n->parent))
      for (const ChartTransition& t : n->transitions)
        if (Fires(*n, t)) {
          fire = &t;
          break;
        }
    if (fire) {
      if (fire->event == "target_reached" || fire->event == "timeout")
        Event({{"type", fire->event}, {"node", active_.node->name}});
      if (active_.node->primitive == "reach" && active_.node->via.back() == "grasp")  // onto the grasp frame
        for (const std::string& o : active_.node->objects) {
          const int b = Body(o), carrier = Carrier(b);
          const Iso3 X_WG = world_->BodyPose(b) * *model_.body(b).X_BGrasp;
          reach_error_ = std::max(reach_error_, (world_->BodyPose(carrier).translation() - X_WG.translation()).norm());
        }
      Enter(fire->to);
    } else {
      new_contacts_.clear();
      pending_.erase("contact_begun");
      pending_.erase("contact_ended");
    }
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  const double cpu = ThreadCpuSeconds() - cpu_start;
  const double reach_error = reach_error_;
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
  if (!abort_why_.empty()) why += "aborted: " + abort_why_ + "; ";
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
               {"perception", memory_ ? PerceptionJson() : json(nullptr)},
               {"walk", walk_},
               {"gaze", GazeJson()},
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
               {"chart", chart_.name},
               {"final_node", final_node_},
               {"chart_events", chart_events_},
               {"stall_s", stall_},
               {"imitation", ImitationJson()},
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
               {"chart", chart_.name},
               {"final_node", final_node_},
               {"chart_events", chart_events_},
               {"stall_s", stall_},
               {"imitation", ImitationJson()},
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

namespace {
std::string ChartNameOf(const MovementSession& session) {
  // L2 in a hand: the request attaches the second most salient object (L2) to a hand.
  const int l2 = session.links->body(1);
  for (const auto& [b, p] : session.attach)
    if (b == l2 && l2 > 0 && !session.model->body(p).is_object) return "bimanual";
  return session.request.hand.empty() ? "left" : session.request.hand;
}
}  // namespace

std::string DefaultChartName(const MovementRequest& request) { return ChartNameOf(*BuildSession(request)); }

json ExecuteChart(const MovementRequest& request, const StateChart& chart, const Eigen::MatrixXd& via_points,
                  const ExecuteOptions& options, const ChartHooks& hooks, json* record) {
  auto session = BuildSession(request);
  if (options.perception.enabled) {
    // The look (deterministic: the same world, camera seed and shakes as the run below) binds
    // the linked objects from the memory; a different binding than the request's rebinds it.
    json look;
    {
      auto probe = BuildSession(request);
      const ChartHooks no_hooks;  // the Runner keeps a reference: it must outlive the look
      Runner looker(*probe, options, nullptr, chart, no_hooks, true);
      look = looker.Run(via_points);
    }
    const std::string l1 = session->model->body(session->links->body(0)).name;
    const std::string l2 = session->links->body(1) > 0 ? session->model->body(session->links->body(1)).name : "";
    if (look["L1"] != json(l1) || (look["L2"].is_string() ? look["L2"].get<std::string>() : "") != l2) {
      MovementRequest rebound = request;
      for (SceneObject& so : rebound.scene.objects)
        if (look["saliency"].contains(so.name)) so.saliency = look["saliency"][so.name].get<double>();
      session = BuildSession(rebound);
    }
  }
  Runner runner(*session, options, record, chart, hooks);
  return runner.Run(via_points);
}

json ExecuteRequest(const MovementRequest& request, const Eigen::MatrixXd& via_points, const ExecuteOptions& options,
                    json* record) {
  auto session = BuildSession(request);
  const StateChart chart = LoadChart(ShippedChartPath(ChartNameOf(*session)));
  const ChartHooks hooks;
  Runner runner(*session, options, record, chart, hooks);
  return runner.Run(via_points);
}

int ExecuteExitStatus(const json& outcome) {
  if (outcome.value("status", "") == opt::SolveStatusName(opt::SolveStatus::kInvalidInput)) return 2;
  return outcome.value("success", false) ? 0 : 1;
}

}  // namespace motif
