#include "solver/controller.h"

#include "model/error.h"

#include <cmath>

namespace motif {

Controller::Controller(const Model& model, const ControllerOptions& options)
    : Controller(std::shared_ptr<const Model>(std::shared_ptr<const Model>(), &model), options) {}  // not owned

Controller::Controller(std::shared_ptr<const Model> model, const ControllerOptions& options)
    : model_(model ? std::move(model) : throw InputError("controller: the model is null")),
      options_(options),
      data_(*model_),
      ik_(*model_, options.ik) {
  if (!(options.feedback_gain > 0.0 && options.feedback_gain <= 1.0))
    throw InputError("controller options: feedback_gain must be in (0, 1], got " +
                     std::to_string(options.feedback_gain));
  if (!(options.limit_tolerance >= 0.0) || !std::isfinite(options.limit_tolerance))
    throw InputError("controller options: limit_tolerance must be a finite number >= 0, got " +
                     std::to_string(options.limit_tolerance));
  const int n = model_->nq();
  q_ = NeutralConfiguration(*model_);
  qdot_.setZero(n);
  qdot_reinit_.setZero(n);
  grad_.setZero(n);
  dq_.setZero(n);
  SetTasks({});
}

Controller Controller::Clone() const {
  Controller c(*this);
  for (auto& cost : c.costs_) cost = cost->Clone();
  return c;
}

void Controller::AddSecondaryCost(std::shared_ptr<SecondaryCost> cost) {
  if (!cost) throw InputError("controller: secondary cost is null");
  costs_.push_back(std::move(cost));
}

void Controller::ClearSecondaryCosts() { costs_.clear(); }

void Controller::TakeState(const Eigen::Ref<const Eigen::VectorXd>& q, const char* what) {
  const int n = model_->nq();
  if (q.size() != n)
    throw InputError(std::string("controller ") + what + ": expected q of size " + std::to_string(n) + ", got " +
                     std::to_string(q.size()));
  StepReport report;
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(q[i]))
      throw InputError(std::string("controller ") + what + ": joint '" + model_->coordinate(i).name + "' is not finite");
    const double lo = ik_.lower()[i], hi = ik_.upper()[i];
    const double violation = std::max(lo - q[i], q[i] - hi);
    if (violation <= 0.0) continue;
    if (violation > options_.limit_tolerance)
      throw InputError(std::string("controller ") + what + ": joint '" + model_->coordinate(i).name + "' at " +
                       std::to_string(q[i]) + " is outside its limits [" + std::to_string(lo) + ", " +
                       std::to_string(hi) + "] by more than the tolerance " +
                       std::to_string(options_.limit_tolerance));
    ++report.clamped_joints;
    if (violation > report.max_violation) {
      report.max_violation = violation;
      report.worst_joint = i;
    }
  }
  q_ = q.cwiseMax(ik_.lower()).cwiseMin(ik_.upper());
  report_ = report;
  if (report.clamped_joints > 0) {
    ++counters_.clamped_steps;
    counters_.clamped_joints += report.clamped_joints;
    counters_.max_violation = std::max(counters_.max_violation, report.max_violation);
  }
}

void Controller::EvaluateTasks(bool jacobian) {
  ForwardKinematics(*model_, data_, q_);
  const LinkedObjects* links = linked_objects();
  for (std::size_t i = 0; i < tasks_.size(); ++i) {
    const Task& t = *tasks_[i];
    const int o = offsets_[i], d = t.dim();
    if (jacobian)
      t.Compute(*model_, data_, links, x_.segment(o, d), J_.middleRows(o, d), task_scratch_);
    else
      t.Value(*model_, data_, links, x_.segment(o, d));
  }
}

double Controller::TargetError() {
  if (m_ == 0) return 0.0;
  const int K = attractor_.num_via_points();
  const Eigen::Ref<const Eigen::VectorXd> target =
      K == 0 ? Eigen::Ref<const Eigen::VectorXd>(attractor_.target())
             : Eigen::Ref<const Eigen::VectorXd>(attractor_.resolved_targets().col(K - 1));
  for (std::size_t i = 0; i < tasks_.size(); ++i) {
    const int o = offsets_[i], d = tasks_[i]->dim();
    tasks_[i]->Error(target.segment(o, d), x_.segment(o, d), err_.segment(o, d));
  }
  return err_.cwiseAbs().maxCoeff();
}

bool Controller::Reached(double tolerance) {
  if (!(tolerance >= 0.0)) throw InputError("controller: Reached needs a tolerance >= 0, got " + std::to_string(tolerance));
  const int K = attractor_.num_via_points();
  if (K > 0 && attractor_.ActiveViaPoint(attractor_.time()) != K - 1) return false;
  return TargetError() <= tolerance;
}

void Controller::CurrentTaskValues(Eigen::Ref<Eigen::VectorXd> x) {
  if (x.size() != m_)
    throw InputError("controller: expected task values of size " + std::to_string(m_) + ", got " +
                     std::to_string(x.size()));
  EvaluateTasks(false);
  x = x_;
}

