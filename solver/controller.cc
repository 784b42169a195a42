#include "solver/controller.h"

#include "model/error.h"

#include <cmath>

namespace motif {

Controller::Controller(const Model& model, const ControllerOptions& options)
    : model_(&model), options_(options), data_(model), ik_(model, options.ik) {
  if (!(options.feedback_gain > 0.0 && options.feedback_gain <= 1.0))
    throw InputError("controller options: feedback_gain must be in (0, 1], got " +
                     std::to_string(options.feedback_gain));
  q_ = NeutralConfiguration(model);
  qdot_.setZero(model.nq());
  grad_.setZero(model.nq());
  dq_.setZero(model.nq());
  SetTasks({});
}

void Controller::AddSecondaryCost(std::shared_ptr<SecondaryCost> cost) {
  if (!cost) throw InputError("controller: secondary cost is null");
  costs_.push_back(std::move(cost));
}

void Controller::ClearSecondaryCosts() { costs_.clear(); }

void Controller::CheckState(const Eigen::Ref<const Eigen::VectorXd>& q, const char* what) const {
  const int n = model_->nq();
  if (q.size() != n)
    throw InputError(std::string("controller ") + what + ": expected q of size " + std::to_string(n) + ", got " +
                     std::to_string(q.size()));
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(q[i]))
      throw InputError(std::string("controller ") + what + ": joint '" + model_->coordinate(i).name + "' is not finite");
    const double lo = ik_.lower()[i], hi = ik_.upper()[i];
    if (q[i] < lo - 1e-9 || q[i] > hi + 1e-9)
      throw InputError(std::string("controller ") + what + ": joint '" + model_->coordinate(i).name + "' at " +
                       std::to_string(q[i]) + " is outside its limits [" + std::to_string(lo) + ", " +
                       std::to_string(hi) + "]");
  }
}

void Controller::EvaluateTasks(bool jacobian) {
  ForwardKinematics(*model_, data_, q_);
  for (std::size_t i = 0; i < tasks_.size(); ++i) {
    const Task& t = *tasks_[i];
    const int o = offsets_[i], d = t.dim();
    if (jacobian)
      t.Compute(*model_, data_, links_, x_.segment(o, d), J_.middleRows(o, d));
    else
      t.Value(*model_, data_, links_, x_.segment(o, d));
  }
}

void Controller::CurrentTaskValues(Eigen::Ref<Eigen::VectorXd> x) {
  if (x.size() != m_)
    throw InputError("controller: expected task values of size " + std::to_string(m_) + ", got " +
                     std::to_string(x.size()));
  EvaluateTasks(false);
  x = x_;
}

void Controller::Reset(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qdot) {
  CheckState(q, "reset");
  if (qdot.size() != 0 && qdot.size() != model_->nq())
    throw InputError("controller reset: expected qdot of size " + std::to_string(model_->nq()) + " (or empty), got " +
                     std::to_string(qdot.size()));
  if (!qdot.allFinite()) throw InputError("controller reset: qdot is not finite");
  q_ = q.cwiseMax(ik_.lower()).cwiseMin(ik_.upper());
  if (qdot.size() == 0)
    qdot_.setZero();
  else
    qdot_ = qdot;
  EvaluateTasks(true);
  e_.noalias() = J_ * qdot_;  // e_ as scratch for the reference velocity
  attractor_.Reset(x_, e_);
  e_.setZero();
  dq_.setZero();
  grad_.setZero();
  H_ = 0.0;
}

void Controller::SetTasks(std::vector<std::shared_ptr<const Task>> tasks, const std::vector<AttractorGains>& gains) {
  std::vector<int> offsets;
  int m = 0;
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    if (!tasks[i]) throw InputError("controller: task " + std::to_string(i) + " is null");
    for (std::size_t j = 0; j < i; ++j)
      if (tasks[j]->name() == tasks[i]->name())
        throw InputError("controller: two tasks are named '" + tasks[i]->name() + "'");
    offsets.push_back(m);
    m += tasks[i]->dim();
  }
  if (!(gains.empty() || gains.size() == 1 || gains.size() == tasks.size()))
    throw InputError("controller: expected 0, 1 or " + std::to_string(tasks.size()) + " attractor gains, got " +
                     std::to_string(gains.size()));
  std::vector<AttractorGains> per_dim;
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const AttractorGains g = gains.empty() ? AttractorGains{} : gains.size() == 1 ? gains[0] : gains[i];
    for (int d = 0; d < tasks[i]->dim(); ++d) per_dim.push_back(g);
  }
  Attractor attractor;
  attractor.Resize(m, per_dim);  // validates the gains before anything changes

  tasks_ = std::move(tasks);
  offsets_ = std::move(offsets);
  m_ = m;
  attractor_ = std::move(attractor);
  x_.setZero(m);
  e_.setZero(m);
  J_.setZero(m, model_->nq());
  ik_.Resize(m);
  EvaluateTasks(true);
  e_.noalias() = J_ * qdot_;
  attractor_.Reset(x_, e_);
  e_.setZero();
}

int Controller::TaskIndex(const std::string& name) const {
  for (std::size_t i = 0; i < tasks_.size(); ++i)
    if (tasks_[i]->name() == name) return static_cast<int>(i);
  std::string known;
  for (const auto& t : tasks_) known += (known.empty() ? "" : ", ") + t->name();
  throw InputError("controller: no active task named '" + name + "' (active: " + (known.empty() ? "none" : known) +
                   ")");
}

void Controller::SetViaPoints(const std::vector<ViaPoint>& via_points) {
  EvaluateTasks(false);
  attractor_.SetViaPoints(via_points, x_);
}

ViaPoint Controller::MakeViaPoint(double time,
                                  const std::vector<std::pair<std::string, Eigen::VectorXd>>& targets) const {
  ViaPoint p;
  p.time = time;
  p.target.setZero(m_);
  p.specified.assign(m_, false);
  for (const auto& [name, value] : targets) {
    const int i = TaskIndex(name);
    const int d = tasks_[i]->dim(), o = offsets_[i];
    if (value.size() != d)
      throw InputError("via-point: task '" + name + "' expects a target of size " + std::to_string(d) + ", got " +
                       std::to_string(value.size()));
    p.target.segment(o, d) = value;
    for (int k = 0; k < d; ++k) p.specified[o + k] = true;
  }
  return p;
}

const Eigen::VectorXd& Controller::Step(const Eigen::Ref<const Eigen::VectorXd>& q_measured, double dt) {
  CheckState(q_measured, "step");
  q_ = q_measured.cwiseMax(ik_.lower()).cwiseMin(ik_.upper());
  return Step(dt);
}

const Eigen::VectorXd& Controller::Step(double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt)) throw InputError("controller step: dt must be > 0, got " + std::to_string(dt));
  attractor_.Step(dt);
  EvaluateTasks(true);
  const Eigen::VectorXd& r = attractor_.reference();
  for (std::size_t i = 0; i < tasks_.size(); ++i) {
    const int o = offsets_[i], d = tasks_[i]->dim();
    tasks_[i]->Error(r.segment(o, d), x_.segment(o, d), e_.segment(o, d));
  }
  if (options_.feedback_gain != 1.0) e_ *= options_.feedback_gain;
  grad_.setZero();
  H_ = 0.0;
  for (const auto& c : costs_) H_ += c->Evaluate(*model_, data_, grad_);
  ik_.Solve(q_, J_, e_, grad_, dt, dq_);
  q_ += dq_;
  qdot_ = dq_ / dt;
  return q_;
}

}  // namespace motif
