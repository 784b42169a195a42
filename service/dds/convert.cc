#include "service/dds/convert.h"

#include "model/error.h"

#include <Eigen/Geometry>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <set>

namespace motif::dds {
namespace {

using nlohmann::json;
constexpr double kInf = std::numeric_limits<double>::infinity();

// ---- writing generated C types: every buffer and string is allocated with dds_alloc /
// dds_string_dup, so dds_sample_free(DDS_FREE_CONTENTS) releases it.

void Put(char*& dst, const std::string& s) { dst = dds_string_dup(s.c_str()); }

template <class Seq>
auto* Allocate(Seq& seq, std::size_t n) {
  using E = std::remove_pointer_t<decltype(seq._buffer)>;
  seq._buffer = n ? static_cast<E*>(dds_alloc(n * sizeof(E))) : nullptr;
  if (n) std::memset(static_cast<void*>(seq._buffer), 0, n * sizeof(E));
  seq._length = seq._maximum = static_cast<uint32_t>(n);
  seq._release = true;
  return seq._buffer;
}

template <class Seq, class V>
void PutNumbers(Seq& seq, const V& values) {
  auto* b = Allocate(seq, values.size());
  for (std::size_t i = 0; i < values.size(); ++i) b[i] = values[i];
}

template <class Seq>
void PutStrings(Seq& seq, const std::vector<std::string>& values) {
  auto* b = Allocate(seq, values.size());
  for (std::size_t i = 0; i < values.size(); ++i) Put(b[i], values[i]);
}

void PutPose(const Iso3& X, motif_Pose& p) {
  for (int i = 0; i < 3; ++i) p.position[i] = X.translation()[i];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) p.rotation[3 * r + c] = X.linear()(r, c);
}

template <class Seq>
void PutNamedValues(Seq& seq, const std::vector<std::pair<std::string, double>>& values) {
  auto* b = Allocate(seq, values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    Put(b[i].name, values[i].first);
    b[i].value = values[i].second;
  }
}

// ---- reading, with the service limits

std::string Field(const std::string& source, const std::string& field) { return source + ": \"" + field + "\""; }

std::string Text(const char* s, const std::string& source, const std::string& field, int max = Limits::kMaxText) {
  const std::string t = Str(s);
  if (t.size() > static_cast<std::size_t>(max))
    throw InputError(Field(source, field) + ": expected at most " + std::to_string(max) +
                     " characters, got " + std::to_string(t.size()));
  return t;
}

template <class Seq>
uint32_t Length(const Seq& seq, uint32_t max, const std::string& source, const std::string& field) {
  if (seq._length > max)
    throw InputError(Field(source, field) + ": expected at most " + std::to_string(max) + " entries, got " +
                     std::to_string(seq._length));
  if (seq._length > 0 && seq._buffer == nullptr) throw InputError(Field(source, field) + ": no data");
  return seq._length;
}

template <class Seq>
std::vector<double> Doubles(const Seq& seq, uint32_t max, const std::string& source, const std::string& field) {
  const uint32_t n = Length(seq, max, source, field);
  return std::vector<double>(seq._buffer, seq._buffer + n);
}

// Row-major r × c from a flat sequence that must have exactly r·c entries.
json Nested(const std::vector<double>& flat, std::size_t rows, std::size_t cols, const std::string& source,
            const std::string& field) {
  if (flat.size() != rows * cols)
    throw InputError(Field(source, field) + ": expected " + std::to_string(rows) + " x " + std::to_string(cols) +
                     " = " + std::to_string(rows * cols) + " numbers, got " + std::to_string(flat.size()));
  json out = json::array();
  for (std::size_t r = 0; r < rows; ++r)
    out.push_back(std::vector<double>(flat.begin() + static_cast<long>(r * cols),
                                      flat.begin() + static_cast<long>((r + 1) * cols)));
  return out;
}

Iso3 PoseFromIdl(const motif_Pose& p, const std::string& source, const std::string& field) {
  Iso3 X = Iso3::Identity();
  for (int i = 0; i < 3; ++i) X.translation()[i] = p.position[i];
  Mat3 R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = p.rotation[3 * r + c];
  if (!X.translation().allFinite() || !R.allFinite())
    throw InputError(Field(source, field) + ": expected finite numbers in position and rotation");
  if ((R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff() > 1e-6 || R.determinant() < 0)
    throw InputError(Field(source, field) + ": \"rotation\": expected an orthonormal matrix with determinant +1 "
                                            "(within 1e-6)");
  X.linear() = R;
  return X;
}

json Flat12(const Iso3& X) {
  json a = json::array();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) a.push_back(X.linear()(r, c));
    a.push_back(X.translation()[r]);
  }
  return a;
}

Iso3 FromFlat12(const json& a) {
  Iso3 X = Iso3::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) X.linear()(r, c) = a.at(4 * r + c).get<double>();
    X.translation()[r] = a.at(4 * r + 3).get<double>();
  }
  return X;
}

// A pose in scene JSON (the exact matrix travels beside it in PortableRequest::poses).
json PoseJson(const Iso3& X) {
  const Eigen::Quaterniond q(Mat3(X.linear()));
  const Eigen::Quaterniond n = q.normalized();
  return json{{"xyz", std::vector<double>{X.translation()[0], X.translation()[1], X.translation()[2]}},
              {"quat", std::vector<double>{n.w(), n.x(), n.y(), n.z()}}};
}

json ShapeJson(const Geometry& g) {
  json s{{"pose", PoseJson(g.X_BG)}};
  switch (g.kind) {
    case Geometry::Kind::kBox:
      s["type"] = "box";
      s["size"] = std::vector<double>{g.size[0], g.size[1], g.size[2]};
      break;
    case Geometry::Kind::kSphere:
      s["type"] = "sphere";
      s["radius"] = g.size[0];
      break;
    case Geometry::Kind::kCylinder:
    case Geometry::Kind::kCapsule:
      s["type"] = g.kind == Geometry::Kind::kCylinder ? "cylinder" : "capsule";
      s["radius"] = g.size[0];
      s["length"] = g.size[1];
      break;
    case Geometry::Kind::kMesh:
      throw InputError("scene: mesh shapes cannot be sent over DDS");
  }
  return s;
}

