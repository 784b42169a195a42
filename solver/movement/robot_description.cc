#include "solver/movement/robot_description.h"

#include "model/error.h"
#include "model/json_input.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace motif::movement {
namespace {

using nlohmann::json;

std::string Field(const std::string& source, const std::string& field) { return source + ": \"" + field + "\""; }

std::string Describe(const json& v) {
  std::string s = v.dump();
  return s.size() > 40 ? s.substr(0, 37) + "..." : s;
}

std::string Str(const json& v, const std::string& where) {
  if (!v.is_string() || v.get<std::string>().empty())
    throw InputError(where + ": expected a non-empty string, got " + Describe(v));
  return v.get<std::string>();
}

std::vector<std::string> Strings(const json& v, const std::string& where) {
  if (!v.is_array()) throw InputError(where + ": expected a list of names, got " + Describe(v));
  std::vector<std::string> out;
  for (std::size_t i = 0; i < v.size(); ++i) out.push_back(Str(v[i], where + "[" + std::to_string(i) + "]"));
  return out;
}

std::map<std::string, double> Numbers(const json& v, const std::string& where, bool positive) {
  if (!v.is_object()) throw InputError(where + ": expected {joint: number}, got " + Describe(v));
  std::map<std::string, double> out;
  for (auto it = v.begin(); it != v.end(); ++it) {
    if (!it->is_number() || !std::isfinite(it->get<double>()) || (positive && it->get<double>() <= 0))
      throw InputError(where + ": '" + it.key() + "': expected a finite number" + (positive ? " > 0" : "") +
                       ", got " + Describe(*it));
    out[it.key()] = it->get<double>();
  }
  return out;
}

// [x, y, z] with finite entries within the coordinate limit.
Vec3 Triple(const json& v, const std::string& where) {
  if (!v.is_array() || v.size() != 3) throw InputError(where + ": expected [x, y, z], got " + Describe(v));
  Vec3 out;
  for (int i = 0; i < 3; ++i) {
    if (!v[i].is_number() || !std::isfinite(v[i].get<double>()) || std::abs(v[i].get<double>()) > 1e3)
      throw InputError(where + ": expected three finite numbers of magnitude <= 1000, got " + Describe(v));
    out[i] = v[i].get<double>();
  }
  return out;
}

}  // namespace

const char* HandReachName(HandReach r) {
  switch (r) {
    case HandReach::kPose: return "pose";
    case HandReach::kPositionAxis: return "position_axis";
  }
  return "?";
}

HandReach ParseHandReach(const std::string& name, const std::string& where) {
  for (HandReach r : {HandReach::kPose, HandReach::kPositionAxis})
    if (name == HandReachName(r)) return r;
  throw InputError(where + ": expected \"pose\" or \"position_axis\", got \"" + name + "\"");
}

const HandDescription* RobotDescription::FindHand(const std::string& hand) const {
  for (const HandDescription& h : hands)
    if (h.name == hand) return &h;
  return nullptr;
}

