#include "service/movement_request.h"

#include "model/error.h"
#include "model/json_input.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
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

// An integer in [lo, hi]; values beyond 64 bits or out of range are errors, never narrowed.
long long Integer(const json& j, const std::string& key, const std::string& source, long long fallback, long long lo,
                  long long hi) {
  if (!j.contains(key)) return fallback;
  const json& v = j.at(key);
  bool ok = false;
  if (v.is_number_unsigned())
    ok = hi >= 0 && v.get<unsigned long long>() <= static_cast<unsigned long long>(hi) &&
         (lo <= 0 || v.get<unsigned long long>() >= static_cast<unsigned long long>(lo));
  else if (v.is_number_integer())
    ok = v.get<long long>() >= lo && v.get<long long>() <= hi;
  if (!ok)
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
            {"name", "robot", "scene", "primitive", "hand", "q0", "attach", "lock", "viapoints", "duration", "dt",
             "weights", "margin", "clearance", "collision", "bounds", "solver", "seed"},
            source);
  MovementRequest r;
  r.source = source;
  r.name = Text(j, "name", source, std::filesystem::path(source).stem().string());
  if (j.contains("robot")) {
    r.robot = Resolve(Text(j, "robot", source, ""), base_dir);
    if (r.robot.empty()) throw InputError(Where(source, "robot") + ": expected a robot description or URDF path, got \"\"");
  }

  if (!j.contains("scene")) throw InputError(Where(source, "scene") + ": required (a scene file or an inline scene)");
  if (j["scene"].is_string())
    r.scene = LoadScene(Resolve(j["scene"].get<std::string>(), base_dir));
  else if (j["scene"].is_object())
    r.scene = ParseScene(j["scene"], source + ": \"scene\"");
  else
    throw InputError(Where(source, "scene") + ": expected a file name or a scene object");

  if (!j.contains("primitive")) throw InputError(Where(source, "primitive") + ": required (a file or an inline primitive)");
  if (j["primitive"].is_string())
    r.primitive = learning::LoadPrimitive(Resolve(j["primitive"].get<std::string>(), base_dir));
  else if (j["primitive"].is_object())
    r.primitive = learning::ParsePrimitive(j["primitive"], source + ": \"primitive\"");
  else
    throw InputError(Where(source, "primitive") + ": expected a file name or a primitive object");

  r.hand = Text(j, "hand", source, "");
  if (j.contains("hand") && r.hand.empty()) throw InputError(Where(source, "hand") + ": expected a hand or body name, got \"\"");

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
  if (j.contains("lock")) {
    if (!j["lock"].is_array()) throw InputError(Where(source, "lock") + ": expected [joint, ...]");
    for (const json& v : j["lock"]) {
      if (!v.is_string()) throw InputError(Where(source, "lock") + ": expected joint names, got " + Describe(v));
      r.lock.push_back(v.get<std::string>());
    }
  }
  r.viapoints = static_cast<int>(Integer(j, "viapoints", source, 4, 1, movement::kMaxViaPoints));
  r.duration = Number(j, "duration", source, 0.0, movement::kMinDuration, movement::kMaxDuration, "in (0, 600] s");
  r.dt = Number(j, "dt", source, 0.01, movement::kMinDt, movement::kMaxDt, "in [0.0001, 0.1] s");
  // The effective duration (the primitive's when not given) is checked, not just a given one.
  const double duration = r.duration > 0 ? r.duration : r.primitive.duration;
  if (!(duration >= movement::kMinDuration && duration <= movement::kMaxDuration))
    throw InputError(Where(source, "duration") + ": the primitive's duration " + std::to_string(duration) +
                     " s is outside (0, 600] s; give \"duration\"");
  if (duration / r.dt > movement::kMaxSteps) throw InputError(source + ": duration/dt gives more than 100000 steps");
  if (std::lround(duration / r.dt) < 1)
    throw InputError(source + ": duration " + std::to_string(duration) + " s with dt " + std::to_string(r.dt) +
                     " s gives no rollout step");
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
  if (j.contains("collision")) {
    const std::string c = Text(j, "collision", source, "");
    if (c != "obstacles" && c != "environment" && c != "all")
      throw InputError(Where(source, "collision") + ": expected \"obstacles\", \"environment\" or \"all\", got \"" + c +
                       "\"");
    r.collision = movement::ParseCollisionPolicy(c);
  }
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
    const std::string backend = Text(s, "name", ss, "ipopt");
    try {
      r.solver.name = opt::CanonicalBackendName(backend);
    } catch (const InputError& e) {
      throw InputError(Where(ss, "name") + ": " + e.what());
    }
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
  if (name.empty()) throw InputError("--solver: expected a backend name, got an empty string");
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

std::shared_ptr<const movement::Robot> SharedRobot(const std::string& path) {
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const movement::Robot>> robots;
  const std::string key = path.empty() ? movement::DefaultRobotDescriptionPath() : path;
  std::lock_guard<std::mutex> lock(mutex);
  auto it = robots.find(key);
  if (it != robots.end()) return it->second;
  auto robot = movement::LoadRobot(key);
  robots.emplace(key, robot);
  return robot;
}

