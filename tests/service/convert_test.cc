// IDL <-> request/result conversions (service/dds/convert.h): exact round trips, and
// validation that names the field. No DDS traffic: only the generated C types.
#include "model/error.h"
#include "service/dds/convert.h"
#include "service/dds/worker.h"
#include "service/regression.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace motif::dds {
namespace {

RequestHeader Header(const std::string& id) {
  RequestHeader h;
  h.request_id = id;
  h.client_id = "t";
  return h;
}

Catalogue TestCatalogue() {
  Catalogue c;
  c.AddRobot("humanoid", movement::DefaultRobotDescriptionPath());
  c.AddPrimitives(DefaultPrimitiveDirectory());
  c.AddScenes(SceneDirectory());
  return c;
}

void ExpectSameIso(const Iso3& a, const Iso3& b, const std::string& what) {
  EXPECT_EQ(a.matrix(), b.matrix()) << what;
}

void ExpectSameRequest(const MovementRequest& a, const MovementRequest& b) {
  EXPECT_EQ(a.name, b.name);
  // An empty robot is the bundled humanoid's description; the server names it by its path.
  const auto robot = [](const std::string& r) { return r.empty() ? movement::DefaultRobotDescriptionPath() : r; };
  EXPECT_EQ(robot(a.robot), robot(b.robot));
  EXPECT_EQ(a.hand, b.hand);
  EXPECT_EQ(a.have_q0, b.have_q0);
  EXPECT_EQ(a.q0, b.q0);
  EXPECT_EQ(a.attach, b.attach);
  EXPECT_EQ(a.lock, b.lock);
  EXPECT_EQ(a.viapoints, b.viapoints);
  EXPECT_EQ(a.duration, b.duration);
  EXPECT_EQ(a.dt, b.dt);
  EXPECT_EQ(a.w_imitation, b.w_imitation);
  EXPECT_EQ(a.w_collision, b.w_collision);
  EXPECT_EQ(a.w_joint_limits, b.w_joint_limits);
  EXPECT_EQ(a.w_final, b.w_final);
  EXPECT_EQ(a.w_smoothness, b.w_smoothness);
  EXPECT_EQ(a.margin, b.margin);
  EXPECT_EQ(a.clearance, b.clearance);
  EXPECT_EQ(a.collision, b.collision);
  EXPECT_EQ(a.bound_position, b.bound_position);
  EXPECT_EQ(a.bound_angle, b.bound_angle);
  EXPECT_EQ(a.solver.name, b.solver.name);
  EXPECT_EQ(a.solver.max_iterations, b.solver.max_iterations);
  EXPECT_EQ(a.solver.time_limit, b.solver.time_limit);
  EXPECT_EQ(a.solver.tolerance, b.solver.tolerance);
  EXPECT_EQ(a.solver.extra, b.solver.extra);
  EXPECT_EQ(a.gradient, b.gradient);
  EXPECT_EQ(a.seed, b.seed);
  // Scene: every object, pose matrix bit for bit.
  EXPECT_EQ(a.scene.q0, b.scene.q0);
  ASSERT_EQ(a.scene.objects.size(), b.scene.objects.size());
  for (std::size_t i = 0; i < a.scene.objects.size(); ++i) {
    const SceneObject &x = a.scene.objects[i], &y = b.scene.objects[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.role, y.role);
    EXPECT_EQ(x.parent, y.parent);
    EXPECT_EQ(x.saliency, y.saliency);
    EXPECT_EQ(x.mass, y.mass);
    EXPECT_EQ(x.symmetry, y.symmetry) << x.name;
    ExpectSameIso(x.X_PO, y.X_PO, x.name + " pose");
    ASSERT_EQ(x.X_OGrasp.has_value(), y.X_OGrasp.has_value());
    if (x.X_OGrasp) ExpectSameIso(*x.X_OGrasp, *y.X_OGrasp, x.name + " grasp");
    ASSERT_EQ(x.shapes.size(), y.shapes.size());
    for (std::size_t k = 0; k < x.shapes.size(); ++k) {
      EXPECT_EQ(x.shapes[k].kind, y.shapes[k].kind);
      EXPECT_EQ(x.shapes[k].size, y.shapes[k].size);
      ExpectSameIso(x.shapes[k].X_BG, y.shapes[k].X_BG, x.name + " shape");
    }
  }
  // Primitive: every number.
  const learning::Primitive &p = a.primitive, &q = b.primitive;
  EXPECT_EQ(p.name, q.name);
  EXPECT_EQ(p.task.l1, q.task.l1);
  EXPECT_EQ(p.task.l2, q.task.l2);
  EXPECT_EQ(p.task.l2_symmetry, q.task.l2_symmetry);
  EXPECT_EQ(p.task.polar, q.task.polar);
  EXPECT_EQ(p.task.axis, q.task.axis);
  EXPECT_EQ(p.duration, q.duration);
  EXPECT_EQ(p.time, q.time);
  EXPECT_EQ(p.mean, q.mean);
  ASSERT_EQ(p.covariance.size(), q.covariance.size());
  for (std::size_t n = 0; n < p.covariance.size(); ++n) EXPECT_EQ(p.covariance[n], q.covariance[n]);
  EXPECT_EQ(p.gmm.weights, q.gmm.weights);
  ASSERT_EQ(p.gmm.means.size(), q.gmm.means.size());
  for (std::size_t k = 0; k < p.gmm.means.size(); ++k) {
    EXPECT_EQ(p.gmm.means[k], q.gmm.means[k]);
    EXPECT_EQ(p.gmm.covariances[k], q.gmm.covariances[k]);
  }
  EXPECT_EQ(p.demos, q.demos);
  EXPECT_EQ(p.bic_components, q.bic_components);
  EXPECT_EQ(p.bic_values, q.bic_values);
}

TEST(Convert, ShippedRequestsRoundTripExactly) {
  const Catalogue cat = TestCatalogue();
  for (const std::string& path : ShippedRequests()) {
    SCOPED_TRACE(path);
    MovementRequest r = LoadRequest(path);
    if (r.lock.empty()) r.lock = {"head_pan", "head_tilt"};  // every field travels, also one the files leave out
    Sample<motif_MovementRequest> s(&motif_MovementRequest_desc);
    RequestToIdl(r, Header("t/1"), s.get());
    const MovementRequest back = RequestFromIdl(*s, cat);
    ExpectSameRequest(r, back);
    // And once more through the form the worker processes receive (JSON text).
    const PortableRequest pr = PortableFromIdl(*s, cat);
    const PortableRequest text{nlohmann::json::parse(pr.request.dump()), nlohmann::json::parse(pr.poses.dump())};
    ExpectSameRequest(r, Materialise(text, "worker"));
  }
}

TEST(Convert, SceneAndPrimitiveByName) {
  const Catalogue cat = TestCatalogue();
  const MovementRequest r = LoadRequest(ShippedRequests().front());
  Sample<motif_MovementRequest> s(&motif_MovementRequest_desc);
  RequestToIdl(r, Header("t/2"), s.get());
  dds_free(s->primitive_name);
  s->primitive_name = dds_string_dup("stack");
  const MovementRequest back = RequestFromIdl(*s, cat);
  EXPECT_EQ(back.primitive.mean, cat.primitives.at("stack").mean);
  dds_free(s->primitive_name);
  s->primitive_name = dds_string_dup("no_such_primitive");
  try {
    RequestFromIdl(*s, cat);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("primitive_name"), std::string::npos) << e.what();
  }
}

