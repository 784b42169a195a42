// motif kin: forward kinematics and Jacobians of named links of any URDF.
#include "model/error.h"
#include "model/input_limits.h"
#include "model/kinematics.h"
#include "service/cli/command.h"
#include "service/cli/util.h"

#include <chrono>
#include <cmath>
#include <cstdio>

namespace motif::cli {
namespace {

struct KinOptions {
  std::string urdf;
  std::string links;
  std::string q;
  bool json = false;
  int repeat = 0;
};

int RunKin(const KinOptions& o) {
  // KDL convention: every non-fixed joint (mimic ones included) is a column.
  LoadOptions load;
  load.couple_mimic = false;
  const Model model = LoadUrdf(o.urdf, load);
  std::vector<int> links;
  for (const std::string& name : SplitList(o.links)) links.push_back(model.BodyIndex(name, "link"));
  if (links.empty()) throw InputError("--links: expected at least one link name");

  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nq());
  std::vector<bool> given(model.nq(), false);
  for (const auto& [name, value] : ParseAssignments(o.q, "--q")) {
    const int i = model.FindCoordinate(name);
    if (i < 0) throw InputError("--q: unknown joint '" + name + "' in '" + o.urdf + "'");
    q[i] = value;
    given[i] = true;
  }
  // A mimic joint that was not given follows its master, as in the robot.
  {
    LoadOptions coupled;
    const Model mimic_model = LoadUrdf(o.urdf, coupled);
    for (const Body& b : mimic_model.bodies()) {
      if (b.joint.mimic_of.empty()) continue;
      const int self = model.FindCoordinate(b.joint.name);
      const int master = model.FindCoordinate(b.joint.mimic_of);
      if (self >= 0 && master >= 0 && !given[self]) q[self] = b.joint.multiplier * q[master] + b.joint.offset;
    }
  }

  Data data(model);
  std::vector<Eigen::MatrixXd> jac(links.size(), Eigen::MatrixXd::Zero(6, model.nq()));
  auto evaluate = [&] {
    ForwardKinematics(model, data, q);
    for (std::size_t k = 0; k < links.size(); ++k) BodyJacobian(model, data, links[k], jac[k]);
  };
  evaluate();
  double mean_s = 0.0;
  if (o.repeat > 0) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int r = 0; r < o.repeat; ++r) evaluate();
    mean_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / o.repeat;
  }

  if (o.json) {
    std::string out = "{\"joints\": [";
    for (int i = 0; i < model.nq(); ++i) out += (i ? ", \"" : "\"") + model.coordinate(i).name + "\"";
    out += "], \"links\": {";
    for (std::size_t k = 0; k < links.size(); ++k) {
      const Iso3& X = data.X_WB[links[k]];
      out += (k ? ", \"" : "\"") + model.body(links[k]).name + "\": {\"position\": [";
      for (int r = 0; r < 3; ++r) out += (r ? ", " : "") + FormatNumber(X.translation()[r]);
      out += "], \"rotation\": [";
      for (int r = 0; r < 3; ++r) {
        out += r ? ", [" : "[";
        for (int c = 0; c < 3; ++c) out += (c ? ", " : "") + FormatNumber(X.linear()(r, c));
        out += "]";
      }
      out += "], \"jacobian\": [";
      for (int r = 0; r < 6; ++r) {
        out += r ? ", [" : "[";
        for (int c = 0; c < model.nq(); ++c) out += (c ? ", " : "") + FormatNumber(jac[k](r, c));
        out += "]";
      }
      out += "]}";
    }
    out += "}}\n";
    std::fputs(out.c_str(), stdout);
    if (o.repeat > 0)
      std::fprintf(stderr, "mean time of one evaluation over %d: %.3f us\n", o.repeat, mean_s * 1e6);
    return 0;
  }
  std::printf("robot '%s': %d bodies, %d joints (columns)\n", model.name().c_str(), model.num_bodies(), model.nq());
  for (std::size_t k = 0; k < links.size(); ++k) {
    const Iso3& X = data.X_WB[links[k]];
    std::printf("\n%s\n  position  % .9f % .9f % .9f\n  rotation", model.body(links[k]).name.c_str(),
                X.translation().x(), X.translation().y(), X.translation().z());
    for (int r = 0; r < 3; ++r)
      std::printf("%s% .9f % .9f % .9f\n", r ? "            " : "  ", X.linear()(r, 0), X.linear()(r, 1),
                  X.linear()(r, 2));
    std::printf("  jacobian (rows vx vy vz wx wy wz; columns in joint order)\n");
    for (int r = 0; r < 6; ++r) {
      std::printf("   ");
      for (int c = 0; c < model.nq(); ++c) std::printf(" % .5f", jac[k](r, c));
      std::printf("\n");
    }
  }
  if (o.repeat > 0) std::printf("\nmean time of one evaluation over %d: %.3f us\n", o.repeat, mean_s * 1e6);
  return 0;
}

Runner Setup(CLI::App& app) {
  auto o = std::make_shared<KinOptions>();
  app.add_option("urdf", o->urdf, "URDF file")->required();
  app.add_option("--links", o->links, "comma-separated link names to report")->required();
  app.add_option("--q", o->q, "joint values name=value,... (radians/metres; joints not given are 0)");
  app.add_flag("--json", o->json,
               "print {\"joints\": [...], \"links\": {name: {position, rotation, jacobian}}}; "
               "root link = world, x_root = R x_link + p, Jacobian of the link origin, rows vx vy vz wx wy wz");
  app.add_option("--repeat", o->repeat, "also time N evaluations (all body poses + the requested Jacobians)")
      ->check(CLI::Range(0L, limits::kMaxRepeat));
  return [o] { return RunKin(*o); };
}

MOTIF_COMMAND("kin", "forward kinematics and geometric Jacobians of links of a URDF", Setup);

}  // namespace
}  // namespace motif::cli
