#include "service/movement_request.h"

#include "model/body_schema.h"
#include "model/error.h"
#include "model/json_input.h"
#include "model/kinematics.h"
#include "solver/optim/adjoint.h"
#include "solver/secondary_cost.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace motif {
namespace {

using nlohmann::json;

std::string Where(const std::string& source, const std::string& field) { return source + ": \"" + field + "\""; }

std::string Describe(const json& v) {
  std::string s = v.dump();
  return s.size() > 40 ? s.substr(0, 37) + "..." : s;
}

double Number(const json& j, const std::string& key, const std::string& source, double fallback, double lo, double hi,
              const char* expect) {
  if (!j.contains(key)) return fallback;
  const json& v = j.at(key);
  if (!v.is_number()) throw InputError(Where(source, key) + ": expected a number " + expect + ", got " + Describe(v));
  const double x = v.get<double>();
  if (!std::isfinite(x) || x < lo || x > hi)
    throw InputError(Where(source, key) + ": expected a number " + expect + ", got " + Describe(v));
  return x;
}

long long Integer(const json& j, const std::string& key, const std::string& source, long long fallback, long long lo,
                  long long hi) {
  if (!j.contains(key)) return fallback;
  const json& v = j.at(key);
  if (!v.is_number_integer() || v.get<long long>() < lo || v.get<long long>() > hi)
    throw InputError(Where(source, key) + ": expected an integer in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "], got " + Describe(v));
  return v.get<long long>();
}

std::string Text(const json& j, const std::string& key, const std::string& source, const std::string& fallback) {
  if (!j.contains(key)) return fallback;
  const json& v = j.at(key);
  if (!v.is_string()) throw InputError(Where(source, key) + ": expected a string, got " + Describe(v));
  return v.get<std::string>();
}

void CheckKeys(const json& j, const std::set<std::string>& allowed, const std::string& source) {
  for (auto it = j.begin(); it != j.end(); ++it)
    if (!allowed.count(it.key())) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw InputError(source + ": unknown field \"" + it.key() + "\" (expected " + list + ")");
    }
}

std::string Resolve(const std::string& path, const std::string& base_dir) {
  if (path.empty() || std::filesystem::path(path).is_absolute()) return path;
  return (std::filesystem::path(base_dir) / path).lexically_normal().string();
}

// Rows of the primitive's task space that are angles (wrapped differences).
std::vector<bool> WrapFlags(const learning::Primitive& p) {
  std::vector<bool> wrap(p.dim(), false);
  if (p.task.polar && p.dim() == 5) wrap[4] = true;
  return wrap;
}

opt::TaskStatistics Statistics(const learning::Primitive& p) {
  opt::TaskStatistics s;
  s.time = p.time;
  s.mean = p.mean;
  s.covariance = p.covariance;
  s.wrap = WrapFlags(p);
  return s;
}

Vec3 Axis(int axis) { return axis == 0 ? Vec3::UnitX() : axis == 1 ? Vec3::UnitY() : Vec3::UnitZ(); }

// The imitated task descriptors: L1 in L2 (position, and the polar angles of L1's axis).
std::vector<std::shared_ptr<const Task>> ImitatedTasks(const learning::Primitive& p) {
  const BodyRef l1 = BodyRef::Linked(0);
  const BodyRef l2 = p.task.l2.empty() ? BodyRef::World() : BodyRef::Linked(1);
  std::vector<std::shared_ptr<const Task>> tasks;
  tasks.push_back(std::make_shared<PositionTask>("L1_in_L2", l1, l2, l2, "xyz"));
  if (p.task.polar) tasks.push_back(std::make_shared<PolarTask>("L1_axis_in_L2", l1, l2, Axis(p.task.axis)));
  return tasks;
}

ControllerOptions MovementControllerOptions() {
  ControllerOptions o;
  o.ik.damping = 1e-4;
  o.ik.null_space_gain = 1.0;
  return o;
}

