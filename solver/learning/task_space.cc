#include "solver/learning/task_space.h"

#include "model/error.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace motif::learning {

std::vector<std::string> TaskSpace::ComponentNames() const {
  std::vector<std::string> names = {"x", "y", "z"};
  if (polar) {
    names.push_back("theta");
    names.push_back("phi");
  }
  return names;
}

std::string TaskSpace::AxisName() const { return axis == 0 ? "x" : axis == 1 ? "y" : "z"; }

const char* SymmetryName(Symmetry s) {
  switch (s) {
    case Symmetry::kNone: return "none";
    case Symmetry::kAxial: return "axial";
    case Symmetry::kSpherical: return "spherical";
  }
  return "?";
}

Symmetry ParseSymmetry(const std::string& name, const std::string& where) {
  for (Symmetry s : {Symmetry::kNone, Symmetry::kAxial, Symmetry::kSpherical})
    if (name == SymmetryName(s)) return s;
  throw InputError(where + ": expected \"none\", \"axial\" or \"spherical\", got \"" + name + "\"");
}

double TaskFrameHeading(Symmetry s, const Eigen::Isometry3d& X_W2, const Eigen::Vector3d& p_W1) {
  const Eigen::Vector3d d = p_W1 - X_W2.translation();
  const Eigen::Vector3d a = s == Symmetry::kAxial ? Eigen::Vector3d(X_W2.linear().transpose() * d) : d;
  if (s == Symmetry::kNone || std::hypot(a.x(), a.y()) < 1e-3) return 0.0;
  return std::atan2(a.y(), a.x());
}

Eigen::Matrix3d TaskFrameRotation(Symmetry s, const Eigen::Matrix3d& R_W2, double heading) {
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  switch (s) {
    case Symmetry::kNone: return R_W2;
    case Symmetry::kAxial: return R_W2 * Rz;
    case Symmetry::kSpherical: return Rz;
  }
  return R_W2;
}

std::vector<bool> TaskSpace::AngleComponents() const {
  std::vector<bool> out;
  for (const std::string& n : ComponentNames()) out.push_back(n == "theta" || n == "phi");
  return out;
}

std::vector<bool> TaskSpace::WrappedComponents() const {
  std::vector<bool> out;
  for (const std::string& n : ComponentNames()) out.push_back(n == "phi");
  return out;
}

namespace {

// Pose of L2 at time t (identity for the world).
Eigen::Isometry3d ReferencePose(const Track* l2, double t) {
  return l2 ? l2->PoseAt(t) : Eigen::Isometry3d::Identity();
}

}  // namespace

TaskTrajectory ProjectDemonstration(const Demonstration& demo, const TaskSpace& space, const std::string& source) {
  const Track& l1 = demo.Object(space.l1, source);
  const Track* l2 = space.l2.empty() ? nullptr : &demo.Object(space.l2, source);
  if (l1.size() < 2)
    throw InputError(source + ":" + std::to_string(demo.first_line) + ": demo '" + demo.label + "' has " +
                     std::to_string(l1.size()) + " sample of '" + space.l1 + "'; expected at least 2");
  TaskTrajectory out;
  out.label = demo.label;
  const int n = l1.size();
  const int d = space.dim();
  out.t.resize(n);
  out.x.resize(n, d);
  std::vector<bool> defined(n, true);
  const Symmetry symmetry = l2 ? space.l2_symmetry : Symmetry::kNone;
  const double heading = TaskFrameHeading(symmetry, ReferencePose(l2, l1.t[0]), l1.p[0]);
  for (int i = 0; i < n; ++i) {
    const Eigen::Isometry3d X_W2 = ReferencePose(l2, l1.t[i]);
    const Eigen::Matrix3d R_2W = TaskFrameRotation(symmetry, X_W2.linear(), heading).transpose();
    out.t[i] = l1.t[i] - l1.t.front();
    out.x.block<1, 3>(i, 0) = (R_2W * (l1.p[i] - X_W2.translation())).transpose();
    if (!space.polar) continue;
    const Eigen::Vector3d a = R_2W * (l1.q[i] * Eigen::Vector3d::Unit(space.axis));
    const double rho = std::hypot(a.x(), a.y());
    out.x(i, 3) = std::atan2(rho, a.z());
    defined[i] = rho >= kPoleSine;
    out.x(i, 4) = defined[i] ? std::atan2(a.y(), a.x()) : 0.0;
  }
  if (space.polar) {
    // Unwrap φ over the defined samples, then hold it across the undefined ones.
    int last = -1;
    for (int i = 0; i < n; ++i) {
      if (!defined[i]) continue;
      if (last >= 0) {
        double delta = out.x(i, 4) - out.x(last, 4);
        delta -= 2.0 * std::numbers::pi * std::round(delta / (2.0 * std::numbers::pi));
        out.x(i, 4) = out.x(last, 4) + delta;
      }
      last = i;
    }
    // Undefined samples take the next defined value; trailing ones the last defined value.
    int next = -1;
    for (int i = n - 1; i >= 0; --i) {
      if (defined[i]) next = i;
      else if (next >= 0) out.x(i, 4) = out.x(next, 4);
    }
    for (int i = last + 1; last >= 0 && i < n; ++i) out.x(i, 4) = out.x(last, 4);
  }
  return out;
}

