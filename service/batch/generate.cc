#include "service/batch/generate.h"

#include "model/error.h"
#include "model/json_input.h"
#include "model/model.h"
#include "service/movement_request.h"
#include "service/regression.h"

#include <nlohmann/json.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

namespace motif::batch {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// Regular files only, size-capped, depth and number limits (model/json_input.h).
json ReadJson(const std::string& path, const char* what) { return LoadJsonFile(path, what); }

void WriteJson(const json& j, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw InputError("--out: cannot write '" + path + "'");
  out << j.dump(1) << "\n";
}

std::string Canonical(const std::string& p) { return fs::weakly_canonical(fs::absolute(p)).string(); }

// The shipped request whose "scene" is this scene file.
std::string FindTemplate(const std::string& scene) {
  const std::string want = Canonical(scene);
  for (const std::string& r : ShippedRequests()) {
    const json j = ReadJson(r, "request");
    if (!j.contains("scene") || !j["scene"].is_string()) continue;
    const fs::path s = fs::path(r).parent_path() / j["scene"].get<std::string>();
    if (Canonical(s.string()) == want) return r;
  }
  throw InputError("--scene '" + scene + "': no shipped request (service/requests/) uses this scene; give "
                   "--request TEMPLATE");
}

// Horizontal bounding radius of an object's shapes about its frame origin.
double BoundingRadius(const json& object) {
  double r = 0.0;
  for (const json& s : object.value("shapes", json::array())) {
    double off = 0.0;
    if (s.contains("pose") && s["pose"].contains("xyz")) off = std::hypot(s["pose"]["xyz"][0].get<double>(), s["pose"]["xyz"][1].get<double>());
    const std::string type = s.value("type", "");
    double own = 0.0;
    if (type == "box") own = 0.5 * std::hypot(s["size"][0].get<double>(), s["size"][1].get<double>());
    else own = s.value("radius", 0.0);
    r = std::max(r, off + own);
  }
  return r;
}

// Adds yaw `delta` to a pose object ({"xyz", "rpy"} or {"xyz", "quat"}).
void AddYaw(json& pose, double delta) {
  if (pose.contains("quat")) {
    const json& q = pose["quat"];
    Eigen::Quaterniond Q(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(), q[3].get<double>());
    Q = Eigen::Quaterniond(Eigen::AngleAxisd(delta, Eigen::Vector3d::UnitZ())) * Q;
    Q.normalize();
    pose["quat"] = {Q.w(), Q.x(), Q.y(), Q.z()};
  } else {
    if (!pose.contains("rpy")) pose["rpy"] = {0.0, 0.0, 0.0};
    pose["rpy"][2] = pose["rpy"][2].get<double>() + delta;
  }
}

struct Draw {
  json scene;
  json record;  // what was drawn
};

Draw DrawScene(const json& base, const Model& robot, const GenerateOptions& o, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> scale(o.obstacle_scale_lo, o.obstacle_scale_hi);
  Draw d;
  d.scene = base;
  d.record = json::object();
  for (json& ob : d.scene["objects"]) {
    const std::string role = ob.value("role", "object");
    if (role == "table" || ob.value("parent", "world") != "world") continue;
    if (!ob.contains("pose")) ob["pose"] = json::object();
    if (!ob["pose"].contains("xyz")) ob["pose"]["xyz"] = {0.0, 0.0, 0.0};
    const bool obstacle = role == "obstacle";
    const double range = obstacle ? o.obstacle_xy : o.object_xy;
    const double dx = range * u(rng), dy = range * u(rng);
    ob["pose"]["xyz"][0] = ob["pose"]["xyz"][0].get<double>() + dx;
    ob["pose"]["xyz"][1] = ob["pose"]["xyz"][1].get<double>() + dy;
    json rec{{"dx", dx}, {"dy", dy}};
    if (obstacle) {
      const double yaw = o.obstacle_yaw * u(rng);
      const double sxy = scale(rng), sz = scale(rng);
      AddYaw(ob["pose"], yaw);
      for (json& s : ob["shapes"]) {
        const std::string type = s.value("type", "");
        if (type == "box") {
          s["size"][0] = s["size"][0].get<double>() * sxy;
          s["size"][1] = s["size"][1].get<double>() * sxy;
          s["size"][2] = s["size"][2].get<double>() * sz;
        } else if (type == "sphere") {
          s["radius"] = s["radius"].get<double>() * sxy;
        } else {
          if (s.contains("radius")) s["radius"] = s["radius"].get<double>() * sxy;
          if (s.contains("length")) s["length"] = s["length"].get<double>() * sz;
        }
        if (s.contains("pose") && s["pose"].contains("xyz"))
          s["pose"]["xyz"][2] = s["pose"]["xyz"][2].get<double>() * (type == "sphere" ? sxy : sz);
      }
      rec["yaw"] = yaw;
      rec["scale_xy"] = sxy;
      rec["scale_z"] = sz;
    }
    d.record[ob.value("name", "")] = rec;
  }
  json q0 = base.contains("robot") && base["robot"].contains("q0") ? base["robot"]["q0"] : json::object();
  json posture = json::object();
  for (int i = 0; i < robot.nq(); ++i) {
    const Coordinate& c = robot.coordinate(i);
    if (c.type != JointType::kRevolute) continue;
    const double q = q0.contains(c.name) ? q0[c.name].get<double>() : 0.0;
    const double delta = o.posture * u(rng);
    const double v = std::clamp(q + delta, c.lower, c.upper);
    q0[c.name] = v;
    posture[c.name] = v;
  }
  if (!d.scene.contains("robot")) d.scene["robot"] = json::object();
  d.scene["robot"]["q0"] = q0;
  d.record["q0"] = posture;
  return d;
}

// Two non-table world objects closer than 1 cm (bounding circles): the name pair, else "".
std::string Overlap(const json& scene) {
  std::vector<const json*> obs;
  for (const json& ob : scene["objects"])
    if (ob.value("role", "object") != "table" && ob.value("parent", "world") == "world") obs.push_back(&ob);
  for (std::size_t a = 0; a < obs.size(); ++a)
    for (std::size_t b = a + 1; b < obs.size(); ++b) {
      const json& pa = (*obs[a])["pose"]["xyz"];
      const json& pb = (*obs[b])["pose"]["xyz"];
      const double dist = std::hypot(pa[0].get<double>() - pb[0].get<double>(), pa[1].get<double>() - pb[1].get<double>());
      if (dist < BoundingRadius(*obs[a]) + BoundingRadius(*obs[b]) + 0.01)
        return obs[a]->value("name", "") + " / " + obs[b]->value("name", "");
    }
  return "";
}

}  // namespace