// The scene file's name of a symmetry.
const char* SymmetryName(ObjectSymmetry symmetry) {
  switch (symmetry) {
    case ObjectSymmetry::kAxial:
      return "axial";
    case ObjectSymmetry::kSpherical:
      return "spherical";
    case ObjectSymmetry::kNone:
      break;
  }
  return "none";
}

// Scene struct → scene JSON + exact poses.
void ScenePortable(const Scene& scene, json& scene_json, json& poses) {
  scene_json = json::object();
  if (!scene.name.empty()) scene_json["name"] = scene.name;
  if (!scene.description.empty()) scene_json["description"] = scene.description;
  if (!scene.q0.empty()) scene_json["robot"]["q0"] = scene.q0;
  scene_json["objects"] = json::array();
  poses = json::object();
  for (const SceneObject& o : scene.objects) {
    json oj{{"name", o.name}, {"role", SceneRoleName(o.role)}, {"pose", PoseJson(o.X_PO)}, {"parent", o.parent},
            {"saliency", o.saliency}, {"mass", o.mass}, {"symmetry", SymmetryName(o.symmetry)},
            {"shapes", json::array()}};
    json pj{{"pose", Flat12(o.X_PO)}, {"grasp", nullptr}, {"shapes", json::array()}};
    if (o.X_OGrasp) {
      oj["grasp"] = PoseJson(*o.X_OGrasp);
      pj["grasp"] = Flat12(*o.X_OGrasp);
    }
    for (const Geometry& g : o.shapes) {
      oj["shapes"].push_back(ShapeJson(g));
      pj["shapes"].push_back(Flat12(g.X_BG));
    }
    scene_json["objects"].push_back(oj);
    poses[o.name] = pj;
  }
}

json PrimitiveJson(const learning::Primitive& p) { return json::parse(learning::FormatPrimitive(p)); }

std::string SolverName(const char* s) { return Str(s).empty() ? "ipopt" : Str(s); }

}  // namespace

// ---- Catalogue

std::string DefaultPrimitiveDirectory() { return std::string(MOTIF_SERVICE_DIR) + "/requests"; }

void Catalogue::AddRobot(const std::string& name, const std::string& urdf) {
  robots[name] = urdf;
  models[name] = SharedRobot(urdf);
}

void Catalogue::AddPrimitives(const std::string& dir) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(dir)) throw InputError("--primitives: '" + dir + "' is not a directory");
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string file = e.path().filename().string();
    const std::string suffix = ".primitive.json";
    if (file.size() > suffix.size() && file.compare(file.size() - suffix.size(), suffix.size(), suffix) == 0)
      primitives[file.substr(0, file.size() - suffix.size())] = learning::LoadPrimitive(e.path().string());
  }
}

void Catalogue::AddScenes(const std::string& dir) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(dir)) throw InputError("--scenes: '" + dir + "' is not a directory");
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".json") scenes[e.path().stem().string()] = LoadScene(e.path().string());
}

// ---- requests

