#include "solver/gaze_cost.h"

#include "model/error.h"

#include <algorithm>
#include <cmath>
#include <set>

namespace motif {

std::vector<int> GazeCost::HeadCoordinates(const Model& model, int camera, const std::vector<int>& keep) {
  if (camera <= 0 || camera >= model.num_bodies() || model.body(camera).is_object)
    throw InputError("gaze: camera body index " + std::to_string(camera) + " is not a robot body");
  std::set<int> shared;
  for (int k : keep) {
    if (k <= 0 || k >= model.num_bodies()) throw InputError("gaze: body index " + std::to_string(k) + " out of range");
    for (int b : model.support(k)) shared.insert(b);
  }
  std::vector<int> head;
  for (int b : model.support(camera)) {
    const int qi = model.body(b).joint.q_index;
    if (qi >= 0 && !shared.count(b)) head.push_back(qi);
  }
  std::sort(head.begin(), head.end());
  head.erase(std::unique(head.begin(), head.end()), head.end());
  return head;
}

GazeCost::GazeCost(const Model& model, int camera, const std::vector<int>& keep, double weight, double saturation)
    : camera_(camera), keep_(keep), head_(HeadCoordinates(model, camera, keep)), weight_(weight), eps_(saturation) {
  if (!(weight >= 0) || !std::isfinite(weight)) throw InputError("gaze: weight: expected a finite number >= 0");
  if (!(saturation > 0) || !std::isfinite(saturation)) throw InputError("gaze: saturation: expected a finite angle > 0 rad");
}

void GazeCost::set_target(int body) {
  if (body < 0) throw InputError("gaze: target body index " + std::to_string(body) + " out of range");
  target_ = body;
  task_ = body > 0 ? std::make_shared<const GazeTask>("gaze", BodyRef::Of(camera_), BodyRef::Of(body)) : nullptr;
}

double GazeCost::DoEvaluate(const Model& model, const Data& data, Eigen::Ref<Eigen::VectorXd> gradient) {
  if (target_ <= 0 || head_.empty() || weight_ == 0.0) return 0.0;
  if (target_ >= model.num_bodies()) throw InputError("gaze: target body index " + std::to_string(target_) + " out of range");
  x_.resize(2);
  J_.resize(2, model.nq());
  task_->Compute(model, data, nullptr, x_, J_, scratch_);
  const double s = std::sqrt(1.0 + x_.squaredNorm() / (eps_ * eps_));
  const Eigen::Vector2d dx = weight_ * x_ / s;  // ∂H/∂x
  for (int i : head_) gradient[i] += dx.dot(J_.col(i));
  return weight_ * eps_ * eps_ * (s - 1.0);
}

}  // namespace motif