// The preparatory reach of the paper's action sequences: the grasp frame of every hand onto
// the grasp frame of the object it will hold, all at once. Returns the largest residual
// position error (m).
double PrepareGrasps(const Model& model, const std::vector<std::pair<int, int>>& hand_object, double dt,
                     Eigen::VectorXd& q) {
  Data data(model);
  ForwardKinematics(model, data, q);
  std::vector<std::shared_ptr<const Task>> tasks;
  std::vector<std::pair<std::string, Eigen::VectorXd>> targets;
  std::vector<std::pair<int, Vec3>> goals;
  for (const auto& [hand, object] : hand_object) {
    const Body& ob = model.body(object);
    if (!ob.X_BGrasp)
      throw InputError("object '" + ob.name + "' has no grasp frame, so the start cannot be prepared; give \"q0\"");
    const Iso3 X_WG = data.X_WB[object] * *ob.X_BGrasp;
    const std::string hn = model.body(hand).name;
    tasks.push_back(std::make_shared<PositionTask>(hn + "_position", BodyRef::Of(hand), BodyRef::World(), BodyRef::World()));
    tasks.push_back(std::make_shared<EulerTask>(hn + "_orientation", BodyRef::Of(hand), BodyRef::World()));
    targets.emplace_back(hn + "_position", X_WG.translation());
    targets.emplace_back(hn + "_orientation", EulerTask::FromRotation(X_WG.linear()));
    goals.emplace_back(hand, X_WG.translation());
  }
  Controller c(model, MovementControllerOptions());
  c.AddSecondaryCost(std::make_shared<JointLimitCost>(model));
  c.SetTasks(tasks);
  c.Reset(q);
  c.SetViaPoints({c.MakeViaPoint(2.0, targets)});
  RolloutOptions ro;
  ro.dt = dt;
  ro.steps = static_cast<int>(std::lround(2.5 / dt));
  ro.record = false;
  const RolloutResult r = Rollout(c, q, ro);
  q = r.q.col(r.steps);
  ForwardKinematics(model, data, q);
  double err = 0.0;
  for (const auto& [hand, goal] : goals) err = std::max(err, (data.X_WB[hand].translation() - goal).norm());
  return err;
}

json Matrix(const Eigen::MatrixXd& m, bool by_columns) {
  json out = json::array();
  if (by_columns) {
    for (int c = 0; c < m.cols(); ++c) out.push_back(std::vector<double>(m.col(c).data(), m.col(c).data() + m.rows()));
  } else {
    for (int r = 0; r < m.rows(); ++r) {
      Eigen::VectorXd row = m.row(r).transpose();
      out.push_back(std::vector<double>(row.data(), row.data() + row.size()));
    }
  }
  return out;
}

json Finite(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

}  // namespace