json DrawSceneVariation(const json& base_scene, const Model& robot, const GenerateOptions& o, std::mt19937& rng,
                        json* record) {
  Draw d = DrawScene(base_scene, robot, o, rng);
  if (record) *record = d.record;
  return d.scene;
}

std::string SceneOverlap(const json& scene) { return Overlap(scene); }

std::vector<std::string> GenerateRequests(const GenerateOptions& o) {
  if (o.count < 1 || o.count > 100000) throw InputError("--count: expected 1 … 100000, got " + std::to_string(o.count));
  if (o.out.empty()) throw InputError("--out: required (the directory to write the request set to)");
  const json base_scene = ReadJson(o.scene, "scene file");
  ParseScene(base_scene.dump(), o.scene);  // validates, throws InputError naming the entry
  if (!base_scene.contains("objects") || !base_scene["objects"].is_array())
    throw InputError(o.scene + ": \"objects\": expected an array");
  const std::string template_path = o.request.empty() ? FindTemplate(o.scene) : o.request;
  json tmpl = ReadJson(template_path, "template request");
  if (!tmpl.is_object()) throw InputError(template_path + ": expected a JSON object");
  const fs::path tdir = fs::absolute(template_path).parent_path();
  ParseRequest(tmpl, template_path, tdir.string());  // validates the template

  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) throw InputError("--out: cannot create directory '" + o.out + "': " + ec.message());
  const std::string out_dir = fs::absolute(o.out).string();

  if (tmpl.contains("primitive") && tmpl["primitive"].is_string()) {
    const fs::path src = tdir / tmpl["primitive"].get<std::string>();
    const fs::path dst = fs::path(out_dir) / src.filename();
    if (Canonical(src.string()) != Canonical(dst.string())) {
      fs::copy_file(src, dst, fs::copy_options::overwrite_existing, ec);
      if (ec) throw InputError("cannot copy the primitive '" + src.string() + "' to '" + dst.string() + "': " + ec.message());
    }
    tmpl["primitive"] = src.filename().string();
  }
  if (tmpl.contains("robot") && tmpl["robot"].is_string())
    tmpl["robot"] = (tdir / tmpl["robot"].get<std::string>()).lexically_normal().string();
  const std::string robot_path = tmpl.contains("robot") ? tmpl["robot"].get<std::string>() : DefaultRobotPath();
  const Model robot = LoadUrdf(robot_path);
  const std::string stem = tmpl.value("name", fs::path(template_path).stem().string());

  json manifest{{"scene", o.scene},
                {"template", template_path},
                {"count", o.count},
                {"seed", o.seed},
                {"ranges",
                 {{"object_xy_m", o.object_xy},
                  {"obstacle_xy_m", o.obstacle_xy},
                  {"obstacle_yaw_rad", o.obstacle_yaw},
                  {"obstacle_scale", {o.obstacle_scale_lo, o.obstacle_scale_hi}},
                  {"posture_rad", o.posture}}},
                {"rng", "problem i: std::mt19937(seed * 1000003 + i), uniform draws"},
                {"problems", json::array()}};
  std::vector<std::string> files;
  for (int i = 0; i < o.count; ++i) {
    const long long problem_seed = o.seed * 1000003LL + i;
    std::mt19937 rng(static_cast<std::uint32_t>(problem_seed));
    char name[32];
    std::snprintf(name, sizeof name, "_%03d", i);
    const std::string request_name = stem + name;
    const std::string file = (fs::path(out_dir) / (request_name + ".json")).string();
    std::string why;
    bool ok = false;
    int attempt = 0;
    for (; attempt < o.max_attempts && !ok; ++attempt) {
      Draw d = DrawScene(base_scene, robot, o, rng);
      if (const std::string pair = Overlap(d.scene); !pair.empty()) {
        why = "objects overlap: " + pair;
        continue;
      }
      d.scene["name"] = request_name;
      json req = tmpl;
      req["name"] = request_name;
      req["scene"] = d.scene;
      req["seed"] = problem_seed;
      try {
        BuildSession(ParseRequest(req, file, out_dir));
      } catch (const InputError& e) {
        why = e.what();
        continue;
      }
      WriteJson(req, file);
      files.push_back(file);
      manifest["problems"].push_back({{"name", request_name}, {"seed", problem_seed}, {"attempts", attempt + 1},
                                      {"draw", d.record}});
      ok = true;
    }
    if (!ok)
      throw InputError("problem " + std::to_string(i) + ": no valid draw in " + std::to_string(o.max_attempts) +
                       " attempts (last: " + why + ")");
  }
  WriteJson(manifest, (fs::path(out_dir) / "generation.json").string());
  return files;
}

}  // namespace motif::batch