void RequestToIdl(const MovementRequest& r, const RequestHeader& h, motif_MovementRequest* out) {
  Put(out->request_id, h.request_id);
  Put(out->client_id, h.client_id);
  Put(out->server_id, h.server_id);
  Put(out->name, r.name);
  Put(out->robot, h.robot);
  Put(out->scene_name, h.scene_name);
  // The scene: always filled (a server given scene_name ignores it).
  motif_Scene& s = out->scene;
  Put(s.name, r.scene.name);
  Put(s.description, r.scene.description);
  PutNamedValues(s.q0, {r.scene.q0.begin(), r.scene.q0.end()});
  auto* objects = Allocate(s.objects, r.scene.objects.size());
  for (std::size_t i = 0; i < r.scene.objects.size(); ++i) {
    const SceneObject& o = r.scene.objects[i];
    motif_SceneObject& so = objects[i];
    Put(so.name, o.name);
    Put(so.role, SceneRoleName(o.role));
    Put(so.parent, o.parent);
    PutPose(o.X_PO, so.pose);
    so.has_grasp = o.X_OGrasp.has_value();
    PutPose(o.X_OGrasp.value_or(Iso3::Identity()), so.grasp);
    so.saliency = o.saliency;
    so.mass = o.mass;
    Put(so.symmetry, SymmetryName(o.symmetry));
    auto* shapes = Allocate(so.shapes, o.shapes.size());
    for (std::size_t k = 0; k < o.shapes.size(); ++k) {
      const Geometry& g = o.shapes[k];
      switch (g.kind) {
        case Geometry::Kind::kBox: shapes[k].kind = motif_SHAPE_BOX; break;
        case Geometry::Kind::kSphere: shapes[k].kind = motif_SHAPE_SPHERE; break;
        case Geometry::Kind::kCylinder: shapes[k].kind = motif_SHAPE_CYLINDER; break;
        case Geometry::Kind::kCapsule: shapes[k].kind = motif_SHAPE_CAPSULE; break;
        case Geometry::Kind::kMesh: throw InputError("scene object '" + o.name + "': mesh shapes cannot be sent over DDS");
      }
      for (int j = 0; j < 3; ++j) shapes[k].size[j] = g.size[j];
      PutPose(g.X_BG, shapes[k].pose);
    }
  }
  out->have_q0 = r.have_q0;
  PutNamedValues(out->q0, {r.q0.begin(), r.q0.end()});
  auto* attach = Allocate(out->attach, r.attach.size());
  for (std::size_t i = 0; i < r.attach.size(); ++i) {
    Put(attach[i].body, r.attach[i].first);
    Put(attach[i].parent, r.attach[i].second);
  }
  PutStrings(out->lock, r.lock);
  Put(out->hand, r.hand);
  Put(out->primitive_name, h.primitive_name);
  const learning::Primitive& p = r.primitive;
  motif_Primitive& pi = out->primitive;
  Put(pi.name, p.name);
  Put(pi.l1, p.task.l1);
  Put(pi.l2, p.task.l2);
  Put(pi.l2_symmetry, p.task.l2_symmetry == learning::Symmetry::kNone ? "" : learning::SymmetryName(p.task.l2_symmetry));
  pi.polar = p.task.polar;
  pi.axis = p.task.axis;
  pi.duration = p.duration;
  PutNumbers(pi.time, p.time);
  {
    std::vector<double> mean, cov;
    for (int n = 0; n < p.mean.rows(); ++n)
      for (int c = 0; c < p.mean.cols(); ++c) mean.push_back(p.mean(n, c));
    for (const Eigen::MatrixXd& S : p.covariance)
      for (int a = 0; a < S.rows(); ++a)
        for (int b = 0; b < S.cols(); ++b) cov.push_back(S(a, b));
    PutNumbers(pi.mean, mean);
    PutNumbers(pi.covariance, cov);
    std::vector<double> w(p.gmm.weights.data(), p.gmm.weights.data() + p.gmm.weights.size()), means, covs;
    for (const Eigen::VectorXd& m : p.gmm.means) means.insert(means.end(), m.data(), m.data() + m.size());
    for (const Eigen::MatrixXd& S : p.gmm.covariances)
      for (int a = 0; a < S.rows(); ++a)
        for (int b = 0; b < S.cols(); ++b) covs.push_back(S(a, b));
    PutNumbers(pi.gmm_weights, w);
    PutNumbers(pi.gmm_means, means);
    PutNumbers(pi.gmm_covariances, covs);
  }
  pi.demos = p.demos;
  PutNumbers(pi.bic_components, p.bic_components);
  PutNumbers(pi.bic_values, p.bic_values);

  out->viapoints = r.viapoints;
  out->duration = r.duration;
  out->dt = r.dt;
  out->weights = {r.w_imitation, r.w_collision, r.w_joint_limits, r.w_final, r.w_smoothness};
  out->margin = r.margin;
  out->clearance = r.clearance;
  Put(out->collision, movement::CollisionPolicyName(r.collision));
  out->bound_position = r.bound_position;
  out->bound_angle = r.bound_angle;
  Put(out->solver.name, r.solver.name);
  out->solver.max_iterations = r.solver.max_iterations;
  out->solver.time_limit = r.solver.time_limit;
  out->solver.tolerance = r.solver.tolerance;
  out->solver.gradient =
      r.gradient == opt::GradientMode::kAdjoint ? motif_GRADIENT_ADJOINT : motif_GRADIENT_FINITE_DIFFERENCE;
  auto* options = Allocate(out->solver.options, r.solver.extra.size());
  std::size_t i = 0;
  for (const auto& [k, v] : r.solver.extra) {
    Put(options[i].key, k);
    Put(options[i].value, v);
    ++i;
  }
  out->deadline = h.deadline;
  out->seed = r.seed;
}

RequestHeader HeaderFromIdl(const motif_MovementRequest& in) {
  RequestHeader h;
  h.request_id = Str(in.request_id);
  h.client_id = Str(in.client_id);
  h.server_id = Str(in.server_id);
  h.robot = Str(in.robot);
  h.scene_name = Str(in.scene_name);
  h.primitive_name = Str(in.primitive_name);
  h.deadline = in.deadline;
  return h;
}