std::vector<TaskTrajectory> ProjectDemonstrations(const std::vector<Demonstration>& demos, const TaskSpace& space,
                                                  const std::string& source) {
  std::vector<TaskTrajectory> out;
  out.reserve(demos.size());
  for (const Demonstration& d : demos) out.push_back(ProjectDemonstration(d, space, source));
  if (space.polar && !out.empty()) {
    const double two_pi = 2.0 * std::numbers::pi;
    double ref = out.front().x.col(4).mean();
    const double shift0 = two_pi * std::round(ref / two_pi);
    out.front().x.col(4).array() -= shift0;
    ref -= shift0;
    for (std::size_t k = 1; k < out.size(); ++k) {
      const double shift = two_pi * std::round((out[k].x.col(4).mean() - ref) / two_pi);
      out[k].x.col(4).array() -= shift;
    }
  }
  return out;
}

Eigen::Vector3d AxisTravel(const std::vector<Demonstration>& demos, const std::string& l1, const std::string& l2,
                           const std::string& source) {
  Eigen::Vector3d travel = Eigen::Vector3d::Zero();
  if (demos.empty()) return travel;
  for (const Demonstration& d : demos) {
    const Track& t1 = d.Object(l1, source);
    const Track* t2 = l2.empty() ? nullptr : &d.Object(l2, source);
    Eigen::Matrix3d start = Eigen::Matrix3d::Identity();
    Eigen::Vector3d largest = Eigen::Vector3d::Zero();
    for (int i = 0; i < t1.size(); ++i) {
      const Eigen::Matrix3d R_21 = ReferencePose(t2, t1.t[i]).linear().transpose() * t1.q[i].toRotationMatrix();
      if (i == 0) start = R_21;
      for (int a = 0; a < 3; ++a) {
        const double c = std::clamp(start.col(a).dot(R_21.col(a)), -1.0, 1.0);
        largest[a] = std::max(largest[a], std::acos(c));
      }
    }
    travel += largest;
  }
  return travel / static_cast<double>(demos.size());
}

TaskSpace ChooseTaskSpace(const std::vector<Demonstration>& demos, const std::string& l1, const std::string& l2,
                          const std::string& source, double min_rotation) {
  TaskSpace space;
  space.l1 = l1;
  space.l2 = l2;
  const Eigen::Vector3d travel = AxisTravel(demos, l1, l2, source);
  const double top = travel.maxCoeff();
  if (top <= min_rotation) return space;
  space.polar = true;
  for (int a : {2, 0, 1})
    if (travel[a] >= 0.9 * top) {
      space.axis = a;
      break;
    }
  return space;
}

}  // namespace motif::learning