void Controller::Reset(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qdot) {
  if (qdot.size() != 0 && qdot.size() != model_->nq())
    throw InputError("controller reset: expected qdot of size " + std::to_string(model_->nq()) + " (or empty), got " +
                     std::to_string(qdot.size()));
  if (!qdot.allFinite()) throw InputError("controller reset: qdot is not finite");
  TakeState(q, "reset");
  if (qdot.size() == 0)
    qdot_.setZero();
  else
    qdot_ = qdot;
  reinit_measured_ = false;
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
  err_.setZero(m);
  J_.setZero(m, model_->nq());
  ik_.Resize(m);
  EvaluateTasks(true);
  e_.noalias() = J_ * ReinitVelocity();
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

// ---- linked objects and body schema

std::vector<std::array<int, 3>> Controller::ResolvedBodies(const LinkedObjects* links) const {
  std::vector<std::array<int, 3>> out;
  for (const auto& t : tasks_) {
    std::array<int, 3> b{};
    const BodyRef refs[3] = {t->effector(), t->reference(), t->frame()};
    for (int k = 0; k < 3; ++k) b[k] = refs[k].is_linked() && !links ? -1 : refs[k].Resolve(links);
    out.push_back(b);
  }
  return out;
}

int Controller::Rebind(const std::vector<std::array<int, 3>>& before) {
  const std::vector<std::array<int, 3>> after = ResolvedBodies(linked_objects());
  int count = 0;
  bool evaluated = false;
  for (std::size_t i = 0; i < tasks_.size(); ++i) {
    if (before[i] == after[i]) continue;
    if (!evaluated) {
      EvaluateTasks(true);
      e_.noalias() = J_ * ReinitVelocity();  // reference velocity of the re-bound rows
      evaluated = true;
    }
    const int o = offsets_[i], d = tasks_[i]->dim();
    attractor_.ResetRows(o, d, x_.segment(o, d), e_.segment(o, d));
    ++count;
  }
  if (evaluated) e_.setZero();
  counters_.rebinds += count;
  return count;
}

int Controller::SetLinkedObjects(const LinkedObjects* links) {
  const std::vector<std::array<int, 3>> before = ResolvedBodies(linked_objects());
  // Every linked slot must resolve under the new table before anything changes.
  for (const auto& t : tasks_)
    for (const BodyRef& r : {t->effector(), t->reference(), t->frame()})
      if (r.is_linked()) r.Resolve(links);
  if (links) {
    links_ = *links;
    has_links_ = true;
  } else {
    has_links_ = false;
  }
  return Rebind(before);
}

void Controller::ChangeBodySchema(std::span<const BodySchemaChange> changes) {
  if (changes.empty()) return;
  auto next = std::make_shared<Model>(*model_);
  ForwardKinematics(*model_, data_, q_);
  LinkedObjects links = links_;
  const std::vector<std::array<int, 3>> before = ResolvedBodies(linked_objects());
  motif::ChangeBodySchema(*next, data_, changes, nullptr, has_links_ ? &links : nullptr);  // throws: unchanged
  model_ = std::move(next);
  links_ = std::move(links);
  for (const auto& c : costs_) c->OnBodySchemaChange(*model_, q_);
  ++counters_.body_schema_changes;
  EvaluateTasks(true);
  Rebind(before);
}

void Controller::Attach(int body, int carrier) {
  const BodySchemaChange c{body, carrier};
  ChangeBodySchema(std::span<const BodySchemaChange>(&c, 1));
}

void Controller::Detach(int body, int support) { Attach(body, support); }

void Controller::Attach(const std::string& body, const std::string& carrier) {
  Attach(model_->BodyIndex(body), model_->BodyIndex(carrier));
}

void Controller::Detach(const std::string& body, const std::string& support) {
  Detach(model_->BodyIndex(body), model_->BodyIndex(support));
}

// ---- control

const StepReport& Controller::Step(const Eigen::Ref<const Eigen::VectorXd>& q_measured,
                                   const Eigen::Ref<const Eigen::VectorXd>& qdot_measured, double dt) {
  if (qdot_measured.size() != 0 && qdot_measured.size() != model_->nq())
    throw InputError("controller step: expected qdot of size " + std::to_string(model_->nq()) + " (or empty), got " +
                     std::to_string(qdot_measured.size()));
  if (!qdot_measured.allFinite()) throw InputError("controller step: qdot is not finite");
  if (!(dt > 0.0) || !std::isfinite(dt)) throw InputError("controller step: dt must be > 0, got " + std::to_string(dt));
  TakeState(q_measured, "step");
  if (qdot_measured.size() != 0) qdot_ = qdot_measured;
  const bool measured = qdot_measured.size() != 0;
  if (measured) qdot_reinit_ = qdot_;  // before Step overwrites qdot_ (which may alias it)
  Step(dt);
  reinit_measured_ = measured;
  return report_;
}

const Eigen::VectorXd& Controller::Step(const Eigen::Ref<const Eigen::VectorXd>& q_measured, double dt) {
  Step(q_measured, Eigen::VectorXd(), dt);
  return q_;
}

const Eigen::VectorXd& Controller::Step(double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt)) throw InputError("controller step: dt must be > 0, got " + std::to_string(dt));
  reinit_measured_ = false;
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
  ++counters_.steps;
  return q_;
}

}  // namespace motif