PortableRequest PortableFromIdl(const motif_MovementRequest& in, const Catalogue& cat) {
  const std::string id = Text(in.request_id, "request", "request_id");
  const std::string src = "request '" + id + "'";
  if (id.empty()) throw InputError(Field(src, "request_id") + ": expected a non-empty id");
  Text(in.client_id, src, "client_id");
  Text(in.server_id, src, "server_id");
  PortableRequest pr;
  json& j = pr.request;
  j["name"] = Text(in.name, src, "name").empty() ? id : Str(in.name);

  const std::string robot = Text(in.robot, src, "robot").empty() ? cat.default_robot : Str(in.robot);
  const auto rit = cat.robots.find(robot);
  if (rit == cat.robots.end()) {
    std::string list;
    for (const auto& [n, p] : cat.robots) list += (list.empty() ? "" : ", ") + n;
    throw InputError(Field(src, "robot") + ": unknown robot '" + robot + "' (this server serves: " + list + ")");
  }
  j["robot"] = rit->second;

  // Scene.
  const std::string scene_name = Text(in.scene_name, src, "scene_name");
  if (!scene_name.empty()) {
    const auto sit = cat.scenes.find(scene_name);
    if (sit == cat.scenes.end()) throw InputError(Field(src, "scene_name") + ": unknown scene '" + scene_name + "'");
    ScenePortable(sit->second, j["scene"], pr.poses);
  } else {
    const motif_Scene& s = in.scene;
    json sj = json::object();
    if (!Text(s.name, src, "scene.name").empty()) sj["name"] = Str(s.name);
    if (!Text(s.description, src, "scene.description", Limits::kMaxDescription).empty()) sj["description"] = Str(s.description);
    const uint32_t nq = Length(s.q0, Limits::kMaxJoints, src, "scene.q0");
    for (uint32_t i = 0; i < nq; ++i) {
      const std::string n = Text(s.q0._buffer[i].name, src, "scene.q0[" + std::to_string(i) + "].name");
      if (sj.contains("robot") && sj["robot"]["q0"].contains(n))
        throw InputError(Field(src, "scene.q0") + ": joint '" + n + "' given twice");
      sj["robot"]["q0"][n] = s.q0._buffer[i].value;
    }
    sj["objects"] = json::array();
    pr.poses = json::object();
    const uint32_t no = Length(s.objects, Limits::kMaxObjects, src, "scene.objects");
    for (uint32_t i = 0; i < no; ++i) {
      const motif_SceneObject& o = s.objects._buffer[i];
      const std::string f = "scene.objects[" + std::to_string(i) + "]";
      const std::string name = Text(o.name, src, f + ".name");
      if (pr.poses.contains(name)) throw InputError(Field(src, f + ".name") + ": object '" + name + "' given twice");
      json oj{{"name", name}};
      if (!Text(o.role, src, f + ".role").empty()) oj["role"] = Str(o.role);
      if (!Text(o.parent, src, f + ".parent").empty()) oj["parent"] = Str(o.parent);
      const Iso3 X = PoseFromIdl(o.pose, src, f + ".pose");
      oj["pose"] = PoseJson(X);
      json pj{{"pose", Flat12(X)}, {"grasp", nullptr}, {"shapes", json::array()}};
      if (o.has_grasp) {
        const Iso3 G = PoseFromIdl(o.grasp, src, f + ".grasp");
        oj["grasp"] = PoseJson(G);
        pj["grasp"] = Flat12(G);
      }
      oj["saliency"] = o.saliency;
      oj["mass"] = o.mass;
      if (!Text(o.symmetry, src, f + ".symmetry").empty()) oj["symmetry"] = Str(o.symmetry);
      oj["shapes"] = json::array();
      const uint32_t ns = Length(o.shapes, Limits::kMaxShapes, src, f + ".shapes");
      for (uint32_t k = 0; k < ns; ++k) {
        const motif_Shape& sh = o.shapes._buffer[k];
        const std::string fk = f + ".shapes[" + std::to_string(k) + "]";
        Geometry g;
        switch (sh.kind) {
          case motif_SHAPE_BOX: g.kind = Geometry::Kind::kBox; break;
          case motif_SHAPE_SPHERE: g.kind = Geometry::Kind::kSphere; break;
          case motif_SHAPE_CYLINDER: g.kind = Geometry::Kind::kCylinder; break;
          case motif_SHAPE_CAPSULE: g.kind = Geometry::Kind::kCapsule; break;
          default:
            throw InputError(Field(src, fk + ".kind") + ": expected SHAPE_BOX, SHAPE_SPHERE, SHAPE_CYLINDER or "
                                                        "SHAPE_CAPSULE, got " + std::to_string(static_cast<int>(sh.kind)));
        }
        g.size = Vec3(sh.size[0], sh.size[1], sh.size[2]);
        g.X_BG = PoseFromIdl(sh.pose, src, fk + ".pose");
        oj["shapes"].push_back(ShapeJson(g));
        pj["shapes"].push_back(Flat12(g.X_BG));
      }
      sj["objects"].push_back(oj);
      pr.poses[name] = pj;
    }
    j["scene"] = sj;
  }

  if (in.have_q0) {
    j["q0"] = json::object();
    const uint32_t n = Length(in.q0, Limits::kMaxJoints, src, "q0");
    for (uint32_t i = 0; i < n; ++i) {
      const std::string name = Text(in.q0._buffer[i].name, src, "q0[" + std::to_string(i) + "].name");
      if (j["q0"].contains(name)) throw InputError(Field(src, "q0") + ": joint '" + name + "' given twice");
      j["q0"][name] = in.q0._buffer[i].value;
    }
  } else if (in.q0._length > 0) {
    throw InputError(Field(src, "q0") + ": given, but have_q0 is false (expected an empty q0 for a preparatory reach)");
  }
  const uint32_t na = Length(in.attach, Limits::kMaxAttach, src, "attach");
  if (na > 0) {
    j["attach"] = json::object();
    for (uint32_t i = 0; i < na; ++i) {
      const std::string b = Text(in.attach._buffer[i].body, src, "attach[" + std::to_string(i) + "].body");
      if (j["attach"].contains(b)) throw InputError(Field(src, "attach") + ": body '" + b + "' given twice");
      j["attach"][b] = Text(in.attach._buffer[i].parent, src, "attach[" + std::to_string(i) + "].parent");
    }
  }
  const uint32_t nl = Length(in.lock, Limits::kMaxJoints, src, "lock");
  if (nl > 0) {
    j["lock"] = json::array();
    for (uint32_t i = 0; i < nl; ++i) j["lock"].push_back(Text(in.lock._buffer[i], src, "lock[" + std::to_string(i) + "]"));
  }
  if (!Text(in.hand, src, "hand").empty()) j["hand"] = Str(in.hand);

  // Primitive.
  const std::string primitive_name = Text(in.primitive_name, src, "primitive_name");
  if (!primitive_name.empty()) {
    const auto pit = cat.primitives.find(primitive_name);
    if (pit == cat.primitives.end())
      throw InputError(Field(src, "primitive_name") + ": unknown primitive '" + primitive_name + "'");
    j["primitive"] = PrimitiveJson(pit->second);
  } else {
    const motif_Primitive& p = in.primitive;
    const std::string f = "primitive";
    json pj{{"format", "motif.primitive/1"}, {"name", Text(p.name, src, f + ".name")}};
    pj["task"]["linked_objects"]["L1"] = Text(p.l1, src, f + ".l1");
    const std::string l2 = Text(p.l2, src, f + ".l2");
    if (!l2.empty()) pj["task"]["linked_objects"]["L2"] = l2;
    pj["task"]["frame"] = l2.empty() ? "world" : "L2";
    const std::string symmetry = Text(p.l2_symmetry, src, f + ".l2_symmetry");
    if (!symmetry.empty()) pj["task"]["l2_symmetry"] = symmetry;
    if (p.polar && (p.axis < 0 || p.axis > 2))
      throw InputError(Field(src, f + ".axis") + ": expected 0 (x), 1 (y) or 2 (z), got " + std::to_string(p.axis));
    pj["task"]["components"] = p.polar ? std::vector<std::string>{"x", "y", "z", "theta", "phi"}
                                       : std::vector<std::string>{"x", "y", "z"};
    if (p.polar) pj["task"]["polar_axis"] = p.axis == 0 ? "x" : p.axis == 1 ? "y" : "z";
    const std::size_t d = p.polar ? 5 : 3, D = d + 1;
    pj["duration"] = p.duration;
    const std::vector<double> time = Doubles(p.time, Limits::kMaxPrimitiveSteps, src, f + ".time");
    const std::size_t N = time.size();
    pj["steps"] = N;
    pj["time"] = time;
    pj["mean"] = Nested(Doubles(p.mean, Limits::kMaxPrimitiveSteps * 5, src, f + ".mean"), N, d, src, f + ".mean");
    const std::vector<double> cov =
        Doubles(p.covariance, Limits::kMaxPrimitiveSteps * 25, src, f + ".covariance");
    if (cov.size() != N * d * d)
      throw InputError(Field(src, f + ".covariance") + ": expected N x d x d = " + std::to_string(N * d * d) +
                       " numbers, got " + std::to_string(cov.size()));
    pj["covariance"] = json::array();
    for (std::size_t n = 0; n < N; ++n)
      pj["covariance"].push_back(
          Nested(std::vector<double>(cov.begin() + static_cast<long>(n * d * d), cov.begin() + static_cast<long>((n + 1) * d * d)),
                 d, d, src, f + ".covariance"));
    const std::vector<double> w = Doubles(p.gmm_weights, Limits::kMaxGmmComponents, src, f + ".gmm_weights");
    const std::size_t K = w.size();
    json g{{"weights", w}};
    std::vector<std::string> dims{"s", "x", "y", "z"};
    if (p.polar) dims.insert(dims.end(), {"theta", "phi"});
    g["dimensions"] = dims;
    g["means"] = Nested(Doubles(p.gmm_means, Limits::kMaxGmmComponents * 6, src, f + ".gmm_means"), K, D, src,
                        f + ".gmm_means");
    const std::vector<double> gc =
        Doubles(p.gmm_covariances, Limits::kMaxGmmComponents * 36, src, f + ".gmm_covariances");
    if (gc.size() != K * D * D)
      throw InputError(Field(src, f + ".gmm_covariances") + ": expected K x D x D = " + std::to_string(K * D * D) +
                       " numbers, got " + std::to_string(gc.size()));
    g["covariances"] = json::array();
    for (std::size_t k = 0; k < K; ++k)
      g["covariances"].push_back(
          Nested(std::vector<double>(gc.begin() + static_cast<long>(k * D * D), gc.begin() + static_cast<long>((k + 1) * D * D)),
                 D, D, src, f + ".gmm_covariances"));
    pj["gmm"] = g;
    pj["demos"] = p.demos;
    const uint32_t nb = Length(p.bic_components, Limits::kMaxBic, src, f + ".bic_components");
    if (nb > 0 || p.bic_values._length > 0) {
      if (p.bic_values._length != nb)
        throw InputError(Field(src, f + ".bic_values") + ": expected as many entries as bic_components (" +
                         std::to_string(nb) + "), got " + std::to_string(p.bic_values._length));
      pj["bic"]["components"] = std::vector<int>(p.bic_components._buffer, p.bic_components._buffer + nb);
      pj["bic"]["values"] = Doubles(p.bic_values, Limits::kMaxBic, src, f + ".bic_values");
    }
    j["primitive"] = pj;
  }

  if (in.viapoints < 1 || in.viapoints > Limits::kMaxViaPoints)
    throw InputError(Field(src, "viapoints") + ": expected an integer in [1, " + std::to_string(Limits::kMaxViaPoints) +
                     "], got " + std::to_string(in.viapoints));
  j["viapoints"] = in.viapoints;
  if (in.duration != 0.0) j["duration"] = in.duration;
  j["dt"] = in.dt;
  j["weights"] = {{"imitation", in.weights.imitation},
                  {"collision", in.weights.collision},
                  {"joint_limits", in.weights.joint_limits},
                  {"final_target", in.weights.final_target},
                  {"smoothness", in.weights.smoothness}};
  j["margin"] = in.margin;
  j["clearance"] = in.clearance;
  if (!Text(in.collision, src, "collision").empty()) j["collision"] = Str(in.collision);
  j["bounds"] = {{"position", in.bound_position}, {"angle", in.bound_angle}};

  json sv = json::object();
  sv["name"] = SolverName(in.solver.name);
  if (in.solver.max_iterations < 1 || in.solver.max_iterations > Limits::kMaxIterations)
    throw InputError(Field(src, "solver.max_iterations") + ": expected an integer in [1, " +
                     std::to_string(Limits::kMaxIterations) + "], got " + std::to_string(in.solver.max_iterations));
  sv["max_iterations"] = in.solver.max_iterations;
  if (!(in.solver.time_limit >= 0 && in.solver.time_limit <= Limits::kMaxTimeLimit))
    throw InputError(Field(src, "solver.time_limit") + ": expected a number in [0, " +
                     std::to_string(static_cast<int>(Limits::kMaxTimeLimit)) + "] s (0: the limit), got " +
                     std::to_string(in.solver.time_limit));
  sv["time_limit"] = in.solver.time_limit == 0.0 ? Limits::kMaxTimeLimit : in.solver.time_limit;
  sv["tolerance"] = in.solver.tolerance;
  if (in.solver.gradient != motif_GRADIENT_ADJOINT && in.solver.gradient != motif_GRADIENT_FINITE_DIFFERENCE)
    throw InputError(Field(src, "solver.gradient") + ": expected GRADIENT_ADJOINT or GRADIENT_FINITE_DIFFERENCE");
  sv["gradient"] = in.solver.gradient == motif_GRADIENT_ADJOINT ? "adjoint" : "finite-difference";
  const uint32_t nopt = Length(in.solver.options, Limits::kMaxOptions, src, "solver.options");
  if (nopt > 0) {
    sv["options"] = json::object();
    for (uint32_t i = 0; i < nopt; ++i) {
      const std::string k = Text(in.solver.options._buffer[i].key, src, "solver.options[" + std::to_string(i) + "].key");
      if (k.empty()) throw InputError(Field(src, "solver.options[" + std::to_string(i) + "].key") + ": expected a name");
      sv["options"][k] = Text(in.solver.options._buffer[i].value, src, "solver.options[" + std::to_string(i) + "].value");
    }
  }
  j["solver"] = sv;
  if (!(std::isfinite(in.deadline) && in.deadline >= 0 && in.deadline <= Limits::kMaxDeadline))
    throw InputError(Field(src, "deadline") + ": expected a number in [0, " +
                     std::to_string(static_cast<int>(Limits::kMaxDeadline)) + "] s, got " + std::to_string(in.deadline));
  j["seed"] = in.seed;
  return pr;
}