MovementRequest ParseRequest(const json& j, const std::string& source, const std::string& base_dir) {
  if (!j.is_object()) throw InputError(source + ": expected a JSON object");
  CheckKeys(j,
            {"name", "robot", "scene", "primitive", "hand", "q0", "attach", "viapoints", "duration", "dt", "weights",
             "margin", "clearance", "collision", "bounds", "solver", "seed"},
            source);
  MovementRequest r;
  r.source = source;
  r.name = Text(j, "name", source, std::filesystem::path(source).stem().string());
  r.robot = j.contains("robot") ? Resolve(Text(j, "robot", source, ""), base_dir) : DefaultRobotPath();

  if (!j.contains("scene")) throw InputError(Where(source, "scene") + ": required (a scene file or an inline scene)");
  if (j["scene"].is_string())
    r.scene = LoadScene(Resolve(j["scene"].get<std::string>(), base_dir));
  else if (j["scene"].is_object())
    r.scene = ParseScene(j["scene"].dump(), source + ": \"scene\"");
  else
    throw InputError(Where(source, "scene") + ": expected a file name or a scene object");

  if (!j.contains("primitive")) throw InputError(Where(source, "primitive") + ": required (a file or an inline primitive)");
  if (j["primitive"].is_string())
    r.primitive = learning::LoadPrimitive(Resolve(j["primitive"].get<std::string>(), base_dir));
  else if (j["primitive"].is_object())
    r.primitive = learning::ParsePrimitive(j["primitive"].dump(), source + ": \"primitive\"");
  else
    throw InputError(Where(source, "primitive") + ": expected a file name or a primitive object");

  const std::string hand = Text(j, "hand", source, "left");
  r.hand = hand == "left" ? "left_grasp" : hand == "right" ? "right_grasp" : hand;

  if (j.contains("q0")) {
    if (!j["q0"].is_object()) throw InputError(Where(source, "q0") + ": expected {joint: value}");
    r.have_q0 = true;
    for (auto it = j["q0"].begin(); it != j["q0"].end(); ++it) {
      if (!it->is_number() || !std::isfinite(it->get<double>()))
        throw InputError(Where(source, "q0") + ": joint '" + it.key() + "': expected a finite number, got " +
                         Describe(*it));
      r.q0[it.key()] = it->get<double>();
    }
  }
  if (j.contains("attach")) {
    if (!j["attach"].is_object()) throw InputError(Where(source, "attach") + ": expected {body: parent}");
    for (auto it = j["attach"].begin(); it != j["attach"].end(); ++it) {
      if (!it->is_string())
        throw InputError(Where(source, "attach") + ": '" + it.key() + "': expected a parent body name");
      r.attach.emplace_back(it.key(), it->get<std::string>());
    }
  }
  r.viapoints = static_cast<int>(Integer(j, "viapoints", source, 4, 1, 50));
  r.duration = Number(j, "duration", source, r.primitive.duration, 1e-3, 600, "in (0, 600] s");
  r.dt = Number(j, "dt", source, 0.01, 1e-4, 0.1, "in [0.0001, 0.1] s");
  if (r.duration / r.dt > 100000) throw InputError(source + ": duration/dt gives more than 100000 steps");
  if (j.contains("weights")) {
    const json& w = j["weights"];
    const std::string ws = source + ": \"weights\"";
    if (!w.is_object()) throw InputError(ws + ": expected an object of numbers");
    CheckKeys(w, {"imitation", "collision", "joint_limits", "final_target", "smoothness"}, ws);
    r.w_imitation = Number(w, "imitation", ws, r.w_imitation, 0, 1e12, ">= 0");
    r.w_collision = Number(w, "collision", ws, r.w_collision, 0, 1e12, ">= 0");
    r.w_joint_limits = Number(w, "joint_limits", ws, r.w_joint_limits, 0, 1e12, ">= 0");
    r.w_final = Number(w, "final_target", ws, r.w_final, 0, 1e12, ">= 0");
    r.w_smoothness = Number(w, "smoothness", ws, r.w_smoothness, 0, 1e12, ">= 0");
  }
  r.margin = Number(j, "margin", source, r.margin, 1e-4, 1.0, "in (0, 1] m");
  r.clearance = Number(j, "clearance", source, r.clearance, 0, 1.0, "in [0, 1] m");
  r.collision = Text(j, "collision", source, r.collision);
  if (r.collision != "obstacles" && r.collision != "environment" && r.collision != "all")
    throw InputError(Where(source, "collision") + ": expected \"obstacles\", \"environment\" or \"all\", got \"" +
                     r.collision + "\"");
  if (j.contains("bounds")) {
    const json& b = j["bounds"];
    const std::string bs = source + ": \"bounds\"";
    if (!b.is_object()) throw InputError(bs + ": expected {\"position\": m, \"angle\": rad}");
    CheckKeys(b, {"position", "angle"}, bs);
    r.bound_position = Number(b, "position", bs, r.bound_position, 0, 10, "in [0, 10] m");
    r.bound_angle = Number(b, "angle", bs, r.bound_angle, 0, 2 * M_PI, "in [0, 2π] rad");
  }
  r.solver.max_iterations = 100;
  r.solver.time_limit = 30;
  r.solver.tolerance = 1e-6;
  if (j.contains("solver")) {
    const json& s = j["solver"];
    const std::string ss = source + ": \"solver\"";
    if (!s.is_object()) throw InputError(ss + ": expected an object");
    CheckKeys(s, {"name", "max_iterations", "time_limit", "tolerance", "gradient", "options"}, ss);
    r.solver.name = opt::CanonicalBackendName(Text(s, "name", ss, "ipopt"));
    r.solver.max_iterations = static_cast<int>(Integer(s, "max_iterations", ss, 100, 1, 1000000));
    r.solver.time_limit = Number(s, "time_limit", ss, 30, 0, 86400, "in [0, 86400] s");
    r.solver.tolerance = Number(s, "tolerance", ss, 1e-6, 1e-14, 1, "in [1e-14, 1]");
    const std::string g = Text(s, "gradient", ss, "adjoint");
    if (g == "adjoint")
      r.gradient = opt::GradientMode::kAdjoint;
    else if (g == "finite-difference")
      r.gradient = opt::GradientMode::kFiniteDifference;
    else
      throw InputError(Where(ss, "gradient") + ": expected \"adjoint\" or \"finite-difference\", got \"" + g + "\"");
    if (s.contains("options")) {
      if (!s["options"].is_object()) throw InputError(Where(ss, "options") + ": expected an object");
      for (auto it = s["options"].begin(); it != s["options"].end(); ++it)
        r.solver.extra[it.key()] = it->is_string() ? it->get<std::string>() : it->dump();
    }
  }
  r.seed = Integer(j, "seed", source, 0, std::numeric_limits<long long>::min(), std::numeric_limits<long long>::max());
  return r;
}

