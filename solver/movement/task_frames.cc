#include "solver/movement/task_frames.h"

namespace motif::movement {

TurnedPositionTask::TurnedPositionTask(std::string name, std::shared_ptr<const Task> inner, const Mat3& R)
    : Task(std::move(name), 3, inner->effector(), inner->reference(), inner->frame()), inner_(std::move(inner)), R_(R) {
  components_ = inner_->components();
}

void TurnedPositionTask::DoCompute(const Model& model, const Data& data, const LinkedObjects* links,
                                   Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::MatrixXd> J,
                                   TaskScratch* scratch) const {
  if (scratch) {
    inner_->Compute(model, data, links, x, J, *scratch);
    for (Eigen::Index c = 0; c < J.cols(); ++c) {
      const Vec3 v = J.col(c);
      J.col(c) = R_.transpose() * v;
    }
  } else {
    inner_->Value(model, data, links, x);
  }
  const Vec3 v = x.head<3>();
  x.head<3>() = R_.transpose() * v;
}

void TurnedPositionTask::DoJacobianDerivative(const Model& model, const Data& data, const Motion& motion,
                                              const LinkedObjects* links, Eigen::Ref<Eigen::MatrixXd> Jdot,
                                              TaskScratch& scratch) const {
  inner_->JacobianDerivative(model, data, motion, links, Jdot, scratch);
  for (Eigen::Index c = 0; c < Jdot.cols(); ++c) {
    const Vec3 v = Jdot.col(c);
    Jdot.col(c) = R_.transpose() * v;
  }
}

// J̇ = Rᵀ J̇_inner, so J̇ᵀw = J̇_innerᵀ (R w).
bool TurnedPositionTask::DoAddJacobianDerivativeTransposeTimes(const Model& model, const Data& data,
                                                               const Motion& motion, const LinkedObjects* links,
                                                               const Eigen::Ref<const Eigen::VectorXd>& w, double s,
                                                               Eigen::Ref<Eigen::VectorXd> out) const {
  const Vec3 w_inner = R_ * Vec3(w.head<3>());
  return inner_->AddJacobianDerivativeTransposeTimes(model, data, motion, links, w_inner, s, out);
}

ShiftedPolarTask::ShiftedPolarTask(std::string name, std::shared_ptr<const Task> inner, double shift)
    : Task(std::move(name), 2, inner->effector(), inner->reference(), inner->frame()), inner_(std::move(inner)),
      shift_(shift) {
  components_ = inner_->components();
}

void ShiftedPolarTask::DoCompute(const Model& model, const Data& data, const LinkedObjects* links,
                                 Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::MatrixXd> J,
                                 TaskScratch* scratch) const {
  if (scratch) inner_->Compute(model, data, links, x, J, *scratch);
  else inner_->Value(model, data, links, x);
  x[1] -= shift_;
}

void ShiftedPolarTask::DoJacobianDerivative(const Model& model, const Data& data, const Motion& motion,
                                            const LinkedObjects* links, Eigen::Ref<Eigen::MatrixXd> Jdot,
                                            TaskScratch& scratch) const {
  inner_->JacobianDerivative(model, data, motion, links, Jdot, scratch);
}

std::vector<std::shared_ptr<const Task>> ImitatedTasks(const learning::TaskSpace& space, double heading) {
  using learning::Symmetry;
  const Vec3 axis = space.axis == 0 ? Vec3::UnitX() : space.axis == 1 ? Vec3::UnitY() : Vec3::UnitZ();
  const BodyRef l1 = BodyRef::Linked(0);
  std::vector<std::shared_ptr<const Task>> tasks;
  if (space.l2.empty() || space.l2_symmetry == Symmetry::kNone) {
    const BodyRef l2 = space.l2.empty() ? BodyRef::World() : BodyRef::Linked(1);
    tasks.push_back(std::make_shared<PositionTask>("L1_in_L2", l1, l2, l2, "xyz"));
    if (space.polar) tasks.push_back(std::make_shared<PolarTask>("L1_axis_in_L2", l1, l2, axis));
    return tasks;
  }
  const BodyRef l2 = BodyRef::Linked(1);
  const bool axial = space.l2_symmetry == Symmetry::kAxial;
  const BodyRef frame = axial ? l2 : BodyRef::World();
  const Mat3 Rz = Eigen::AngleAxisd(heading, Vec3::UnitZ()).toRotationMatrix();
  tasks.push_back(std::make_shared<TurnedPositionTask>(
      "L1_in_L2", std::make_shared<PositionTask>("L1_in_L2_plain", l1, l2, frame, "xyz"), Rz));
  if (space.polar)
    tasks.push_back(std::make_shared<ShiftedPolarTask>(
        "L1_axis_in_L2", std::make_shared<PolarTask>("L1_axis_in_L2_plain", l1, frame, axis), heading));
  return tasks;
}

}  // namespace motif::movement