MovementRequest Materialise(const PortableRequest& pr, const std::string& source) {
  MovementRequest r = ParseRequest(pr.request, source, "/");
  for (SceneObject& o : r.scene.objects) {
    if (!pr.poses.contains(o.name)) continue;
    const json& p = pr.poses.at(o.name);
    o.X_PO = FromFlat12(p.at("pose"));
    if (!p.at("grasp").is_null()) o.X_OGrasp = FromFlat12(p.at("grasp"));
    const json& shapes = p.at("shapes");
    for (std::size_t k = 0; k < o.shapes.size() && k < shapes.size(); ++k) o.shapes[k].X_BG = FromFlat12(shapes[k]);
  }
  if (r.duration / r.dt > Limits::kMaxHorizonSteps)
    throw InputError(source + ": \"duration\"/\"dt\": expected at most " + std::to_string(Limits::kMaxHorizonSteps) +
                     " horizon steps, got " + std::to_string(static_cast<long long>(r.duration / r.dt)));
  return r;
}

MovementRequest RequestFromIdl(const motif_MovementRequest& in, const Catalogue& cat) {
  return ValidateIdl(in, cat, nullptr);
}

MovementRequest ValidateIdl(const motif_MovementRequest& in, const Catalogue& cat, PortableRequest* portable) {
  PortableRequest pr = PortableFromIdl(in, cat);
  const std::string src = "request '" + Str(in.request_id) + "'";
  MovementRequest r = Materialise(pr, src);
  if (portable) *portable = std::move(pr);
  // Names the server can check without building a session.
  const std::string robot = Str(in.robot).empty() ? cat.default_robot : Str(in.robot);
  const auto mit = cat.models.find(robot);
  if (mit != cat.models.end()) {
    const movement::Robot& robot_loaded = *mit->second;
    const Model& m = robot_loaded.model;
    std::set<std::string> bodies;
    for (int b = 0; b < m.num_bodies(); ++b) bodies.insert(m.body(b).name);
    for (const SceneObject& o : r.scene.objects) bodies.insert(o.name);
    for (const auto& [n, v] : r.q0)
      if (m.FindCoordinate(n) < 0) throw InputError(Field(src, "q0") + ": unknown joint '" + n + "'");
    for (const auto& [n, v] : r.scene.q0)
      if (m.FindCoordinate(n) < 0) throw InputError(Field(src, "scene.q0") + ": unknown joint '" + n + "'");
    for (const std::string& n : r.lock)
      if (m.FindCoordinate(n) < 0) throw InputError(Field(src, "lock") + ": unknown joint '" + n + "'");
    // A hand (and an attach parent) is a hand name of the robot description or a body.
    auto hand_known = [&](const std::string& name) {
      return robot_loaded.description.FindHand(name) != nullptr || bodies.count(name) > 0;
    };
    auto hand_list = [&] {
      std::string list;
      for (const movement::HandDescription& h : robot_loaded.description.hands)
        list += (list.empty() ? "" : ", ") + h.name;
      return list.empty() ? std::string("none: name a body") : list;
    };
    if (!r.hand.empty() && !hand_known(r.hand))
      throw InputError(Field(src, "hand") + ": unknown hand or body '" + r.hand + "' (hands of robot '" + robot +
                       "': " + hand_list() + ")");
    for (const auto& [b, p] : r.attach) {
      if (!bodies.count(b)) throw InputError(Field(src, "attach") + ": unknown body '" + b + "'");
      if (!hand_known(p))
        throw InputError(Field(src, "attach") + ": '" + b + "': unknown parent '" + p + "' (a hand: " + hand_list() +
                         ", or a body)");
    }
  }
  return r;
}

