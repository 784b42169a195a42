#include "service/walking.h"

#include "model/error.h"
#include "model/kinematics.h"
#include "model/linked_objects.h"
#include "model/tasks.h"
#include "service/movement_request.h"
#include "solver/secondary_cost.h"

#include <algorithm>
#include <cmath>

namespace motif {
namespace {

std::string Num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

ControllerOptions ProbeOptions(const Eigen::VectorXd& weights) {
  ControllerOptions o;  // as the execution's controllers (service/execute.cc)
  o.ik.damping = 1e-4;
  o.ik.null_space_gain = 1.0;
  o.ik.weights = weights;
  return o;
}

}  // namespace

PlanarBase FindPlanarBase(const Model& model, const std::vector<std::string>& base_joints, std::string* why) {
  PlanarBase base;
  auto fail = [&](const std::string& w) {
    if (why) *why = w;
    PlanarBase none;
    none.coordinates = base.coordinates;
    return none;
  };
  if (base_joints.empty()) return fail("the robot description names no base joints");
  Data d(model);
  ForwardKinematics(model, d, Eigen::VectorXd::Zero(model.nq()));
  std::vector<int> bodies;
  for (const std::string& name : base_joints) {
    const int i = model.CoordinateIndex(name);
    base.coordinates.push_back(i);
    const int b = model.coordinate(i).body;
    bodies.push_back(b);
    const Body& body = model.body(b);
    const Iso3 X_WP = body.parent >= 0 ? d.X_WB[body.parent] : Iso3::Identity();
    const Vec3 a = X_WP.linear() * body.joint.X_PJ.linear() * body.joint.axis;
    if (body.joint.type == JointType::kPrismatic && std::abs(a.x()) > 0.999) {
      base.x = i, base.sx = a.x() > 0 ? 1 : -1;
    } else if (body.joint.type == JointType::kPrismatic && std::abs(a.y()) > 0.999) {
      base.y = i, base.sy = a.y() > 0 ? 1 : -1;
    } else if ((body.joint.type == JointType::kRevolute || body.joint.type == JointType::kContinuous) && std::abs(a.z()) > 0.999) {
      base.yaw = i, base.syaw = a.z() > 0 ? 1 : -1;
    } else {
      return fail("base joint '" + name + "' is neither a translation along the world's x or y nor a turn about z");
    }
  }
  if (base.x < 0 || base.y < 0 || base.yaw < 0) return fail("the base joints are not x, y and yaw of a planar base");
  // The base body: the deepest base joint's; the yaw must come last (the translations' axes
  // would turn with it otherwise).
  const int last = *std::max_element(bodies.begin(), bodies.end(), [&](int a, int b) { return a != b && model.IsAncestor(a, b); });
  for (int b : bodies)
    if (!model.IsAncestor(b, last)) return fail("the base joints are not one chain");
  if (model.coordinate(base.yaw).body != last) return fail("the base's yaw joint is not the last of its chain");
  base.body = last;
  return base;
}

Eigen::Vector3d BasePose(const Model& model, const PlanarBase& base, const Eigen::VectorXd& q) {
  if (!base.can_walk()) return Eigen::Vector3d::Zero();
  Data d(model);
  ForwardKinematics(model, d, q);
  const Iso3& X = d.X_WB[base.body];
  return {X.translation().x(), X.translation().y(), std::atan2(X.linear()(1, 0), X.linear()(0, 0))};
}

std::vector<ReachProbe> ProbeReach(const Model& model, const Eigen::VectorXd& q, const std::vector<std::pair<int, int>>& object_hand,
                                   const std::vector<int>& held, const Eigen::VectorXd& weights, double tolerance, double dt) {
  Eigen::VectorXd w = weights.size() == model.nq() ? weights : Eigen::VectorXd::Ones(model.nq());
  for (int i : held) w[i] = 1e8;
  Data d(model);
  ForwardKinematics(model, d, q);
  std::vector<ReachProbe> out;
  const int steps = static_cast<int>(std::lround(kProbeDuration / dt));
  for (const auto& [object, hand] : object_hand) {
    const Body& ob = model.body(object);
    const Vec3 goal = ob.X_BGrasp ? Vec3((d.X_WB[object] * *ob.X_BGrasp).translation()) : Vec3(d.X_WB[object].translation());
    Controller c(model, ProbeOptions(w));
    auto limits = std::make_shared<JointLimitCost>(model);
    for (int i = 0; i < model.nq(); ++i)
      if (w[i] >= 1e6) limits->Exclude(i);  // held: no null-space push against the hold
    c.AddSecondaryCost(limits);
    c.SetTasks({std::make_shared<PositionTask>("probe", BodyRef::Of(hand), BodyRef::World(), BodyRef::World())});
    c.Reset(q);
    c.SetViaPoints({c.MakeViaPoint(kProbeViaTime, {{"probe", goal}})});
    Eigen::VectorXd qk = q;
    for (int k = 0; k < steps; ++k) qk = c.Step(dt);
    Data e(model);
    ForwardKinematics(model, e, qk);
    ReachProbe p;
    p.object = object;
    p.hand = hand;
    p.error_m = (e.X_WB[hand].translation() - goal).norm();
    p.in_reach = p.error_m <= tolerance;
    out.push_back(p);
  }
  return out;
}

WalkPlan PlanStance(const Model& model, const PlanarBase& base, const Eigen::VectorXd& q, const std::vector<Vec3>& targets,
                    double standoff, double speed, double turn_rate, double settle) {
  if (!base.can_walk()) throw InputError("walk: the robot has no planar base");
  if (targets.empty()) throw InputError("walk: no objects to walk to");
  if (!(speed > 0) || !(turn_rate > 0) || !(standoff >= 0) || !(settle >= 0))
    throw InputError("walk: expected speed and turn rate > 0, standoff and settle >= 0");
  WalkPlan p;
  p.from = BasePose(model, base, q);
  Eigen::Vector2d m = Eigen::Vector2d::Zero();
  for (const Vec3& t : targets) m += t.head<2>();
  m /= static_cast<double>(targets.size());
  const Eigen::Vector2d here = p.from.head<2>();
  const Eigen::Vector2d heading(std::cos(p.from.z()), std::sin(p.from.z()));
  const Eigen::Vector2d d = m - here;
  const double along = heading.dot(d), across = heading.x() * d.y() - heading.y() * d.x();
  Eigen::Vector2d stand;
  if (std::abs(std::atan2(across, along)) <= kMaxStanceBearing) {
    // Ahead: straight on along the heading until m is `standoff` ahead (the side offset kept).
    stand = here + (along - standoff) * heading;
    p.to << stand.x(), stand.y(), p.from.z();
  } else {
    const Eigen::Vector2d f = d.normalized();  // turn to face m
    stand = m - standoff * f;
    p.to << stand.x(), stand.y(), std::atan2(f.y(), f.x());
  }
  const double dyaw = WrapAngle(p.to.z() - p.from.z());
  p.q_from << q[base.x], q[base.y], q[base.yaw];
  p.q_to << q[base.x] + base.sx * (stand.x() - here.x()), q[base.y] + base.sy * (stand.y() - here.y()), q[base.yaw] + base.syaw * dyaw;
  const int coords[3] = {base.x, base.y, base.yaw};
  for (int k = 0; k < 3; ++k) {
    const Coordinate& c = model.coordinate(coords[k]);
    if (c.type != JointType::kContinuous) p.q_to[k] = std::clamp(p.q_to[k], c.lower, c.upper);
  }
  p.distance = (stand - here).norm();
  p.turn = std::abs(dyaw);
  p.walk_time = std::max({0.5, p.distance / speed, p.turn / turn_rate});
  p.duration = p.walk_time + settle;
  return p;
}

std::unique_ptr<Controller> WalkController(const Model& model, const PlanarBase& base, const WalkPlan& plan,
                                           const Eigen::VectorXd& q, const Eigen::VectorXd& qdot,
                                           const ControllerOptions& options, const std::vector<int>& unlimited) {
  auto c = std::make_unique<Controller>(model, options);
  auto limits = std::make_shared<JointLimitCost>(model);
  for (int i : unlimited) limits->Exclude(i);
  c->AddSecondaryCost(limits);
  c->SetTasks({std::make_shared<JointTask>("base", std::vector<int>{base.x, base.y, base.yaw}, model)});
  c->Reset(q, qdot);
  // A minimum-jerk path s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, a via-point every 0.1 s; the stance held to the end.
  const int n = std::max(1, static_cast<int>(std::ceil(plan.walk_time / 0.1)));
  std::vector<ViaPoint> points;
  for (int k = 1; k <= n; ++k) {
    const double tau = static_cast<double>(k) / n;
    const double s = tau * tau * tau * (10 - 15 * tau + 6 * tau * tau);
    const Eigen::VectorXd target = plan.q_from + s * (plan.q_to - plan.q_from);
    points.push_back(c->MakeViaPoint(tau * plan.walk_time, {{"base", target}}));
  }
  if (plan.duration > plan.walk_time + 1e-9) points.push_back(c->MakeViaPoint(plan.duration, {{"base", Eigen::VectorXd(plan.q_to)}}));
  c->SetViaPoints(points);
  return c;
}

void MoveRobotBack(MovementRequest& request, double distance) {
  if (!std::isfinite(distance) || distance < 0)
    throw InputError("--start-distance: expected a distance >= 0 m, got " + Num(distance));
  if (distance == 0) return;
  const auto robot = SharedRobot(request.robot);
  const Model& model = robot->model;
  const PlanarBase base = FindPlanarBase(model, robot->description.base_joints);
  Scene& scene = request.scene;
  if (!base.can_walk()) {
    // A fixed base: the world moves away instead (the robot faces the world's x).
    for (SceneObject& o : scene.objects)
      if (o.parent == "world") o.X_PO.translation() += distance * Vec3::UnitX();
    return;
  }
  Scene start;
  start.source = scene.source;
  start.q0 = scene.q0;
  for (const auto& [j, v] : robot->description.rest_posture) start.q0.emplace(j, v);
  Eigen::VectorXd q = SceneStartConfiguration(model, start);
  const double yaw = BasePose(model, base, q).z();
  q[base.x] -= base.sx * distance * std::cos(yaw);
  q[base.y] -= base.sy * distance * std::sin(yaw);
  for (int i : {base.x, base.y}) {
    const Coordinate& c = model.coordinate(i);
    if (q[i] < c.lower || q[i] > c.upper)
      throw InputError("--start-distance: " + Num(distance) + " m puts base joint '" + c.name + "' at " + Num(q[i]) +
                       ", outside its limits [" + Num(c.lower) + ", " + Num(c.upper) + "]");
    scene.q0[c.name] = q[i];
  }
}

std::string OutOfReachWithoutBase(const MovementRequest& request, double tolerance) {
  const auto robot = SharedRobot(request.robot);
  std::string why_base;
  const PlanarBase base = FindPlanarBase(robot->model, robot->description.base_joints, &why_base);
  if (base.can_walk()) return "";
  Model model = robot->model;
  AddScene(model, request.scene);
  LinkedObjects links(2, 0.1, 0.05);  // the movement layer's attention rules
  links.Update(model);
  const int l1 = links.body(0), l2 = links.body(1);
  if (l1 <= 0) return "";  // BuildSession names it
  const std::string hand_name = request.hand.empty() && !robot->description.hands.empty() ? robot->description.hands.front().name
                                                                                         : request.hand;
  const int hand1 = robot->HandBody(hand_name);
  std::vector<std::pair<int, int>> pairs{{l1, hand1}};
  if (l2 > 0) {
    int hand2 = hand1;
    for (const auto& [body, parent] : request.attach)
      if (model.FindBody(body) == l2 && robot->description.FindHand(parent)) hand2 = robot->HandBody(parent);
    pairs.emplace_back(l2, hand2);
  }
  Scene start;
  start.source = request.scene.source;
  start.q0 = request.scene.q0;
  for (const auto& [j, v] : robot->description.rest_posture) start.q0.emplace(j, v);
  const Eigen::VectorXd q = SceneStartConfiguration(model, start);
  std::vector<int> held = base.coordinates;
  for (int i : robot->locked) held.push_back(i);
  for (const std::string& j : request.lock) held.push_back(robot->Joint(j, "lock"));
  std::string out;
  for (const ReachProbe& p : ProbeReach(model, q, pairs, held, robot->joint_weights, tolerance)) {
    if (p.in_reach) continue;
    char b[256];
    std::snprintf(b, sizeof b, "%s '%s' (the whole-body reach of '%s' ends %.3f m from it)", p.object == l1 ? "L1" : "L2",
                  model.body(p.object).name.c_str(), model.body(p.hand).name.c_str(), p.error_m);
    out += (out.empty() ? "" : "; ") + std::string(b);
  }
  if (out.empty()) return "";
  return "out of reach at the start: " + out + ", and robot '" + robot->description.name + "' cannot walk (" + why_base + ")";
}

}  // namespace motif