void UseBackend(MovementRequest& request, const std::string& name) {
  const std::string canonical = opt::CanonicalBackendName(name);
  if (canonical != request.solver.name) request.solver.extra.clear();
  request.solver.name = canonical;
}

MovementRequest LoadRequest(const std::string& path) {
  // Regular files only, size-capped, JSON depth and numbers limited (model/json_input.h).
  const json j = LoadJsonFile(path, "request file");
  const std::string base = std::filesystem::absolute(path).parent_path().string();
  return ParseRequest(j, path, base);
}

std::unique_ptr<MovementSession> BuildSession(const MovementRequest& request) {
  auto s = std::make_unique<MovementSession>();
  s->request = request;
  const MovementRequest& r = s->request;
  s->model = std::make_unique<Model>(LoadUrdf(r.robot));
  Model& model = *s->model;
  AddScene(model, r.scene);

  // Linked objects from the attention list (saliency), as in the paper: the skill applies to
  // whatever objects are most salient now, not to the names it was demonstrated with.
  s->links = std::make_unique<LinkedObjects>(2, 0.1, 0.05);
  s->links->Update(model);
  const int l1 = s->links->body(0);
  const int l2 = s->links->body(1);
  if (l1 == 0) throw InputError(r.source + ": no scene object is salient enough to be L1");
  if (!r.primitive.task.l2.empty() && l2 == 0)
    throw InputError(r.source + ": the primitive relates L1 to L2, but only one scene object is salient");
  const int hand = model.BodyIndex(r.hand, "hand body");

  // Body schema at the start: L1 in the hand, plus what the request attaches.
  std::vector<std::pair<int, int>> attach;  // (body, parent)
  attach.emplace_back(l1, hand);
  for (const auto& [body, parent] : r.attach) {
    const int b = model.BodyIndex(body, "body to attach");
    const int p = model.BodyIndex(parent, "parent to attach to");
    if (b == l1) attach.front().second = p;
    else attach.emplace_back(b, p);
  }

  // Start state: q0 as given, or the scene's q0 and a preparatory reach of every carrying hand
  // to its object's grasp frame.
  Eigen::VectorXd q = SceneStartConfiguration(model, r.scene);
  if (r.have_q0) {
    for (const auto& [name, value] : r.q0) {
      const int i = model.FindCoordinate(name);
      if (i < 0) throw InputError(Where(r.source, "q0") + ": unknown joint '" + name + "'");
      const Coordinate& c = model.coordinate(i);
      if (value < c.lower || value > c.upper)
        throw InputError(Where(r.source, "q0") + ": joint '" + name + "' = " + std::to_string(value) +
                         " is outside its limits [" + std::to_string(c.lower) + ", " + std::to_string(c.upper) + "]");
      q[i] = value;
    }
  } else {
    std::vector<std::pair<int, int>> reaches;
    for (const auto& [b, p] : attach)
      if (model.body(b).is_object && !model.body(p).is_object) reaches.emplace_back(p, b);
    s->prepare_error = PrepareGrasps(model, reaches, r.dt, q);
    if (s->prepare_error > 0.005)
      throw InputError(r.source + ": the preparatory reach to the grasp frames ends " +
                       std::to_string(s->prepare_error * 1000) + " mm away (limit 5 mm); give \"q0\"");
  }
  s->q_start = q;
  {
    Data data(model);
    ForwardKinematics(model, data, q);
    for (const auto& [b, p] : attach) {
      Attach(model, data, b, p);
      ForwardKinematics(model, data, q);
    }
  }

  // Controller: imitated tasks, the carried object kept upright unless the skill turns it,
  // gaze on L1; joint limits in the null space.
  const std::vector<std::shared_ptr<const Task>> imitated = ImitatedTasks(r.primitive);
  std::vector<std::shared_ptr<const Task>> tasks = imitated;
  if (!r.primitive.task.polar)
    tasks.push_back(std::make_shared<EulerTask>("L1_upright", BodyRef::Linked(0), BodyRef::World(), "ab"));
  if (model.FindBody("head_camera") >= 0)
    tasks.push_back(std::make_shared<GazeTask>("gaze_L1", BodyRef::Of(model.BodyIndex("head_camera")), BodyRef::Linked(0)));
  auto controller = std::make_shared<Controller>(model, MovementControllerOptions());
  controller->SetLinkedObjects(s->links.get());
  controller->AddSecondaryCost(std::make_shared<JointLimitCost>(model));
  controller->SetTasks(tasks);
  controller->Reset(q);

  const int d = r.primitive.dim();
  const int K = r.viapoints;
  const opt::TaskStatistics stats = Statistics(r.primitive);
  Eigen::MatrixXd initial(d, K), lower(d, K), upper(d, K);
  std::vector<ViaPoint> vias;
  Eigen::VectorXd mu(d);
  Eigen::MatrixXd sigma(d, d);
  for (int k = 0; k < K; ++k) {
    const double sk = static_cast<double>(k + 1) / K;
    stats.At(sk, mu, sigma);
    initial.col(k) = mu;
    for (int i = 0; i < d; ++i) {
      const bool angle = i >= 3;
      const double half = std::max(3.0 * std::sqrt(sigma(i, i)), angle ? r.bound_angle : r.bound_position);
      lower(i, k) = mu[i] - half;
      upper(i, k) = mu[i] + half;
    }
    std::vector<std::pair<std::string, Eigen::VectorXd>> targets{{"L1_in_L2", mu.head(3)}};
    if (r.primitive.task.polar) targets.emplace_back("L1_axis_in_L2", mu.tail(2));
    vias.push_back(controller->MakeViaPoint(sk * r.duration, targets));
  }
  controller->SetViaPoints(vias);
  std::vector<int> rows;
  for (int i = 0; i < d; ++i) rows.push_back(i);  // imitated tasks come first in the stack
  for (const auto& t : imitated) s->components.insert(s->components.end(), t->components().begin(), t->components().end());

  // Collision pairs for the cost and the clearance.
  s->collision = std::make_shared<CollisionModel>(model);
  // "obstacles": what the movement must keep away from: objects of role "obstacle" and the
  // other objects on the table (not L1, L2, what is carried, or the table itself).
  std::set<std::string> obstacles;
  for (const SceneObject& o : r.scene.objects) {
    const int b = model.FindBody(o.name);
    const bool linked = b == l1 || b == l2;
    bool carried = false;
    for (const auto& [body, parent] : attach) carried |= body == b;
    if (o.role == "obstacle" || (o.role == "object" && !linked && !carried)) obstacles.insert(o.name);
  }
  for (int i = 0; i < s->collision->num_pairs(); ++i) {
    const CollisionPair& p = s->collision->pairs()[i];
    const bool obstacle = obstacles.count(model.body(p.body_a).name) || obstacles.count(model.body(p.body_b).name);
    if (r.collision == "all" || (r.collision == "environment" && p.kind == PairKind::kEnvironment) ||
        (r.collision == "obstacles" && obstacle))
      s->clearance_pairs.push_back(i);
  }

  // Cost terms.
  opt::MovementSetup setup;
  setup.name = r.name;
  setup.controller = controller;
  setup.links = s->links.get();
  setup.q_start = q;
  setup.rollout.dt = r.dt;
  setup.rollout.steps = static_cast<int>(std::lround(r.duration / r.dt));
  setup.rollout.record = r.gradient == opt::GradientMode::kAdjoint;
  setup.rows = rows;
  setup.initial = initial;
  setup.lower = lower;
  setup.upper = upper;
  setup.gradient = r.gradient;
  setup.adjoint = opt::RolloutAdjointFunction(s->links.get());
  if (setup.gradient == opt::GradientMode::kAdjoint && !setup.adjoint)
    throw InputError(r.source + ": the adjoint gradient is not available in this build; ask for "
                     "\"solver\": {\"gradient\": \"finite-difference\"}");
  s->imitation = std::make_shared<opt::ImitationTerm>(opt::TaskStack(ImitatedTasks(r.primitive)), stats);
  setup.state_terms.push_back({r.w_imitation, s->imitation});
  setup.state_terms.push_back(
      {r.w_collision, std::make_shared<opt::CollisionTerm>(s->collision, s->clearance_pairs, r.margin)});
  setup.state_terms.push_back({r.w_joint_limits, std::make_shared<opt::JointLimitTerm>(model, 0.1)});
  {
    Eigen::VectorXd target = r.primitive.mean.row(r.primitive.steps() - 1).transpose();
    Eigen::VectorXd tol(d);
    const Eigen::MatrixXd& S = r.primitive.covariance.back();
    for (int i = 0; i < d; ++i) tol[i] = std::max(std::sqrt(S(i, i)), i < 3 ? 0.002 : 0.02);
    setup.state_terms.push_back({r.w_final, std::make_shared<opt::FinalTargetTerm>(
                                                opt::TaskStack(ImitatedTasks(r.primitive)), target, tol, WrapFlags(r.primitive))});
  }
  setup.trajectory_terms.push_back(
      {r.w_smoothness, std::make_shared<opt::SmoothnessTerm>(Eigen::VectorXd::Ones(model.nq()))});
  s->problem = std::make_unique<opt::MovementProblem>(std::move(setup));
  return s;
}