// ---- results

motif_Status StatusFromName(const std::string& s) {
  if (s == "converged") return motif_STATUS_CONVERGED;
  if (s == "iteration limit") return motif_STATUS_ITERATION_LIMIT;
  if (s == "time limit") return motif_STATUS_TIME_LIMIT;
  if (s == "invalid input") return motif_STATUS_INVALID_INPUT;
  if (s == "cancelled") return motif_STATUS_CANCELLED;
  if (s == "rejected") return motif_STATUS_REJECTED;
  if (s == "stalled") return motif_STATUS_STALLED;
  if (s == "clearance not held") return motif_STATUS_CLEARANCE_NOT_HELD;
  if (s == "joint limit crossed") return motif_STATUS_JOINT_LIMIT_CROSSED;
  return motif_STATUS_FAILED;
}

const char* StatusName(motif_Status s) {
  switch (s) {
    case motif_STATUS_CONVERGED: return "converged";
    case motif_STATUS_ITERATION_LIMIT: return "iteration limit";
    case motif_STATUS_TIME_LIMIT: return "time limit";
    case motif_STATUS_FAILED: return "failed";
    case motif_STATUS_INVALID_INPUT: return "invalid input";
    case motif_STATUS_CANCELLED: return "cancelled";
    case motif_STATUS_REJECTED: return "rejected";
    case motif_STATUS_STALLED: return "stalled";
    case motif_STATUS_CLEARANCE_NOT_HELD: return "clearance not held";
    case motif_STATUS_JOINT_LIMIT_CROSSED: return "joint limit crossed";
  }
  return "failed";
}

