#pragma once
/// Body schema adaptation (paper §V): grasping and releasing re-hang bodies in the tree.
///
/// Attach(model, data, body, carrier) re-hangs `body` — with its whole subtree, e.g. a tray
/// with its cups — under `carrier` through a fixed joint whose origin is taken from the
/// current state in `data`, X_CB = X_WC⁻¹ X_WB, so nothing moves in the world. From then on
/// moving the carrier moves the body, and every task on the body (or on a linked object bound
/// to it) gets the carrier chain's Jacobian columns. Detach re-hangs it under the world (or
/// any other body it rests on) in the same way.
///
/// The paper's Fig. 6 cases:
///  a) object in the left hand onto a fixed object: Attach(L1, left_grasp); task L1 in L2.
///  b) object in the left hand onto an object held in the right hand: Attach(L1, left_grasp),
///     Attach(L2, right_grasp); the task L1 in L2 then has columns of both arms (coordinated
///     bimanual movement).
///  c) object held with both hands onto a fixed object: a tree has one parent per body, so
///     Attach(L1, right_grasp) and keep the second grasp closed by a task: the pose of the
///     left grasp frame relative to L1, held at its value at grasp time (HoldGraspTasks below).
///
/// After Attach/Detach, call ForwardKinematics again (the Data stays valid: the number of
/// bodies does not change).
///
/// A body-schema change touches three things that must agree: the kinematic tree (Model),
/// the collision pairs (CollisionModel::UpdatePairs: the carried object becomes part of the
/// robot) and the linked objects (LinkedObjects::Update). ChangeBodySchema does the three
/// together. A controller owns its body schema: Controller::Attach (solver/controller.h)
/// changes its own copy of the Model and its costs' collision pairs; never call the functions
/// here on a Model that a controller shares.
#include "model/collision.h"
#include "model/kinematics.h"
#include "model/linked_objects.h"
#include "model/tasks.h"

#include <memory>
#include <span>
#include <vector>

namespace motif {

/// Re-hangs `body` under `carrier` keeping its world pose (from `data`). Throws InputError if
/// `body` hangs by a moving joint, is the root, or `carrier` lies in its subtree.
void Attach(Model& model, const Data& data, int body, int carrier);
/// Re-hangs `body` under `support` (default the world) keeping its world pose.
void Detach(Model& model, const Data& data, int body, int support = 0);
/// Name-based forms (InputError on unknown names).
void Attach(Model& model, const Data& data, const std::string& body, const std::string& carrier);
void Detach(Model& model, const Data& data, const std::string& body, const std::string& support = "world");

/// One re-hanging: `body` (with its subtree) under `parent` (0: the world, a release).
struct BodySchemaChange {
  int body = -1;
  int parent = 0;
};

/// The body-schema operation: applies `changes` in order (each as Attach, keeping its body's
/// world pose at data.q), then refreshes `data` (ForwardKinematics at data.q), the pairs of
/// `cmodel` (UpdatePairs(model, data.q): pairs with an attached object are tested at this
/// configuration) and `links` (Update(model)); cmodel and links may be null. All or nothing:
/// if a change is invalid (InputError as for Attach), none of the four is modified. Returns
/// true if a linked-object binding changed.
bool ChangeBodySchema(Model& model, Data& data, std::span<const BodySchemaChange> changes,
                      CollisionModel* cmodel = nullptr, LinkedObjects* links = nullptr);

/// Tasks that keep a second hand on an object carried by another (case c): position and
/// Euler angles of `hand` relative to `object`; their targets are the values returned in
/// `targets` (taken from `data`).
std::vector<std::unique_ptr<Task>> HoldGraspTasks(const Model& model, const Data& data, int hand, int object,
                                                  std::vector<Eigen::VectorXd>* targets);

}  // namespace motif