RobotDescription ParseRobotDescription(const std::string& text, const std::string& source, const std::string& base_dir) {
  const json j = ParseJson(text, source);  // depth, number and duplicate-key limits
  if (!j.is_object()) throw InputError(source + ": expected a JSON object (a robot description)");
  static const std::set<std::string> kKeys{"format",        "name",          "urdf",          "hands",
                                           "head_camera",   "base_joints",   "joint_weights", "locked_joints",
                                           "ignored_pairs", "rest_posture",  "description",   "joint_groups",
                                           "frames"};
  for (auto it = j.begin(); it != j.end(); ++it)
    if (!kKeys.count(it.key())) throw InputError(source + ": unknown field \"" + it.key() + "\"");
  if (!j.contains("format") || j["format"] != "motif.robot/1")
    throw InputError(Field(source, "format") + ": expected \"motif.robot/1\"");
  RobotDescription d;
  d.source = source;
  d.name = j.contains("name") ? Str(j["name"], Field(source, "name")) : std::filesystem::path(source).stem().string();
  if (!j.contains("urdf")) throw InputError(Field(source, "urdf") + ": required (the robot's URDF file)");
  d.urdf = Str(j["urdf"], Field(source, "urdf"));
  // "${MOTIF_SHARED_DIR}/…": the shared folder beside the checkout (environment variable
  // MOTIF_SHARED_DIR, else the build's), for robots that are referenced, not copied.
  const std::string kShared = "${MOTIF_SHARED_DIR}";
  if (d.urdf.rfind(kShared, 0) == 0) {
    const char* env = std::getenv("MOTIF_SHARED_DIR");
    d.urdf = std::string(env && *env ? env : MOTIF_SHARED_DIR) + d.urdf.substr(kShared.size());
  }
  if (!std::filesystem::path(d.urdf).is_absolute())
    d.urdf = (std::filesystem::path(base_dir) / d.urdf).lexically_normal().string();
  if (!j.contains("hands") || !j["hands"].is_array() || j["hands"].empty())
    throw InputError(Field(source, "hands") + ": required, a non-empty list of {\"name\", \"grasp_frame\"}");
  for (std::size_t i = 0; i < j["hands"].size(); ++i) {
    const json& h = j["hands"][i];
    const std::string where = Field(source, "hands") + "[" + std::to_string(i) + "]";
    if (!h.is_object()) throw InputError(where + ": expected {\"name\", \"grasp_frame\"}");
    for (auto it = h.begin(); it != h.end(); ++it)
      if (it.key() != "name" && it.key() != "grasp_frame" && it.key() != "reach")
        throw InputError(where + ": unknown field \"" + it.key() + "\" (expected name, grasp_frame, reach)");
    if (!h.contains("name") || !h.contains("grasp_frame")) throw InputError(where + ": needs \"name\" and \"grasp_frame\"");
    HandDescription hd{Str(h["name"], where + ": \"name\""), Str(h["grasp_frame"], where + ": \"grasp_frame\"")};
    if (h.contains("reach")) hd.reach = ParseHandReach(Str(h["reach"], where + ": \"reach\""), where + ": \"reach\"");
    if (d.FindHand(hd.name)) throw InputError(where + ": hand \"" + hd.name + "\" named twice");
    d.hands.push_back(hd);
  }
  if (j.contains("frames")) {
    const json& f = j["frames"];
    const std::string where = Field(source, "frames");
    if (!f.is_array()) throw InputError(where + ": expected [{\"name\", \"parent\", \"xyz\", \"rpy\"}, ...]");
    for (std::size_t i = 0; i < f.size(); ++i) {
      const std::string w = where + "[" + std::to_string(i) + "]";
      if (!f[i].is_object()) throw InputError(w + ": expected {\"name\", \"parent\", \"xyz\", \"rpy\"}");
      for (auto it = f[i].begin(); it != f[i].end(); ++it)
        if (it.key() != "name" && it.key() != "parent" && it.key() != "xyz" && it.key() != "rpy")
          throw InputError(w + ": unknown field \"" + it.key() + "\" (expected name, parent, xyz, rpy)");
      if (!f[i].contains("name") || !f[i].contains("parent")) throw InputError(w + ": needs \"name\" and \"parent\"");
      FrameDescription fd;
      fd.name = Str(f[i]["name"], w + ": \"name\"");
      fd.parent = Str(f[i]["parent"], w + ": \"parent\"");
      if (f[i].contains("xyz")) fd.X_PF.translation() = Triple(f[i]["xyz"], w + ": \"xyz\"");
      if (f[i].contains("rpy")) {
        const Vec3 rpy = Triple(f[i]["rpy"], w + ": \"rpy\"");  // as in URDF: Rz(yaw) Ry(pitch) Rx(roll)
        fd.X_PF.linear() = (Eigen::AngleAxisd(rpy[2], Vec3::UnitZ()) * Eigen::AngleAxisd(rpy[1], Vec3::UnitY()) *
                            Eigen::AngleAxisd(rpy[0], Vec3::UnitX()))
                               .toRotationMatrix();
      }
      for (const FrameDescription& other : d.frames)
        if (other.name == fd.name) throw InputError(w + ": frame '" + fd.name + "' named twice");
      d.frames.push_back(fd);
    }
  }
  if (j.contains("head_camera")) d.head_camera = Str(j["head_camera"], Field(source, "head_camera"));
  if (j.contains("base_joints")) d.base_joints = Strings(j["base_joints"], Field(source, "base_joints"));
  if (j.contains("locked_joints")) d.locked_joints = Strings(j["locked_joints"], Field(source, "locked_joints"));
  if (j.contains("joint_weights")) d.joint_weights = Numbers(j["joint_weights"], Field(source, "joint_weights"), true);
  if (j.contains("rest_posture")) d.rest_posture = Numbers(j["rest_posture"], Field(source, "rest_posture"), false);
  if (j.contains("joint_groups")) {
    const json& g = j["joint_groups"];
    const std::string where = Field(source, "joint_groups");
    if (!g.is_object()) throw InputError(where + ": expected {group: [joint, ...]}");
    for (auto it = g.begin(); it != g.end(); ++it)
      d.joint_groups.emplace_back(it.key(), Strings(*it, where + ": \"" + it.key() + "\""));
  }
  if (j.contains("ignored_pairs")) {
    const json& p = j["ignored_pairs"];
    const std::string where = Field(source, "ignored_pairs");
    if (!p.is_array()) throw InputError(where + ": expected [[body, body], ...]");
    for (std::size_t i = 0; i < p.size(); ++i) {
      const std::vector<std::string> pair = Strings(p[i], where + "[" + std::to_string(i) + "]");
      if (pair.size() != 2) throw InputError(where + "[" + std::to_string(i) + "]: expected two body names");
      d.ignored_pairs.emplace_back(pair[0], pair[1]);
    }
  }
  return d;
}