// Each case breaks one field; the message must name it.
TEST(Convert, InvalidFieldsAreNamed) {
  const Catalogue cat = TestCatalogue();
  const MovementRequest r = LoadRequest(ShippedRequests().front());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    const char* field;
    std::function<void(motif_MovementRequest&)> edit;
  };
  const std::vector<Case> cases = {
      {"dt", [](motif_MovementRequest& s) { s.dt = -0.01; }},
      {"dt", [&](motif_MovementRequest& s) { s.dt = nan; }},
      {"viapoints", [](motif_MovementRequest& s) { s.viapoints = 0; }},
      {"viapoints", [](motif_MovementRequest& s) { s.viapoints = 1000000; }},
      {"collision", [&](motif_MovementRequest& s) { s.weights.collision = INFINITY; }},
      {"robot", [](motif_MovementRequest& s) { s.robot = dds_string_dup("r2d2"); }},
      {"hand", [](motif_MovementRequest& s) { s.hand = dds_string_dup("third_hand"); }},
      {"primitive.mean", [](motif_MovementRequest& s) { s.primitive.mean._length -= 1; }},
      {"scene.objects[0].pose", [&](motif_MovementRequest& s) { s.scene.objects._buffer[0].pose.position[1] = nan; }},
      {"rotation", [](motif_MovementRequest& s) { s.scene.objects._buffer[0].pose.rotation[0] = 2.0; }},
      {"deadline", [](motif_MovementRequest& s) { s.deadline = -1; }},
      {"solver.time_limit", [](motif_MovementRequest& s) { s.solver.time_limit = 1e9; }},
      {"request_id", [](motif_MovementRequest& s) { s.request_id[0] = 0; }},
  };
  for (const Case& c : cases) {
    Sample<motif_MovementRequest> s(&motif_MovementRequest_desc);
    RequestToIdl(r, Header("t/3"), s.get());
    if (std::string(c.field) == "robot") dds_free(s->robot);
    if (std::string(c.field) == "hand") dds_free(s->hand);
    c.edit(*s.get());
    try {
      RequestFromIdl(*s, cat);
      ADD_FAILURE() << c.field << ": expected InputError";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos) << c.field << ": " << e.what();
    }
    if (std::string(c.field) == "primitive.mean") s->primitive.mean._length += 1;  // free the whole buffer
  }
}