std::vector<double> ClearanceTrajectory(MovementSession& s, const Eigen::MatrixXd& Q) {
  std::vector<double> out(Q.cols(), std::numeric_limits<double>::infinity());
  if (s.clearance_pairs.empty()) return out;
  Data data(*s.model);
  CollisionData cdata(*s.collision);
  for (int t = 0; t < Q.cols(); ++t) {
    ForwardKinematics(*s.model, data, Q.col(t));
    out[t] = MinimumDistance(*s.collision, data, cdata, s.clearance_pairs);
  }
  return out;
}

double MinimumClearance(MovementSession& s, const Eigen::MatrixXd& Q) {
  double m = std::numeric_limits<double>::infinity();
  for (double d : ClearanceTrajectory(s, Q)) m = std::min(m, d);
  return m;
}

json InvalidResult(const std::string& name, const std::string& message) {
  return json{{"name", name}, {"status", opt::SolveStatusName(opt::SolveStatus::kInvalidInput)}, {"message", message}};
}

int ExitStatus(const json& result) {
  const std::string status = result.value("status", "");
  if (status == "converged") return 0;
  if (status == opt::SolveStatusName(opt::SolveStatus::kInvalidInput)) return 2;
  return 1;
}

json SolveRequest(MovementSession& s) {
  opt::MovementProblem& p = *s.problem;
  const Eigen::VectorXd theta0 = p.initial();
  const opt::MovementEvaluation initial = p.EvaluateDetailed(theta0);
  const double initial_clearance = MinimumClearance(s, initial.rollout.q);

  const opt::SolveResult sr = opt::Solve(p, theta0, s.request.solver);
  const Eigen::VectorXd theta = sr.x.size() == theta0.size() && sr.x.allFinite() ? sr.x : theta0;
  const opt::MovementEvaluation final = p.EvaluateDetailed(theta);
  const RolloutResult& ro = final.rollout;

  json cost{{"total", final.total}}, cost0{{"total", initial.total}};
  for (const auto& [name, v] : final.terms) cost[name] = v;
  for (const auto& [name, v] : initial.terms) cost0[name] = v;

  const Eigen::MatrixXd vias = p.Unflatten(theta);
  std::vector<double> times;
  for (int k = 0; k < p.num_via_points(); ++k) times.push_back(s.request.duration * (k + 1) / p.num_via_points());

  std::vector<std::string> joints;
  for (int i = 0; i < s.model->nq(); ++i) joints.push_back(s.model->coordinate(i).name);
  const int d = p.via_point_dim();
  Eigen::MatrixXd mean(d, ro.steps + 1), stddev(d, ro.steps + 1);
  {
    Eigen::VectorXd mu(d);
    Eigen::MatrixXd sigma(d, d);
    for (int t = 0; t <= ro.steps; ++t) {
      s.imitation->statistics().At(ro.steps ? static_cast<double>(t) / ro.steps : 1.0, mu, sigma);
      mean.col(t) = mu;
      stddev.col(t) = sigma.diagonal().cwiseSqrt();
    }
  }
  auto finite_list = [](const std::vector<double>& v) {
    json out = json::array();
    for (double x : v) out.push_back(Finite(x));
    return out;
  };
  json result{
      {"name", s.request.name},
      {"status", opt::SolveStatusName(sr.status)},
      {"message", sr.message},
      {"solver", sr.solver},
      {"gradient", opt::GradientModeName(p.setup().gradient)},
      {"cost", cost},
      {"initial_cost", cost0},
      {"viapoints", {{"times", times}, {"components", s.components}, {"values", Matrix(vias, true)}}},
      {"trajectory",
       {{"t", std::vector<double>(ro.time.data(), ro.time.data() + ro.time.size())},
        {"joints", joints},
        {"q", Matrix(ro.q, true)}}},
      {"task_trajectory",
       {{"components", s.components},
        {"x", Matrix(ro.x.topRows(d), true)},
        {"initial_x", Matrix(initial.rollout.x.topRows(d), true)},
        {"mean", Matrix(mean, true)},
        {"std", Matrix(stddev, true)}}},
      {"clearance_trajectory",
       {{"initial", finite_list(ClearanceTrajectory(s, initial.rollout.q))},
        {"optimised", finite_list(ClearanceTrajectory(s, ro.q))}}},
      {"min_clearance", Finite(MinimumClearance(s, ro.q))},
      {"initial_min_clearance", Finite(initial_clearance)},
      {"clearance", s.request.clearance},
      {"margin", s.request.margin},
      {"joint_limit_margin", Finite(opt::JointLimitMargin(*s.model, ro.q))},
      {"stats",
       {{"iterations", sr.iterations},
        {"evaluations", sr.evaluations},
        {"gradient_evaluations", sr.gradient_evaluations},
        {"wall_time_s", sr.wall_time_s}}},
      {"history", sr.history},
      {"prepare_error", s.prepare_error},
      {"rollout",
       {{"steps", ro.steps},
        {"dt", ro.dt},
        {"scaled_steps", ro.scaled_steps},
        {"saturated_steps", ro.saturated_steps},
        {"clamped_steps", ro.clamped_steps}}},
      {"seed", s.request.seed}};
  return result;
}

}  // namespace motif