movement::MovementSpec ToSpec(const MovementRequest& r) {
  movement::MovementSpec s;
  s.name = r.name;
  s.robot = SharedRobot(r.robot);
  s.scene = r.scene;
  s.primitive = r.primitive;
  s.hand = r.hand;
  if (r.have_q0) s.q0 = r.q0;
  s.attach = r.attach;
  s.lock = r.lock;
  s.viapoints = r.viapoints;
  s.duration = r.duration;
  s.dt = r.dt;
  s.weights = {r.w_imitation, r.w_collision, r.w_joint_limits, r.w_final, r.w_smoothness};
  s.margin = r.margin;
  s.clearance = r.clearance;
  s.collision = r.collision;
  s.bound_position = r.bound_position;
  s.bound_angle = r.bound_angle;
  s.solver = r.solver;
  s.gradient = r.gradient;
  s.seed = r.seed;
  return s;
}

std::unique_ptr<MovementSession> BuildSession(const MovementRequest& request) {
  auto s = std::make_unique<MovementSession>();
  s->request = request;
  try {
    s->movement = std::make_unique<movement::Movement>(ToSpec(request));
  } catch (const InputError& e) {
    // Name the request file in every message.
    const std::string what = e.what();
    if (request.source.empty() || what.rfind(request.source, 0) == 0) throw;
    throw InputError(request.source + ": " + what);
  }
  movement::Movement& m = *s->movement;
  s->problem = &m.problem();
  s->model = &m.mutable_model();
  s->links = m.shared_links();
  s->collision = m.shared_collision_model();
  s->clearance_pairs = m.clearance_pairs();
  s->q_start = m.q_start();
  s->components = m.components();
  s->prepare_error = m.prepare_error();
  s->hand = m.hand();
  s->attach = m.attach();
  return s;
}

std::vector<double> ClearanceTrajectory(MovementSession& s, const Eigen::MatrixXd& Q) {
  return s.movement->ClearanceTrajectory(Q);
}

double MinimumClearance(MovementSession& s, const Eigen::MatrixXd& Q) { return s.movement->MinimumClearance(Q); }

json ResultToJson(const movement::MovementResult& r) {
  json cost{{"total", r.total}}, cost0{{"total", r.initial_total}};
  for (const auto& [name, v] : r.cost) cost[name] = v;
  for (const auto& [name, v] : r.initial_cost) cost0[name] = v;
  auto finite_list = [](const std::vector<double>& v) {
    json out = json::array();
    for (double x : v) out.push_back(Finite(x));
    return out;
  };
  json margins = json::object();
  for (const movement::GroupMargin& g : r.joint_limit_margins)
    margins[g.group] = g.joint.empty() ? json("no limited joint")
                                       : json{{"joint", g.joint}, {"margin", g.margin}, {"time", g.time}};
  json check;
  if (r.worst.checked)
    check = {{"pairs", r.worst.pairs},     {"body_a", r.worst.body_a},   {"body_b", r.worst.body_b},
             {"distance", Finite(r.worst.distance)}, {"required", r.worst.required}, {"time", r.worst.time},
             {"intended_contact", r.worst.contact}, {"held", r.worst.distance >= r.worst.required}};
  else
    check = "no pair checked";
  return json{
      {"name", r.name},
      {"status", movement::MovementStatusName(r.status)},
      {"solver_status", opt::SolveStatusName(r.solver_status)},
      {"message", r.message},
      {"solver", r.solver},
      {"gradient", opt::GradientModeName(r.gradient)},
      {"cost", cost},
      {"initial_cost", cost0},
      {"viapoints", {{"times", r.via_times}, {"components", r.components}, {"values", Matrix(r.viapoints, true)}}},
      {"trajectory",
       {{"t", std::vector<double>(r.time.data(), r.time.data() + r.time.size())},
        {"joints", r.joints},
        {"q", Matrix(r.q, true)}}},
      {"task_trajectory",
       {{"components", r.components},
        {"frame", r.task_frame},
        {"x", Matrix(r.x, true)},
        {"initial_x", Matrix(r.initial_x, true)},
        {"mean", Matrix(r.mean, true)},
        {"std", Matrix(r.stddev, true)}}},
      {"clearance_trajectory",
       {{"initial", finite_list(r.clearance_initial)}, {"optimised", finite_list(r.clearance_optimised)}}},
      {"min_clearance", r.has_clearance_pairs ? Finite(r.min_clearance) : json("no pair checked")},
      {"check", check},
      {"initial_min_clearance", Finite(r.initial_min_clearance)},
      {"clearance", r.clearance},
      {"margin", r.margin},
      {"joint_limit_margin", Finite(r.joint_limit_margin)},
      {"joint_limit_margins", margins},
      {"stats",
       {{"iterations", r.iterations},
        {"evaluations", r.evaluations},
        {"gradient_evaluations", r.gradient_evaluations},
        {"wall_time_s", r.wall_time_s}}},
      {"history", r.history},
      {"prepare_error", r.prepare_error},
      {"rollout",
       {{"steps", r.steps},
        {"dt", r.dt},
        {"scaled_steps", r.scaled_steps},
        {"saturated_steps", r.saturated_steps},
        {"clamped_steps", r.clamped_steps}}},
      {"seed", r.seed}};
}

json SolveRequest(MovementSession& s) { return ResultToJson(s.movement->Solve()); }

json InvalidResult(const std::string& name, const std::string& message) {
  return json{{"name", name}, {"status", opt::SolveStatusName(opt::SolveStatus::kInvalidInput)}, {"message", message}};
}

int ExitStatus(const json& result) {
  const std::string status = result.value("status", "");
  if (status == "converged") return 0;
  if (status == opt::SolveStatusName(opt::SolveStatus::kInvalidInput)) return 2;
  return 1;
}

}  // namespace motif