RobotDescription LoadRobotDescription(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot open robot description '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseRobotDescription(ss.str(), path, std::filesystem::absolute(path).parent_path().string());
}

RobotDescription BareDescription(const std::string& urdf_path) {
  RobotDescription d;
  d.name = std::filesystem::path(urdf_path).stem().string();
  d.source = urdf_path;
  d.urdf = urdf_path;
  return d;
}

std::string DefaultRobotDescriptionPath() { return std::string(MOTIF_ASSET_DIR) + "/robots/humanoid.json"; }

int Robot::HandBody(const std::string& hand) const {
  if (const HandDescription* h = description.FindHand(hand)) return model.BodyIndex(h->grasp_frame, "grasp frame");
  const int b = model.FindBody(hand);
  if (b > 0 && !model.body(b).is_object) return b;
  std::string names;
  for (const HandDescription& h : description.hands) names += (names.empty() ? "" : ", ") + ("\"" + h.name + "\"");
  throw InputError("hand \"" + hand + "\": unknown body or hand of robot '" + description.name + "' (its hands: " +
                   (names.empty() ? std::string("none described") : names) + ")");
}

int Robot::Joint(const std::string& name, const std::string& what) const {
  const int i = model.FindCoordinate(name);
  if (i < 0) throw InputError(what + ": robot '" + description.name + "' has no moving joint '" + name + "'");
  return i;
}

std::shared_ptr<const Robot> LoadRobot(RobotDescription description) {
  auto r = std::make_shared<Robot>();
  r->model = LoadUrdf(description.urdf);
  r->description = std::move(description);
  const RobotDescription& d = r->description;
  for (const FrameDescription& f : d.frames) {
    const std::string where = Field(d.source, "frames") + ": '" + f.name + "'";
    if (r->model.FindBody(f.name) >= 0) throw InputError(where + ": " + d.urdf + " already has a body of that name");
    const int parent = r->model.FindBody(f.parent);
    if (parent < 0) throw InputError(where + ": parent '" + f.parent + "' is not a body of " + d.urdf);
    if (r->model.body(parent).is_object) throw InputError(where + ": parent '" + f.parent + "' is an object");
    Body b;
    b.name = f.name;
    b.parent = parent;
    b.joint.name = f.name + "_joint";
    b.joint.type = JointType::kFixed;
    b.joint.X_PJ = f.X_PF;
    r->model.AddBody(std::move(b));
  }
  const Model& m = r->model;
  for (const HandDescription& h : d.hands)
    if (m.FindBody(h.grasp_frame) <= 0)
      throw InputError(Field(d.source, "hands") + ": hand \"" + h.name + "\": grasp frame '" + h.grasp_frame +
                       "' is not a body of " + d.urdf);
  if (!d.head_camera.empty() && m.FindBody(d.head_camera) <= 0)
    throw InputError(Field(d.source, "head_camera") + ": '" + d.head_camera + "' is not a body of " + d.urdf);
  for (const std::string& j : d.base_joints) r->Joint(j, Field(d.source, "base_joints"));
  for (const auto& [j, v] : d.rest_posture) r->Joint(j, Field(d.source, "rest_posture"));
  r->joint_weights = Eigen::VectorXd::Ones(m.nq());
  for (const auto& [j, w] : d.joint_weights) r->joint_weights[r->Joint(j, Field(d.source, "joint_weights"))] = w;
  for (const std::string& j : d.locked_joints) r->locked.push_back(r->Joint(j, Field(d.source, "locked_joints")));
  r->group_of.assign(m.nq(), -1);
  for (const auto& [group, joints] : d.joint_groups) {
    r->group_names.push_back(group);
    for (const std::string& j : joints) {
      const int i = r->Joint(j, Field(d.source, "joint_groups") + ": \"" + group + "\"");
      if (r->group_of[i] >= 0)
        throw InputError(Field(d.source, "joint_groups") + ": joint '" + j + "' is in two groups");
      r->group_of[i] = static_cast<int>(r->group_names.size()) - 1;
    }
  }
  if (std::find(r->group_of.begin(), r->group_of.end(), -1) != r->group_of.end()) {
    r->group_names.push_back("other");
    for (int& g : r->group_of)
      if (g < 0) g = static_cast<int>(r->group_names.size()) - 1;
  }
  for (const auto& [a, b] : d.ignored_pairs)
    for (const std::string& n : {a, b})
      if (n != "*" && m.FindBody(n) < 0)
        throw InputError(Field(d.source, "ignored_pairs") + ": '" + n + "' is not a body of " + d.urdf);
  return r;
}

std::shared_ptr<const Robot> LoadRobot(const std::string& path) {
  if (std::filesystem::path(path).extension() == ".json") return LoadRobot(LoadRobotDescription(path));
  return LoadRobot(BareDescription(path));
}

}  // namespace motif::movement