TEST(Convert, ResultRoundTripIsExact) {
  MovementRequest r = LoadRequest(ShippedRequests().front());
  r.solver.max_iterations = 2;
  auto session = BuildSession(r);
  const nlohmann::json result = SolveRequest(*session);
  Sample<motif_MovementResult> s(&motif_MovementResult_desc);
  ResultToIdl(result, "t/4", "t", "server", 0.5, s.get());
  const nlohmann::json back = ResultFromIdl(*s);
  EXPECT_EQ(result.dump(), back.dump());

  const nlohmann::json invalid = InvalidResult("x", "request 'x': \"dt\": expected ...");
  Sample<motif_MovementResult> si(&motif_MovementResult_desc);
  ResultToIdl(invalid, "t/5", "t", "server", 0.0, si.get());
  EXPECT_EQ(invalid.dump(), ResultFromIdl(*si).dump());
  EXPECT_EQ(si->status, motif_STATUS_INVALID_INPUT);
}

// "converged" is reported only when the clearance and the joint limits hold.
TEST(Convert, RecheckBeforeConverged) {
  nlohmann::json r{{"status", "converged"}, {"message", "ok"}, {"clearance", 0.02}, {"min_clearance", 0.03},
                   {"joint_limit_margin", 0.01}};
  RecheckResult(r);
  EXPECT_EQ(r["status"], "converged");
  r["min_clearance"] = 0.01;
  RecheckResult(r);
  EXPECT_EQ(r["status"], "clearance not held");
  EXPECT_NE(r["message"].get<std::string>().find("clearance"), std::string::npos);
  r = {{"status", "converged"}, {"clearance", 0.02}, {"min_clearance", nullptr}, {"joint_limit_margin", -0.001}};
  RecheckResult(r);
  EXPECT_EQ(r["status"], "joint limit crossed");
  EXPECT_NE(r["message"].get<std::string>().find("joint limit"), std::string::npos);
  // A re-check pair that did not hold wins over the overall minimum.
  r = {{"status", "converged"}, {"clearance", 0.02}, {"min_clearance", 0.05}, {"joint_limit_margin", 0.1},
       {"check", {{"held", false}, {"distance", 0.01}}}};
  RecheckResult(r);
  EXPECT_EQ(r["status"], "clearance not held");
  r = {{"status", "iteration limit"}, {"clearance", 0.02}, {"min_clearance", 0.0}, {"joint_limit_margin", -1}};
  RecheckResult(r);
  EXPECT_EQ(r["status"], "iteration limit");
}

}  // namespace
}  // namespace motif::dds