namespace {

double Num(const json& j, const char* key, double fallback = kInf) {
  if (!j.is_object() || !j.contains(key) || !j.at(key).is_number()) return fallback;
  return j.at(key).get<double>();
}

long long Int(const json& j, const char* key) {
  if (!j.is_object() || !j.contains(key) || !j.at(key).is_number()) return 0;
  return j.at(key).get<long long>();
}

std::string TextOf(const json& j, const char* key) {
  if (!j.is_object() || !j.contains(key) || !j.at(key).is_string()) return "";
  return j.at(key).get<std::string>();
}

const json& At(const json& j, const char* key) {
  static const json kNull;
  return j.is_object() && j.contains(key) ? j.at(key) : kNull;
}

std::vector<double> List(const json& a) {
  std::vector<double> out;
  if (!a.is_array()) return out;
  for (const json& v : a) out.push_back(v.is_number() ? v.get<double>() : kInf);
  return out;
}

std::vector<double> Flatten(const json& rows) {
  std::vector<double> out;
  if (!rows.is_array()) return out;
  for (const json& r : rows) {
    const std::vector<double> l = List(r);
    out.insert(out.end(), l.begin(), l.end());
  }
  return out;
}

std::vector<std::string> Strings(const json& a) {
  std::vector<std::string> out;
  if (!a.is_array()) return out;
  for (const json& v : a) out.push_back(v.is_string() ? v.get<std::string>() : "");
  return out;
}

json Finite(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

template <class Seq>
json ListJson(const Seq& s) {
  json out = json::array();
  for (uint32_t i = 0; i < s._length; ++i) out.push_back(Finite(s._buffer[i]));
  return out;
}

template <class Seq>
json RowsJson(const Seq& s, std::size_t cols) {
  json out = json::array();
  if (cols == 0) return out;
  for (uint32_t r = 0; r + cols <= s._length; r += static_cast<uint32_t>(cols))
    out.push_back(std::vector<double>(s._buffer + r, s._buffer + r + cols));
  return out;
}

template <class Seq>
std::vector<std::string> StringsOf(const Seq& s) {
  std::vector<std::string> out;
  for (uint32_t i = 0; i < s._length; ++i) out.push_back(Str(s._buffer[i]));
  return out;
}

template <class Seq>
json CostJson(const Seq& s) {
  json out = json::object();
  for (uint32_t i = 0; i < s._length; ++i) out[Str(s._buffer[i].name)] = s._buffer[i].value;
  return out;
}

std::vector<std::pair<std::string, double>> CostPairs(const json& c) {
  std::vector<std::pair<std::string, double>> out;
  if (!c.is_object()) return out;
  for (auto it = c.begin(); it != c.end(); ++it) out.emplace_back(it.key(), it->is_number() ? it->get<double>() : kInf);
  return out;
}

}  // namespace

void ResultToIdl(const json& r, const std::string& request_id, const std::string& client_id,
                 const std::string& server_id, double server_time_s, motif_MovementResult* out) {
  Put(out->request_id, request_id);
  Put(out->client_id, client_id);
  Put(out->server_id, server_id);
  Put(out->name, TextOf(r, "name"));
  out->status = StatusFromName(TextOf(r, "status"));
  out->solver_status = StatusFromName(r.contains("solver_status") ? TextOf(r, "solver_status") : TextOf(r, "status"));
  Put(out->message, TextOf(r, "message"));
  Put(out->solver, TextOf(r, "solver"));
  out->gradient = TextOf(r, "gradient") == "finite-difference" ? motif_GRADIENT_FINITE_DIFFERENCE : motif_GRADIENT_ADJOINT;
  PutNamedValues(out->cost, CostPairs(At(r, "cost")));
  PutNamedValues(out->initial_cost, CostPairs(At(r, "initial_cost")));
  const json& v = At(r, "viapoints");
  PutNumbers(out->viapoint_times, List(At(v, "times")));
  PutStrings(out->components, Strings(At(v, "components")));
  PutNumbers(out->viapoints, Flatten(At(v, "values")));
  const json& tr = At(r, "trajectory");
  PutStrings(out->joints, Strings(At(tr, "joints")));
  PutNumbers(out->t, List(At(tr, "t")));
  PutNumbers(out->q, Flatten(At(tr, "q")));
  const json& tt = At(r, "task_trajectory");
  Put(out->task_frame, TextOf(tt, "frame"));
  PutNumbers(out->task_x, Flatten(At(tt, "x")));
  PutNumbers(out->task_initial_x, Flatten(At(tt, "initial_x")));
  PutNumbers(out->task_mean, Flatten(At(tt, "mean")));
  PutNumbers(out->task_std, Flatten(At(tt, "std")));
  const json& ct = At(r, "clearance_trajectory");
  out->has_clearance_trajectory = ct.is_object();
  PutNumbers(out->clearance_initial, List(At(ct, "initial")));
  PutNumbers(out->clearance_optimised, List(At(ct, "optimised")));
  out->has_clearance_pairs = At(r, "min_clearance").is_number();
  out->min_clearance = Num(r, "min_clearance");
  out->initial_min_clearance = Num(r, "initial_min_clearance");
  const json& ck = At(r, "check");
  out->has_check = ck.is_object();
  Put(out->check.body_a, TextOf(ck, "body_a"));
  Put(out->check.body_b, TextOf(ck, "body_b"));
  out->check.pairs = static_cast<int32_t>(Int(ck, "pairs"));
  out->check.distance = Num(ck, "distance");
  out->check.required = Num(ck, "required", 0.0);
  out->check.time = Num(ck, "time", 0.0);
  out->check.intended_contact = ck.is_object() && ck.value("intended_contact", false);
  out->check.held = ck.is_object() && ck.value("held", false);
  out->clearance = Num(r, "clearance", 0.0);
  out->margin = Num(r, "margin", 0.0);
  out->joint_limit_margin = Num(r, "joint_limit_margin");
  {
    const json& gm = At(r, "joint_limit_margins");
    auto* g = Allocate(out->joint_limit_margins, gm.is_object() ? gm.size() : 0);
    std::size_t i = 0;
    if (gm.is_object())
      for (auto it = gm.begin(); it != gm.end(); ++it, ++i) {
        Put(g[i].group, it.key());
        Put(g[i].joint, TextOf(*it, "joint"));
        g[i].margin = Num(*it, "margin");
        g[i].time = Num(*it, "time", 0.0);
      }
  }
  const json& st = At(r, "stats");
  out->stats.iterations = static_cast<int32_t>(Int(st, "iterations"));
  out->stats.evaluations = static_cast<int32_t>(Int(st, "evaluations"));
  out->stats.gradient_evaluations = static_cast<int32_t>(Int(st, "gradient_evaluations"));
  out->stats.wall_time_s = Num(st, "wall_time_s", 0.0);
  out->stats.server_time_s = server_time_s;
  PutNumbers(out->history, List(At(r, "history")));
  out->prepare_error = Num(r, "prepare_error", 0.0);
  const json& ro = At(r, "rollout");
  out->rollout.steps = static_cast<int32_t>(Int(ro, "steps"));
  out->rollout.dt = Num(ro, "dt", 0.0);
  out->rollout.scaled_steps = static_cast<int32_t>(Int(ro, "scaled_steps"));
  out->rollout.saturated_steps = static_cast<int32_t>(Int(ro, "saturated_steps"));
  out->rollout.clamped_steps = static_cast<int32_t>(Int(ro, "clamped_steps"));
  out->seed = Int(r, "seed");
}

json ResultFromIdl(const motif_MovementResult& in) {
  json r{{"name", Str(in.name)}, {"status", StatusName(in.status)}, {"message", Str(in.message)}};
  // Header-only results (invalid input, rejected, cancelled before solving).
  if (in.joints._length == 0 && in.t._length == 0 && in.cost._length == 0) return r;
  const std::vector<std::string> components = StringsOf(in.components);
  const std::size_t d = components.size(), nq = in.joints._length;
  r["solver_status"] = StatusName(in.solver_status);
  r["solver"] = Str(in.solver);
  r["gradient"] = in.gradient == motif_GRADIENT_FINITE_DIFFERENCE ? "finite-difference" : "adjoint";
  r["cost"] = CostJson(in.cost);
  r["initial_cost"] = CostJson(in.initial_cost);
  r["viapoints"] = {{"times", ListJson(in.viapoint_times)}, {"components", components}, {"values", RowsJson(in.viapoints, d)}};
  r["trajectory"] = {{"t", ListJson(in.t)}, {"joints", StringsOf(in.joints)}, {"q", RowsJson(in.q, nq)}};
  r["task_trajectory"] = {{"components", components},
                          {"frame", Str(in.task_frame)},
                          {"x", RowsJson(in.task_x, d)},
                          {"initial_x", RowsJson(in.task_initial_x, d)},
                          {"mean", RowsJson(in.task_mean, d)},
                          {"std", RowsJson(in.task_std, d)}};
  if (in.has_clearance_trajectory)
    r["clearance_trajectory"] = {{"initial", ListJson(in.clearance_initial)}, {"optimised", ListJson(in.clearance_optimised)}};
  else
    r["clearance_trajectory"] = nullptr;
  r["min_clearance"] = in.has_clearance_pairs ? Finite(in.min_clearance) : json("no pair checked");
  if (in.has_check)
    r["check"] = {{"pairs", in.check.pairs},
                  {"body_a", Str(in.check.body_a)},
                  {"body_b", Str(in.check.body_b)},
                  {"distance", Finite(in.check.distance)},
                  {"required", in.check.required},
                  {"time", in.check.time},
                  {"intended_contact", in.check.intended_contact},
                  {"held", in.check.held}};
  else
    r["check"] = "no pair checked";
  r["initial_min_clearance"] = Finite(in.initial_min_clearance);
  r["clearance"] = in.clearance;
  r["margin"] = in.margin;
  r["joint_limit_margin"] = Finite(in.joint_limit_margin);
  json margins = json::object();
  for (uint32_t i = 0; i < in.joint_limit_margins._length; ++i) {
    const motif_GroupMargin& g = in.joint_limit_margins._buffer[i];
    margins[Str(g.group)] = Str(g.joint).empty() ? json("no limited joint")
                                                 : json{{"joint", Str(g.joint)}, {"margin", Finite(g.margin)}, {"time", g.time}};
  }
  r["joint_limit_margins"] = margins;
  r["stats"] = {{"iterations", in.stats.iterations},
                {"evaluations", in.stats.evaluations},
                {"gradient_evaluations", in.stats.gradient_evaluations},
                {"wall_time_s", in.stats.wall_time_s}};
  r["history"] = ListJson(in.history);
  r["prepare_error"] = in.prepare_error;
  r["rollout"] = {{"steps", in.rollout.steps},
                  {"dt", in.rollout.dt},
                  {"scaled_steps", in.rollout.scaled_steps},
                  {"saturated_steps", in.rollout.saturated_steps},
                  {"clamped_steps", in.rollout.clamped_steps}};
  r["seed"] = in.seed;
  return r;
}

}  // namespace motif::dds
