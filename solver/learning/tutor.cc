#include "solver/learning/tutor.h"

#include "model/error.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <random>

namespace motif::learning {
namespace {

constexpr double kPi = std::numbers::pi;

double Mj(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
}
double Horizontal(double s) { return Mj((s - 0.15) / 0.7); }
double Vertical(double s) { return Mj(s); }
double Lift(double s) { return Mj(s / 0.35) - Mj((s - 0.65) / 0.35); }
double Envelope(double s) {
  const double v = std::sin(kPi * s);
  return v * v;
}

// The random draw of one demonstration; all zero gives the mean path.
struct Draw {
  Eigen::Vector3d start = Eigen::Vector3d::Zero();  // δ0 (L2 frame)
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();   // δg
  Eigen::Vector2d via = Eigen::Vector2d::Zero();    // δv
  double lift = 0.0;                                 // δH
  double yaw = 0.0;                                  // δψ
  double tip = 0.0, tip_direction = 0.0, tip_via = 0.0;
};

// Bounding box of an object's shapes in its own frame.
void ShapeBounds(const SceneObject& o, Eigen::Vector3d& lo, Eigen::Vector3d& hi) {
  lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  hi = -lo;
  for (const Geometry& g : o.shapes) {
    Eigen::Vector3d half = Eigen::Vector3d::Zero();
    switch (g.kind) {
      case Geometry::Kind::kBox: half = 0.5 * g.size; break;
      case Geometry::Kind::kSphere: half = Eigen::Vector3d::Constant(g.size.x()); break;
      case Geometry::Kind::kCylinder: half = Eigen::Vector3d(g.size.x(), g.size.x(), 0.5 * g.size.y()); break;
      case Geometry::Kind::kCapsule:
        half = Eigen::Vector3d(g.size.x(), g.size.x(), 0.5 * g.size.y() + g.size.x());
        break;
      case Geometry::Kind::kMesh: half = Eigen::Vector3d::Constant(0.5 * g.size.maxCoeff()); break;
    }
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d corner((c & 1 ? 1 : -1) * half.x(), (c & 2 ? 1 : -1) * half.y(), (c & 4 ? 1 : -1) * half.z());
      const Eigen::Vector3d p = g.X_BG * corner;
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  if (o.shapes.empty()) {  // a point object: a small default size
    lo = Eigen::Vector3d(-0.03, -0.03, 0.0);
    hi = Eigen::Vector3d(0.03, 0.03, 0.1);
  }
}

const SceneObject& FindObject(const Scene& scene, const std::string& name, const std::string& option) {
  if (name.empty()) throw InputError(option + ": expected an object name of scene '" + scene.source + "'");
  for (const SceneObject& o : scene.objects)
    if (o.name == name) return o;
  std::string known;
  for (const SceneObject& o : scene.objects) known += (known.empty() ? "" : ", ") + o.name;
  throw InputError(option + ": unknown object '" + name + "' in scene '" + scene.source + "' (objects: " + known + ")");
}

Eigen::Isometry3d WorldPose(const Scene& scene, const SceneObject& o) {
  Eigen::Isometry3d X = o.X_PO;
  std::string parent = o.parent;
  for (std::size_t depth = 0; parent != "world" && !parent.empty() && depth <= scene.objects.size(); ++depth) {
    const SceneObject& p = FindObject(scene, parent, "parent of '" + o.name + "'");
    X = p.X_PO * X;
    parent = p.parent;
  }
  return X;
}

Eigen::Matrix3d Rz(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }
Eigen::Matrix3d Ry(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix(); }

}  // namespace

TutorTask ParseTutorTask(const std::string& text, const std::string& option) {
  if (text == "stack") return TutorTask::kStack;
  if (text == "rotate") return TutorTask::kRotate;
  throw InputError(option + ": unknown task '" + text + "'; expected 'stack' or 'rotate'");
}

const char* TutorTaskName(TutorTask task) { return task == TutorTask::kStack ? "stack" : "rotate"; }

TutorSetup SetupFromScene(const Scene& scene, const std::string& l1, const std::string& l2, TutorTask task) {
  const SceneObject& o1 = FindObject(scene, l1, "--l1");
  const SceneObject& o2 = FindObject(scene, l2, "--l2");
  if (l1 == l2) throw InputError("--l2: '" + l2 + "' is L1 as well; expected two different objects");
  TutorSetup s;
  s.l1 = l1;
  s.l2 = l2;
  s.X_W1 = WorldPose(scene, o1);
  s.X_W2 = WorldPose(scene, o2);
  Eigen::Vector3d lo1, hi1, lo2, hi2;
  ShapeBounds(o1, lo1, hi1);
  ShapeBounds(o2, lo2, hi2);
  if (task == TutorTask::kStack) {
    s.goal = Eigen::Vector3d(0.5 * (lo2.x() + hi2.x()), 0.5 * (lo2.y() + hi2.y()), hi2.z() - lo1.z());
    return s;
  }
  // Rotate: beside L2 on the side facing L1's start, lying along L2's other horizontal axis.
  const Eigen::Vector3d start = s.X_W2.inverse() * s.X_W1.translation();
  const int side = std::abs(start.y()) >= std::abs(start.x()) ? 1 : 0;
  const int along = 1 - side;
  const double radius = 0.5 * std::max(hi1.x() - lo1.x(), hi1.y() - lo1.y());
  const double length = hi1.z() - lo1.z();
  s.goal = Eigen::Vector3d::Zero();
  s.goal[side] = start[side] >= 0.0 ? hi2[side] + radius + 0.02 : lo2[side] - radius - 0.02;
  s.goal[along] = 0.5 * (lo2[along] + hi2[along]) - 0.5 * length;
  // Lying on its side on L2's support: the axis (through L1's origin) one radius above it.
  s.goal.z() = lo2.z() + radius;
  s.tip_direction = along == 0 ? 0.0 : 0.5 * kPi;
  return s;
}

Tutor::Tutor(TutorSetup setup, TutorOptions options) : setup_(std::move(setup)), options_(options) {
  const TutorOptions& o = options_;
  if (o.count < 1) throw InputError("--count: expected at least 1 demonstration, got " + std::to_string(o.count));
  if (!(o.rate > 0.0)) throw InputError("tutor: sample rate must be > 0");
  if (!(o.duration > 0.0)) throw InputError("tutor: duration must be > 0");
  if (!(o.warp >= 0.0 && o.warp < 1.0)) throw InputError("tutor: warp must be in [0, 1)");
  for (double v : {o.duration_spread, o.start_sigma, o.goal_sigma, o.via_sigma, o.via_along, o.lift_sigma, o.yaw_sigma, o.tip_sigma,
                   o.tip_direction_sigma, o.tip_via_sigma, o.noise, o.rotation_noise, o.rest, o.gap})
    if (!(v >= 0.0)) throw InputError("tutor: spreads, noise, rest and gap must be ≥ 0");
  lift_ = o.lift >= 0.0 ? o.lift : (o.task == TutorTask::kStack ? 0.10 : 0.06);
  const Eigen::Matrix3d R_21 = setup_.X_W2.linear().transpose() * setup_.X_W1.linear();
  yaw0_ = std::atan2(R_21(1, 0), R_21(0, 0));
}

Eigen::Vector2d Tutor::CarryDirection() const {
  const Eigen::Vector3d x0 = setup_.X_W2.inverse() * setup_.X_W1.translation();
  const Eigen::Vector2d c = (setup_.goal - x0).head<2>();
  return c.norm() > 1e-9 ? Eigen::Vector2d(c.normalized()) : Eigen::Vector2d::UnitX();
}

Eigen::Matrix2d Tutor::ViaCovariance() const {
  const Eigen::Vector2d c = CarryDirection();
  const Eigen::Vector2d side(-c.y(), c.x());
  const double s2 = options_.via_sigma * options_.via_sigma;
  return s2 * (side * side.transpose() + options_.via_along * options_.via_along * c * c.transpose());
}

TaskSpace Tutor::task_space() const {
  TaskSpace t;
  t.l1 = setup_.l1;
  t.l2 = setup_.l2;
  t.polar = options_.task == TutorTask::kRotate;
  t.axis = 2;
  return t;
}

namespace {

struct PathPoint {
  Eigen::Vector3d p;   // p_21
  Eigen::Matrix3d R;   // R_21
  double theta = 0.0, phi = 0.0;
};

PathPoint Evaluate(const TutorSetup& setup, TutorTask task, double lift, double yaw0, const Draw& d, double s) {
  const Eigen::Vector3d x0 = setup.X_W2.inverse() * setup.X_W1.translation();
  const Eigen::Vector3d& xg = setup.goal;
  const double h = Horizontal(s), v = Vertical(s), l = Lift(s), e = Envelope(s);
  PathPoint out;
  for (int c = 0; c < 2; ++c) out.p[c] = (x0[c] + d.start[c]) * (1.0 - h) + (xg[c] + d.goal[c]) * h + d.via[c] * e;
  out.p.z() = (x0.z() + d.start.z()) * (1.0 - v) + xg.z() * v + (lift + d.lift) * l;
  const Eigen::Matrix3d base = Rz(yaw0 + d.yaw);
  if (task == TutorTask::kStack) {
    out.R = base;
    return out;
  }
  out.theta = (0.5 * kPi + d.tip * e) * h;
  out.phi = setup.tip_direction + d.tip_direction + d.tip_via * e;
  out.R = Rz(out.phi) * Ry(out.theta) * Rz(-out.phi) * base;
  return out;
}

}  // namespace

Eigen::VectorXd Tutor::TrueMean(double s) const {
  const PathPoint p = Evaluate(setup_, options_.task, lift_, yaw0_, Draw{}, s);
  Eigen::VectorXd x(task_space().dim());
  x.head<3>() = p.p;
  if (options_.task == TutorTask::kRotate) {
    x[3] = p.theta;
    x[4] = p.phi;
  }
  return x;
}

Eigen::MatrixXd Tutor::TrueCovariance(double s) const {
  const TutorOptions& o = options_;
  const int d = task_space().dim();
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(d, d);
  const double h = Horizontal(s), l = Lift(s), e = Envelope(s), v = Vertical(s);
  // δ0 = R_W2ᵀ (ε1 − ε2) with horizontal world ε: covariance 2σ² R_W2ᵀ P R_W2.
  const Eigen::Matrix3d R_2W = setup_.X_W2.linear().transpose();
  const Eigen::Matrix3d P = Eigen::Vector3d(1, 1, 0).asDiagonal();
  const Eigen::Matrix3d C0 = 2.0 * o.start_sigma * o.start_sigma * R_2W * P * R_2W.transpose();
  Eigen::Vector3d shape0(1.0 - h, 1.0 - h, 1.0 - v);
  C.topLeftCorner<3, 3>() += shape0.asDiagonal() * C0 * shape0.asDiagonal();
  for (int c = 0; c < 2; ++c) {
    C(c, c) += h * h * o.goal_sigma * o.goal_sigma;
  }
  C.topLeftCorner<2, 2>() += e * e * ViaCovariance();
  C(2, 2) += l * l * o.lift_sigma * o.lift_sigma;
  const Eigen::VectorXd mean = TrueMean(s);
  const double lever = mean.head<3>().squaredNorm();
  const double pos_noise = 2.0 * o.noise * o.noise + (2.0 / 3.0) * o.rotation_noise * o.rotation_noise * lever;
  for (int c = 0; c < 3; ++c) C(c, c) += pos_noise;
  if (o.task == TutorTask::kRotate) {
    const double r2 = o.rotation_noise * o.rotation_noise;
    C(3, 3) += std::pow(e * h * o.tip_sigma, 2) + 2.0 * r2;
    const double sin_theta = std::max(std::sin(mean[3]), kPoleSine);
    C(4, 4) += o.tip_direction_sigma * o.tip_direction_sigma + std::pow(e * o.tip_via_sigma, 2) +
               2.0 * r2 / (sin_theta * sin_theta);
  }
  return C;
}

DemonstrationSet Tutor::Generate(std::vector<std::vector<double>>* phase) const {
  const TutorOptions& o = options_;
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  auto gauss = [&](double sigma) { return sigma * normal(rng); };
  // Several draws in one expression (constructor arguments, the operands of +) come in an
  // unspecified order: GCC drew them last to first, Clang first to last, so the demonstrations
  // (and everything learnt from them) depended on the compiler. Each draw is a statement of its
  // own, in the order GCC's builds have always drawn them (their output is unchanged).
  auto gauss3 = [&](double sigma) {
    const double z = gauss(sigma), y = gauss(sigma), x = gauss(sigma);
    return Eigen::Vector3d(x, y, z);
  };
  auto gauss2 = [&](double sigma) {
    const double y = gauss(sigma), x = gauss(sigma);
    return Eigen::Vector2d(x, y);
  };

  DemonstrationSet set;
  set.source = "tutor";
  set.has_demo_column = !o.continuous;
  if (phase) phase->clear();
  const Eigen::Matrix3d R_W2 = setup_.X_W2.linear();
  const Eigen::Quaterniond q_W2(R_W2);
  Demonstration recording;
  double clock = 0.0;
  const double dt = 1.0 / o.rate;

  auto observe = [&](Demonstration& demo, double t, const Eigen::Vector3d& p, const Eigen::Quaterniond& q,
                     const std::string& name) {
    const Eigen::Vector3d noisy = p + gauss3(o.noise);
    const Eigen::Vector3d w = gauss3(o.rotation_noise);
    Eigen::Quaterniond dq(Eigen::AngleAxisd(w.norm(), w.norm() > 0 ? Eigen::Vector3d(w / w.norm()) : Eigen::Vector3d::UnitZ()));
    Eigen::Quaterniond qn = (q * dq).normalized();
    if (qn.w() < 0.0) qn.coeffs() *= -1.0;
    demo.objects[name].Add(t, noisy, qn);
  };

  for (int m = 0; m < o.count; ++m) {
    // Draw everything of this demonstration first, in a fixed order.
    const Eigen::Vector2d e1 = gauss2(o.start_sigma);
    const Eigen::Vector2d e2 = gauss2(o.start_sigma);
    const Eigen::Vector3d eps1(e1.x(), e1.y(), 0.0), eps2(e2.x(), e2.y(), 0.0);
    Draw d;
    d.start = R_W2.transpose() * (eps1 - eps2);
    d.goal = gauss2(o.goal_sigma);
    {
      const Eigen::Vector2d c = CarryDirection();
      const Eigen::Vector2d side(-c.y(), c.x());
      const double along = gauss(o.via_along * o.via_sigma);
      const double across = gauss(o.via_sigma);
      d.via = side * across + c * along;
    }
    d.lift = gauss(o.lift_sigma);
    d.yaw = gauss(o.yaw_sigma);
    if (o.task == TutorTask::kRotate) {
      d.tip = gauss(o.tip_sigma);
      d.tip_direction = gauss(o.tip_direction_sigma);
      d.tip_via = gauss(o.tip_via_sigma);
    }
    const double T = o.duration * std::clamp(1.0 + gauss(o.duration_spread), 0.6, 1.4);
    const double a = o.warp * uniform(rng);
    const int n = std::max(2, static_cast<int>(std::round(T * o.rate)) + 1);
    const double T_used = (n - 1) * dt;
    const Eigen::Vector3d p_W2 = setup_.X_W2.translation() + eps2;

    Demonstration demo;
    demo.label = std::to_string(m + 1);
    Demonstration& target = o.continuous ? recording : demo;
    std::vector<double> s_of_sample;
    auto pose_at = [&](double s, Eigen::Vector3d& p1, Eigen::Quaterniond& q1) {
      const PathPoint pp = Evaluate(setup_, o.task, lift_, yaw0_, d, s);
      p1 = p_W2 + R_W2 * pp.p;
      q1 = Eigen::Quaterniond(R_W2 * pp.R);
    };
    Eigen::Vector3d p1;
    Eigen::Quaterniond q1;
    if (o.continuous) {
      pose_at(0.0, p1, q1);
      for (double t = 0.0; t < o.rest - 1e-9; t += dt) {
        observe(target, clock + t, p1, q1, setup_.l1);
        observe(target, clock + t, p_W2, q_W2, setup_.l2);
      }
      clock += o.rest;
    }
    for (int i = 0; i < n; ++i) {
      const double u = static_cast<double>(i) / (n - 1);
      const double s = std::clamp(u + a * std::sin(kPi * u) / kPi, 0.0, 1.0);
      s_of_sample.push_back(s);
      pose_at(s, p1, q1);
      observe(target, clock + i * dt, p1, q1, setup_.l1);
      observe(target, clock + i * dt, p_W2, q_W2, setup_.l2);
    }
    clock += T_used;
    if (o.continuous) {
      for (double t = dt; t <= o.rest + 1e-9; t += dt) {
        observe(target, clock + t, p1, q1, setup_.l1);
        observe(target, clock + t, p_W2, q_W2, setup_.l2);
      }
      clock += o.rest + o.gap;
    } else {
      clock += 1.0;  // time between separately recorded demonstrations
      demo.first_line = 0;
      set.demos.push_back(std::move(demo));
    }
    if (phase) phase->push_back(std::move(s_of_sample));
  }
  if (o.continuous) set.demos.push_back(std::move(recording));
  return set;
}

}  // namespace motif::learning
