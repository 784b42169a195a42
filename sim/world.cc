#include "sim/world.h"

#include "model/collision.h"
#include "model/dynamics.h"
#include "model/error.h"
#include "model/kinematics.h"

#include <BulletCollision/CollisionDispatch/btCollisionDispatcher.h>
#include <BulletCollision/CollisionDispatch/btDefaultCollisionConfiguration.h>
#include <BulletCollision/BroadphaseCollision/btDbvtBroadphase.h>
#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCapsuleShape.h>
#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include <BulletCollision/CollisionShapes/btConvexHullShape.h>
#include <BulletCollision/CollisionShapes/btCylinderShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <BulletCollision/CollisionShapes/btStaticPlaneShape.h>
#include <BulletCollision/NarrowPhaseCollision/btGjkEpaPenetrationDepthSolver.h>
#include <BulletCollision/NarrowPhaseCollision/btGjkPairDetector.h>
#include <BulletCollision/NarrowPhaseCollision/btPointCollector.h>
#include <BulletCollision/NarrowPhaseCollision/btVoronoiSimplexSolver.h>
#include <BulletDynamics/Dynamics/btRigidBody.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyFixedConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <LinearMath/btDefaultMotionState.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>

namespace motif::sim {
namespace {

static_assert(sizeof(btScalar) == 8, "motif_sim needs Bullet in double precision (bullet-float64)");

btVector3 ToBt(const Vec3& v) { return btVector3(v.x(), v.y(), v.z()); }
Vec3 FromBt(const btVector3& v) { return Vec3(v.x(), v.y(), v.z()); }
btMatrix3x3 ToBt(const Mat3& m) {
  return btMatrix3x3(m(0, 0), m(0, 1), m(0, 2), m(1, 0), m(1, 1), m(1, 2), m(2, 0), m(2, 1), m(2, 2));
}
Mat3 FromBt(const btMatrix3x3& m) {
  Mat3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = m[i][j];
  return r;
}
btTransform ToBt(const Iso3& X) { return btTransform(ToBt(Mat3(X.linear())), ToBt(Vec3(X.translation()))); }
Iso3 FromBt(const btTransform& X) {
  Iso3 r = Iso3::Identity();
  r.linear() = FromBt(X.getBasis());
  r.translation() = FromBt(X.getOrigin());
  return r;
}
btQuaternion QuatOf(const Mat3& R) {
  btQuaternion q;
  ToBt(R).getRotation(q);
  return q;
}

constexpr double kMinMass = 1e-6;
// Broadphase group of the robot's link colliders (Bullet's custom groups start at 64).
constexpr int kRobotGroup = 64;

// The Bullet body frame of a model body: at the centre of mass, along the principal axes of
// the inertia (identity when it is diagonal already). Returns X_BL and the principal moments.
Iso3 PrincipalFrame(const Inertial& in, Vec3* moments) {
  Iso3 X = Iso3::Identity();
  X.translation() = in.com;
  const Mat3& I = in.inertia;
  const double off = std::abs(I(0, 1)) + std::abs(I(0, 2)) + std::abs(I(1, 2));
  if (off <= 1e-12 * std::max(1e-12, I.diagonal().cwiseAbs().maxCoeff())) {
    *moments = I.diagonal();
    return X;
  }
  Eigen::SelfAdjointEigenSolver<Mat3> es(0.5 * (I + I.transpose()));
  Mat3 R = es.eigenvectors();
  if (R.determinant() < 0) R.col(2) = -R.col(2);
  X.linear() = R;
  *moments = es.eigenvalues();
  return X;
}

}  // namespace

const char* RoleName(Role role) {
  switch (role) {
    case Role::kRobot: return "robot";
    case Role::kObject: return "object";
    case Role::kObstacle: return "obstacle";
    case Role::kTable: return "table";
    case Role::kFloor: return "floor";
  }
  return "?";
}

struct World::Impl {
  // Bullet's pools (4096 manifolds and algorithms each, cleared at construction) are far
  // larger than a scene needs; beyond a pool Bullet allocates from the heap.
  static btDefaultCollisionConstructionInfo PoolSizes() {
    btDefaultCollisionConstructionInfo info;
    info.m_defaultMaxPersistentManifoldPoolSize = 256;
    info.m_defaultMaxCollisionAlgorithmPoolSize = 256;
    return info;
  }
  btDefaultCollisionConfiguration config{PoolSizes()};
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btMultiBodyConstraintSolver solver;
  std::unique_ptr<btMultiBodyDynamicsWorld> world;
  std::unique_ptr<btMultiBody> robot;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;  // owned, children of the compounds too
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;
  // Joint limits: one constraint per limited joint, in the world only while the joint is within
  // limit_band of a limit (each limit row costs an articulated-body pass per step).
  struct Limit {
    int link;
    double lower, upper, band;
    std::unique_ptr<btMultiBodyConstraint> constraint;
    bool active = false;
  };
  std::vector<Limit> limits;
  std::vector<std::unique_ptr<btMultiBodyJointMotor>> motors;  // per link, null for fixed links
  std::vector<std::unique_ptr<btRigidBody>> rigid;               // per object (object_index)
  std::unique_ptr<btRigidBody> floor;

  std::vector<int> link_of_body;     // body → Bullet link (-1: none)
  std::vector<int> body_of_link;     // link → body
  std::vector<int> object_index;     // body → index into rigid (-1: none)
  std::vector<Iso3> X_BL;            // body → its Bullet frame in the body frame
  std::vector<Role> roles;           // body → role
  std::vector<const btCollisionShape*> body_shape;  // body → compound (null: no shapes)
  std::map<int, std::unique_ptr<btMultiBodyFixedConstraint>> grasps;  // object body → constraint
  std::map<int, int> grasp_hand;     // object body → hand body

  // Contact bookkeeping: pair (a < b, -1 = floor) → time of the last step in contact.
  std::map<std::pair<int, int>, double> touching;
  btAlignedObjectArray<btQuaternion> scratch_q;
  btAlignedObjectArray<btVector3> scratch_v;

  // kTorque: the model's dynamics with Bullet's masses, and the scratch of one pass.
  std::unique_ptr<Data> data;
  std::unique_ptr<DynamicsData> dyn;
  std::vector<Inertial> inertials;   // body → inertial as Bullet has it (virtual masses)
  std::vector<double> effort;        // link → torque bound
  Eigen::VectorXd q_scratch, qd_body, qdd_body, tau_body;

  int BodyOf(const btCollisionObject* o) const { return o->getUserIndex(); }
};

World::World(const Model& model, const Scene& scene, const Eigen::Ref<const Eigen::VectorXd>& q,
             const WorldOptions& options)
    : impl_(std::make_unique<Impl>()), model_(&model), options_(options) {
  if (q.size() != model.nq())
    throw InputError("sim::World: configuration has " + std::to_string(q.size()) + " values, expected nq = " +
                     std::to_string(model.nq()));
  if (!q.allFinite()) throw InputError("sim::World: configuration is not finite");
  if (!(options.time_step > 0 && std::isfinite(options.time_step)) || !options.gravity.allFinite() ||
      !(options.servo_gain > 0 && options.servo_gain <= 1) || options.solver_iterations < 1 ||
      !(options.virtual_mass > 0) || !(options.virtual_inertia > 0) || !(options.collision_margin >= 0) ||
      !(options.servo_frequency > 0 && options.servo_frequency * options.time_step <= 0.5) ||
      !(options.servo_damping >= 0 && std::isfinite(options.servo_damping)) || !(options.torque_limit_band > 0) ||
      !(options.limit_band > 0))
    throw InputError("sim::World: options: expected time_step > 0, finite gravity, servo_gain in (0, 1], "
                     "solver_iterations >= 1, virtual mass and inertia > 0, margin >= 0, servo_frequency > 0 "
                     "with servo_frequency * time_step <= 0.5, servo_damping >= 0, limit bands > 0");
  Impl& m = *impl_;
  m.world = std::make_unique<btMultiBodyDynamicsWorld>(&m.dispatcher, &m.broadphase, &m.solver, &m.config);
  m.world->setGravity(ToBt(options.gravity));
  m.world->getSolverInfo().m_numIterations = options.solver_iterations;

  const int nb = model.num_bodies();
  m.link_of_body.assign(nb, -1);
  m.object_index.assign(nb, -1);
  m.X_BL.assign(nb, Iso3::Identity());
  m.roles.assign(nb, Role::kRobot);
  m.body_shape.assign(nb, nullptr);

  std::map<std::string, std::string> scene_role;
  for (const SceneObject& o : scene.objects) {
    if (model.FindBody(o.name) < 0)
      throw InputError("sim::World: scene object '" + o.name + "' is not a body of the model");
    scene_role[o.name] = SceneRoleName(o.role);
  }
  for (int b = 1; b < nb; ++b) {
    const Body& body = model.body(b);
    if (!body.is_object) continue;
    const std::string r = scene_role.count(body.name) ? scene_role[body.name] : "object";
    m.roles[b] = r == "obstacle" ? Role::kObstacle : r == "table" ? Role::kTable : Role::kObject;
    object_bodies_.push_back(b);
  }

  Data data(model);
  Eigen::VectorXd q_clamped = q;
  ForwardKinematics(model, data, q_clamped);

  // Compound collision shape of a body in its Bullet frame L (X_BL given).
  auto make_shape = [&](int b, const Iso3& X_BL) -> btCompoundShape* {
    const Body& body = model.body(b);
    if (body.collisions.empty()) return nullptr;
    auto compound = std::make_unique<btCompoundShape>();
    for (size_t gi = 0; gi < body.collisions.size(); ++gi) {
      const Geometry& g = body.collisions[gi];
      std::unique_ptr<btCollisionShape> s;
      switch (g.kind) {
        case Geometry::Kind::kBox: s = std::make_unique<btBoxShape>(ToBt(Vec3(0.5 * g.size))); break;
        case Geometry::Kind::kSphere: s = std::make_unique<btSphereShape>(g.size.x()); break;
        case Geometry::Kind::kCylinder:
          s = std::make_unique<btCylinderShapeZ>(btVector3(g.size.x(), g.size.x(), 0.5 * g.size.y()));
          break;
        case Geometry::Kind::kCapsule: s = std::make_unique<btCapsuleShapeZ>(g.size.x(), g.size.y()); break;
        case Geometry::Kind::kMesh: {
          std::string lower = g.mesh;
          std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
          if (lower.size() < 4 || lower.substr(lower.size() - 4) != ".stl") {
            skipped_.push_back("body '" + body.name + "' shape " + std::to_string(gi) + ": mesh '" + g.mesh +
                               "': only STL meshes are read");
            continue;
          }
          auto hull = std::make_unique<btConvexHullShape>();
          for (const Vec3& v : ReadStlVertices(g.mesh)) hull->addPoint(ToBt(Vec3(v.cwiseProduct(g.size))), false);
          hull->recalcLocalAabb();
          s = std::move(hull);
          break;
        }
      }
      // Spheres and capsules are their margin; boxes, cylinders and hulls keep their size.
      if (g.kind != Geometry::Kind::kSphere && g.kind != Geometry::Kind::kCapsule)
        s->setMargin(options.collision_margin);
      compound->addChildShape(ToBt(X_BL.inverse() * g.X_BG), s.get());
      m.shapes.push_back(std::move(s));
    }
    if (compound->getNumChildShapes() == 0) return nullptr;
    btCompoundShape* raw = compound.get();
    m.shapes.push_back(std::move(compound));
    return raw;
  };

  // ---- the robot: every non-object body but the root, parents first.
  for (int b : model.order())
    if (b != 0 && !model.body(b).is_object) {
      if (model.body(b).parent != 0 && model.body(model.body(b).parent).is_object)
        throw InputError("sim::World: robot body '" + model.body(b).name + "' hangs below an object");
      m.link_of_body[b] = static_cast<int>(m.body_of_link.size());
      m.body_of_link.push_back(b);
    }
  const int nl = static_cast<int>(m.body_of_link.size());
  m.robot = std::make_unique<btMultiBody>(nl, 0.0, btVector3(0, 0, 0), true, false);
  m.robot->setBaseWorldTransform(btTransform::getIdentity());
  std::vector<Vec3> moments(nb, Vec3::Zero());
  std::vector<double> masses(nb, 0.0);
  for (int b : m.body_of_link) {
    const Body& body = model.body(b);
    if (body.inertial.mass < kMinMass) {
      masses[b] = options.virtual_mass;
      moments[b] = Vec3::Constant(options.virtual_inertia);
      m.X_BL[b] = Iso3::Identity();
    } else {
      masses[b] = body.inertial.mass;
      m.X_BL[b] = PrincipalFrame(body.inertial, &moments[b]);
      moments[b] = moments[b].cwiseMax(1e-9);
    }
  }
  for (int link = 0; link < nl; ++link) {
    const int b = m.body_of_link[link];
    const Body& body = model.body(b);
    const Joint& j = body.joint;
    const int p = body.parent;
    const int parent_link = p == 0 ? -1 : m.link_of_body[p];
    const Iso3 X_BL = m.X_BL[b];
    const Iso3 X_PLp = p == 0 ? Iso3::Identity() : m.X_BL[p];
    // Rotation of this Bullet frame in the parent's Bullet frame at joint value 0.
    const Mat3 R_LpL = X_PLp.linear().transpose() * j.X_PJ.linear() * X_BL.linear();
    const btQuaternion rot_parent_to_this = QuatOf(R_LpL.transpose());
    // Pivot: the joint frame origin; e from the parent's COM in the parent's Bullet frame,
    // d from the pivot to this COM in this Bullet frame.
    const Vec3 e = X_PLp.linear().transpose() * (j.X_PJ.translation() - X_PLp.translation());
    const Vec3 d = X_BL.linear().transpose() * X_BL.translation();
    const Vec3 axis = X_BL.linear().transpose() * j.axis;
    const btVector3 inertia = ToBt(moments[b]);
    switch (j.type) {
      case JointType::kFixed:
        m.robot->setupFixed(link, masses[b], inertia, parent_link, rot_parent_to_this, ToBt(e), ToBt(d));
        break;
      case JointType::kRevolute:
      case JointType::kContinuous:
        m.robot->setupRevolute(link, masses[b], inertia, parent_link, rot_parent_to_this, ToBt(axis), ToBt(e), ToBt(d),
                               true);
        break;
      case JointType::kPrismatic:
        m.robot->setupPrismatic(link, masses[b], inertia, parent_link, rot_parent_to_this, ToBt(axis), ToBt(e),
                                ToBt(d), true);
        break;
    }
  }
  m.robot->finalizeMultiDof();
  m.robot->setHasSelfCollision(false);
  m.robot->setLinearDamping(0.0);
  m.robot->setAngularDamping(0.0);
  m.robot->setUseGyroTerm(true);
  m.robot->setCanSleep(false);
  m.world->addMultiBody(m.robot.get());
  for (int link = 0; link < nl; ++link) {
    const Joint& j = model.body(m.body_of_link[link]).joint;
    if (j.moving()) m.robot->setJointPos(link, j.q_index >= 0 ? j.multiplier * q[j.q_index] + j.offset : 0.0);
  }
  m.robot->forwardKinematics(m.scratch_q, m.scratch_v);

  // Colliders, limits and servos.
  m.motors.resize(nl);
  m.effort.assign(nl, 0.0);
  for (int link = 0; link < nl; ++link) {
    const int b = m.body_of_link[link];
    const Joint& j = model.body(b).joint;
    {
      // Every link gets a collider: Bullet assigns servos and limits to the simulation island
      // of their link's collider and drops those of links without one. A link without shapes
      // gets a 1 mm sphere that collides with nothing.
      btCompoundShape* shape = make_shape(b, m.X_BL[b]);
      btCollisionShape* used = shape;
      if (!shape) {
        m.shapes.push_back(std::make_unique<btSphereShape>(0.001));
        used = m.shapes.back().get();
      }
      auto col = std::make_unique<btMultiBodyLinkCollider>(m.robot.get(), link);
      col->setCollisionShape(used);
      col->setWorldTransform(m.robot->getLink(link).m_cachedWorldTransform);
      col->setFriction(options.friction);
      col->setRestitution(options.restitution);
      col->setUserIndex(b);
      if (shape)
        m.world->addCollisionObject(col.get(), kRobotGroup, btBroadphaseProxy::AllFilter);
      else
        m.world->addCollisionObject(col.get(), 0, 0);
      m.robot->getLink(link).m_collider = col.get();
      m.body_shape[b] = shape;
      m.colliders.push_back(std::move(col));
    }
    if (!j.moving()) continue;
    if (j.type != JointType::kContinuous && j.upper > j.lower) {
      const double band =
          options.actuation == WorldOptions::Actuation::kTorque ? options.torque_limit_band : options.limit_band;
      Impl::Limit lim{link, j.lower, j.upper, std::min(band, 0.25 * (j.upper - j.lower)),
                      std::make_unique<btMultiBodyJointLimitConstraint>(m.robot.get(), link, j.lower, j.upper)};
      m.limits.push_back(std::move(lim));
    }
    const double effort = j.effort > 0 ? j.effort : 1e3;
    m.effort[link] = effort;
    if (options.actuation == WorldOptions::Actuation::kTorque) continue;
    auto motor = std::make_unique<btMultiBodyJointMotor>(m.robot.get(), link, 0.0, effort * options.time_step);
    motor->setPositionTarget(m.robot->getJointPos(link), options.servo_gain);
    motor->setVelocityTarget(0.0, 1.0);
    m.world->addMultiBodyConstraint(motor.get());
    m.motors[link] = std::move(motor);
  }
  q_target_ = q;
  qdot_target_ = Eigen::VectorXd::Zero(model.nq());
  // kTorque: the inertials Bullet has (virtual masses on massless bodies) for the dynamics.
  m.inertials.resize(nb);
  for (int b = 0; b < nb; ++b) {
    Inertial in = model.body(b).inertial;
    if (b > 0 && in.mass < kMinMass) {
      in.mass = options.virtual_mass;
      in.com.setZero();
      in.inertia = options.virtual_inertia * Mat3::Identity();
    }
    m.inertials[b] = in;
  }
  m.data = std::make_unique<Data>(model);
  m.dyn = std::make_unique<DynamicsData>(model);
  m.q_scratch = Eigen::VectorXd::Zero(model.nq());
  m.qd_body = Eigen::VectorXd::Zero(nb);
  m.qdd_body = Eigen::VectorXd::Zero(nb);
  m.tau_body = Eigen::VectorXd::Zero(nb);

  // ---- the objects.
  m.rigid.resize(object_bodies_.size());
  for (size_t k = 0; k < object_bodies_.size(); ++k) {
    const int b = object_bodies_[k];
    const Body& body = model.body(b);
    m.object_index[b] = static_cast<int>(k);
    Vec3 mom;
    const double mass = body.inertial.mass < kMinMass ? options.virtual_mass : body.inertial.mass;
    m.X_BL[b] = body.inertial.mass < kMinMass ? Iso3::Identity() : PrincipalFrame(body.inertial, &mom);
    if (body.inertial.mass < kMinMass) mom = Vec3::Constant(options.virtual_inertia);
    btCompoundShape* shape = make_shape(b, m.X_BL[b]);
    btCollisionShape* used = shape;
    if (!shape) {  // an object without shapes still needs one for Bullet: a 1 mm sphere
      m.shapes.push_back(std::make_unique<btSphereShape>(0.001));
      used = m.shapes.back().get();
    }
    const bool fixed = options.static_table && m.roles[b] == Role::kTable;
    btRigidBody::btRigidBodyConstructionInfo info(fixed ? 0.0 : mass, nullptr, used,
                                                  fixed ? btVector3(0, 0, 0) : ToBt(Vec3(mom.cwiseMax(1e-9))));
    info.m_startWorldTransform = ToBt(data.X_WB[b] * m.X_BL[b]);
    info.m_friction = options.friction;
    info.m_restitution = options.restitution;
    info.m_rollingFriction = options.rolling_friction;
    info.m_spinningFriction = options.rolling_friction;
    info.m_linearDamping = 0.0;
    info.m_angularDamping = 0.0;
    auto rb = std::make_unique<btRigidBody>(info);
    if (options.sleeping)
      rb->setSleepingThresholds(options.sleep_linear, options.sleep_angular);
    else
      rb->setActivationState(DISABLE_DEACTIVATION);
    rb->setUserIndex(b);
    m.world->addRigidBody(rb.get());
    m.body_shape[b] = shape;
    m.rigid[k] = std::move(rb);
  }
  if (options.floor) {
    // At z = 0, or lower where a table's frame (where it stands) is lower: a robot whose root
    // is above its ground (Baxter's base, H1's pelvis) has its table and floor below z = 0.
    double floor_z = 0.0;
    for (int b : object_bodies_)
      if (m.roles[b] == Role::kTable) floor_z = std::min(floor_z, data.X_WB[b].translation().z());
    m.shapes.push_back(std::make_unique<btStaticPlaneShape>(btVector3(0, 0, 1), floor_z));
    btRigidBody::btRigidBodyConstructionInfo info(0.0, nullptr, m.shapes.back().get());
    info.m_friction = options.friction;
    info.m_restitution = options.restitution;
    m.floor = std::make_unique<btRigidBody>(info);
    m.floor->setUserIndex(-1);
    // The robot never meets the floor (it stands on its planar base): without the robot in the
    // floor's mask, the infinite plane's bounding box adds no pair with every robot link.
    m.world->addRigidBody(m.floor.get(), btBroadphaseProxy::StaticFilter,
                          btBroadphaseProxy::AllFilter & ~(btBroadphaseProxy::StaticFilter | kRobotGroup));
  }

  // Objects the model already carries are held in physics too.
  for (int b : object_bodies_) {
    int p = model.body(b).parent;
    while (p > 0 && model.body(p).is_object) p = model.body(p).parent;
    if (p > 0) Grasp(b, p);
  }
}

World::~World() {
  Impl& m = *impl_;
  for (auto& [b, c] : m.grasps) m.world->removeMultiBodyConstraint(c.get());
  for (auto& c : m.motors)
    if (c) m.world->removeMultiBodyConstraint(c.get());
  for (auto& l : m.limits)
    if (l.active) m.world->removeMultiBodyConstraint(l.constraint.get());
  for (auto& rb : m.rigid) m.world->removeRigidBody(rb.get());
  if (m.floor) m.world->removeRigidBody(m.floor.get());
  for (auto& c : m.colliders) m.world->removeCollisionObject(c.get());
  m.world->removeMultiBody(m.robot.get());
  m.world.reset();
}

void World::SetTargets(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qdot) {
  const int n = model_->nq();
  if (q.size() != n || (qdot.size() != 0 && qdot.size() != n))
    throw InputError("sim::World::SetTargets: expected " + std::to_string(n) + " positions and velocities, got " +
                     std::to_string(q.size()) + " and " + std::to_string(qdot.size()));
  if (!q.allFinite() || !qdot.allFinite()) throw InputError("sim::World::SetTargets: targets are not finite");
  q_target_ = q;
  if (qdot.size() == 0)
    qdot_target_.setZero();
  else
    qdot_target_ = qdot;
  Impl& m = *impl_;
  for (size_t link = 0; link < m.motors.size(); ++link) {
    if (!m.motors[link]) continue;
    const Joint& j = model_->body(m.body_of_link[link]).joint;
    if (j.q_index < 0) continue;
    m.motors[link]->setPositionTarget(j.multiplier * q_target_[j.q_index] + j.offset, options_.servo_gain);
    m.motors[link]->setVelocityTarget(j.multiplier * qdot_target_[j.q_index], 1.0);
  }
}

void World::SetTarget(int coordinate, double q, double qdot) {
  if (coordinate < 0 || coordinate >= model_->nq() || !std::isfinite(q) || !std::isfinite(qdot))
    throw InputError("sim::World::SetTarget: coordinate " + std::to_string(coordinate) + " or its target is invalid");
  Eigen::VectorXd qt = q_target_, vt = qdot_target_;
  qt[coordinate] = q;
  vt[coordinate] = qdot;
  SetTargets(qt, vt);
}

void World::Step(int n) {
  Impl& m = *impl_;
  for (int i = 0; i < n; ++i) {
    for (auto& l : m.limits) {
      const double qj = m.robot->getJointPos(l.link);
      const double ahead = qj + 2.0 * options_.time_step * m.robot->getJointVel(l.link);
      const bool near = std::min(qj, ahead) < l.lower + l.band || std::max(qj, ahead) > l.upper - l.band;
      if (near && !l.active) m.world->addMultiBodyConstraint(l.constraint.get());
      if (!near && l.active) m.world->removeMultiBodyConstraint(l.constraint.get());
      l.active = near;
    }
    if (options_.actuation == WorldOptions::Actuation::kTorque) ApplyTorques();
    m.world->stepSimulation(options_.time_step, 0, options_.time_step);
    ++steps_;
    time_ = static_cast<double>(steps_) * options_.time_step;
    UpdateContacts();
  }
  m.robot->forwardKinematics(m.scratch_q, m.scratch_v);
}

void World::ApplyTorques() {
  Impl& m = *impl_;
  const Model& model = *model_;
  const int nl = static_cast<int>(m.body_of_link.size());
  // Measured state: coordinates (masters) for the geometry, every joint's own value and rate.
  m.qd_body.setZero();
  for (int link = 0; link < nl; ++link) {
    const int b = m.body_of_link[link];
    const Joint& j = model.body(b).joint;
    if (!j.moving()) continue;
    m.qd_body[b] = m.robot->getJointVel(link);
    if (j.q_index >= 0 && j.mimic_of.empty()) m.q_scratch[j.q_index] = m.robot->getJointPos(link);
  }
  ForwardKinematics(model, *m.data, m.q_scratch);
  const double w = options_.servo_frequency, z = options_.servo_damping;
  m.qdd_body.setZero();
  for (int link = 0; link < nl; ++link) {
    const int b = m.body_of_link[link];
    const Joint& j = model.body(b).joint;
    if (!j.moving() || j.q_index < 0) continue;
    double qt = j.multiplier * q_target_[j.q_index] + j.offset;
    if (j.type != JointType::kContinuous && j.upper - j.lower > 8.0 * options_.torque_limit_band)
      qt = std::clamp(qt, j.lower + 2.0 * options_.torque_limit_band, j.upper - 2.0 * options_.torque_limit_band);
    const double vt = j.multiplier * qdot_target_[j.q_index];
    m.qdd_body[b] = w * w * (qt - m.robot->getJointPos(link)) + 2.0 * z * w * (vt - m.qd_body[b]);
  }
  InverseDynamicsBodies(model, *m.data, &m.inertials, m.qd_body, m.qdd_body, options_.gravity, *m.dyn, m.tau_body);
  m.robot->clearForcesAndTorques();
  for (int link = 0; link < nl; ++link) {
    const int b = m.body_of_link[link];
    if (!model.body(b).joint.moving()) continue;
    const double tau = std::clamp(m.tau_body[b], -m.effort[link], m.effort[link]);
    m.tau_body[b] = tau;
    m.robot->addJointTorque(link, tau);
  }
}

Eigen::VectorXd World::JointTorques() const {
  const Impl& m = *impl_;
  Eigen::VectorXd t = Eigen::VectorXd::Zero(model_->nq());
  for (size_t link = 0; link < m.body_of_link.size(); ++link) {
    const Joint& j = model_->body(m.body_of_link[link]).joint;
    if (j.moving() && j.q_index >= 0 && j.mimic_of.empty()) t[j.q_index] = m.tau_body[m.body_of_link[link]];
  }
  return t;
}

Eigen::VectorXd World::JointPositions() const {
  const Impl& m = *impl_;
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model_->nq());
  for (size_t link = 0; link < m.body_of_link.size(); ++link) {
    const Joint& j = model_->body(m.body_of_link[link]).joint;
    if (j.moving() && j.q_index >= 0 && j.mimic_of.empty()) q[j.q_index] = m.robot->getJointPos(static_cast<int>(link));
  }
  return q;
}

Eigen::VectorXd World::JointVelocities() const {
  const Impl& m = *impl_;
  Eigen::VectorXd v = Eigen::VectorXd::Zero(model_->nq());
  for (size_t link = 0; link < m.body_of_link.size(); ++link) {
    const Joint& j = model_->body(m.body_of_link[link]).joint;
    if (j.moving() && j.q_index >= 0 && j.mimic_of.empty()) v[j.q_index] = m.robot->getJointVel(static_cast<int>(link));
  }
  return v;
}

Iso3 World::BodyPose(int body) const {
  const Impl& m = *impl_;
  if (body <= 0 || body >= model_->num_bodies())
    throw InputError("sim::World::BodyPose: body " + std::to_string(body) + " is not a robot link or an object");
  Iso3 X_WL;
  if (m.link_of_body[body] >= 0)
    X_WL = FromBt(m.robot->getLink(m.link_of_body[body]).m_cachedWorldTransform);
  else
    X_WL = FromBt(m.rigid[m.object_index[body]]->getWorldTransform());
  return X_WL * m.X_BL[body].inverse();
}

Role World::role(int body) const { return body < 0 ? Role::kFloor : impl_->roles.at(body); }

Vec3 World::ObjectVelocity(int body) const {
  const Impl& m = *impl_;
  if (body < 0 || body >= model_->num_bodies() || m.object_index[body] < 0)
    throw InputError("sim::World::ObjectVelocity: body " + std::to_string(body) + " is not an object");
  const btRigidBody& rb = *m.rigid[m.object_index[body]];
  const Vec3 r = -(BodyPose(body).linear() * m.X_BL[body].translation());  // COM → frame origin, world
  return FromBt(rb.getLinearVelocity()) + FromBt(rb.getAngularVelocity()).cross(r);
}

void World::MoveObject(int body, const Iso3& X_WO) {
  Impl& m = *impl_;
  if (body < 0 || body >= model_->num_bodies() || m.object_index[body] < 0)
    throw InputError("sim::World::MoveObject: body " + std::to_string(body) + " is not an object");
  btRigidBody& rb = *m.rigid[m.object_index[body]];
  rb.setWorldTransform(ToBt(X_WO * m.X_BL[body]));
  rb.setInterpolationWorldTransform(rb.getWorldTransform());
  rb.setLinearVelocity(btVector3(0, 0, 0));
  rb.setAngularVelocity(btVector3(0, 0, 0));
  m.world->updateSingleAabb(&rb);
  rb.activate(true);
}

void World::Grasp(int object, int hand) {
  Impl& m = *impl_;
  if (object < 0 || object >= model_->num_bodies() || m.object_index[object] < 0)
    throw InputError("sim::World::Grasp: body " + std::to_string(object) + " is not an object");
  if (hand < 0 || hand >= model_->num_bodies() || m.link_of_body[hand] < 0)
    throw InputError("sim::World::Grasp: body " + std::to_string(hand) + " is not a robot body");
  if (m.grasps.count(object))
    throw InputError("sim::World::Grasp: '" + model_->body(object).name + "' is already grasped");
  btRigidBody* rb = m.rigid[m.object_index[object]].get();
  const int link = m.link_of_body[hand];
  const btTransform X_WA = m.robot->getLink(link).m_cachedWorldTransform;
  const btTransform X_WB = rb->getWorldTransform();
  const btTransform X_AB = X_WA.inverse() * X_WB;
  auto c = std::make_unique<btMultiBodyFixedConstraint>(m.robot.get(), link, rb, X_AB.getOrigin(), btVector3(0, 0, 0),
                                                        X_AB.getBasis(), btMatrix3x3::getIdentity());
  c->setMaxAppliedImpulse(1e3);
  rb->activate(true);
  m.world->addMultiBodyConstraint(c.get());
  m.grasps[object] = std::move(c);
  m.grasp_hand[object] = hand;
}

void World::Release(int object) {
  Impl& m = *impl_;
  auto it = m.grasps.find(object);
  if (it == m.grasps.end()) return;
  m.world->removeMultiBodyConstraint(it->second.get());
  m.rigid[m.object_index[object]]->activate(true);
  m.grasps.erase(it);
  m.grasp_hand.erase(object);
}

bool World::IsGrasped(int object) const { return impl_->grasps.count(object) > 0; }

int World::GraspingBody(int object) const {
  auto it = impl_->grasp_hand.find(object);
  return it == impl_->grasp_hand.end() ? -1 : it->second;
}

void World::IgnoreContacts(int robot_body, int object, bool ignore) {
  Impl& m = *impl_;
  if (object < 0 || object >= model_->num_bodies() || m.object_index[object] < 0)
    throw InputError("sim::World::IgnoreContacts: body " + std::to_string(object) + " is not an object");
  if (robot_body < 0 || robot_body >= model_->num_bodies() || m.link_of_body[robot_body] < 0)
    throw InputError("sim::World::IgnoreContacts: body " + std::to_string(robot_body) + " is not a robot body");
  btCollisionObject* col = m.robot->getLink(m.link_of_body[robot_body]).m_collider;
  if (!col || !m.body_shape[robot_body]) return;
  btRigidBody* rb = m.rigid[m.object_index[object]].get();
  rb->setIgnoreCollisionCheck(col, ignore);
  col->setIgnoreCollisionCheck(rb, ignore);
}

void World::UpdateContacts() {
  Impl& m = *impl_;
  const int nm = m.dispatcher.getNumManifolds();
  for (int i = 0; i < nm; ++i) {
    const btPersistentManifold* man = m.dispatcher.getManifoldByIndexInternal(i);
    bool touch = false;
    for (int k = 0; k < man->getNumContacts() && !touch; ++k)
      touch = man->getContactPoint(k).getDistance() < options_.contact_distance;
    if (!touch) continue;
    int a = m.BodyOf(man->getBody0()), b = m.BodyOf(man->getBody1());
    if (a == b) continue;
    // Order: robot first, then by role, then by index.
    auto rank = [&](int x) { return std::make_pair(static_cast<int>(role(x)), x); };
    if (rank(b) < rank(a)) std::swap(a, b);
    const auto key = std::make_pair(a, b);
    auto it = m.touching.find(key);
    if (it == m.touching.end()) {
      m.touching[key] = time_;
      events_.push_back({time_, true, BodyName(a), BodyName(b),
                         std::string(RoleName(role(a))) + "-" + RoleName(role(b))});
    } else {
      it->second = time_;
    }
  }
  for (auto it = m.touching.begin(); it != m.touching.end();) {
    if (it->second < time_ - options_.end_delay + 1e-12) {
      const auto [a, b] = it->first;
      events_.push_back({it->second + options_.time_step, false, BodyName(a), BodyName(b),
                         std::string(RoleName(role(a))) + "-" + RoleName(role(b))});
      it = m.touching.erase(it);
    } else {
      ++it;
    }
  }
}

std::vector<std::pair<int, int>> World::Contacts() const {
  std::vector<std::pair<int, int>> out;
  for (const auto& [key, t] : impl_->touching)
    if (t >= time_ - 1e-12) out.push_back(key);
  return out;
}

std::string World::BodyName(int body) const { return body < 0 ? "floor" : model_->body(body).name; }

double World::Distance(int body_a, int body_b) const {
  const Impl& m = *impl_;
  auto check = [&](int b) {
    if (b <= 0 || b >= model_->num_bodies())
      throw InputError("sim::World::Distance: body " + std::to_string(b) + " is not a robot link or an object");
  };
  check(body_a);
  check(body_b);
  const auto* sa = static_cast<const btCompoundShape*>(m.body_shape[body_a]);
  const auto* sb = static_cast<const btCompoundShape*>(m.body_shape[body_b]);
  if (!sa || !sb) return std::numeric_limits<double>::infinity();
  const btTransform X_WA = ToBt(BodyPose(body_a) * m.X_BL[body_a]);
  const btTransform X_WB = ToBt(BodyPose(body_b) * m.X_BL[body_b]);
  double best = std::numeric_limits<double>::infinity();
  btVoronoiSimplexSolver simplex;
  btGjkEpaPenetrationDepthSolver epa;
  for (int i = 0; i < sa->getNumChildShapes(); ++i)
    for (int k = 0; k < sb->getNumChildShapes(); ++k) {
      const auto* ca = static_cast<const btConvexShape*>(sa->getChildShape(i));
      const auto* cb = static_cast<const btConvexShape*>(sb->getChildShape(k));
      btGjkPairDetector gjk(ca, cb, &simplex, &epa);
      btGjkPairDetector::ClosestPointInput in;
      in.m_transformA = X_WA * sa->getChildTransform(i);
      in.m_transformB = X_WB * sb->getChildTransform(k);
      btPointCollector out;
      gjk.getClosestPoints(in, out, nullptr);
      if (out.m_hasResult) best = std::min(best, static_cast<double>(out.m_distance));
    }
  return best;
}

int World::RayTest(const Vec3& from, const Vec3& to, const std::vector<int>& ignore, double* fraction) const {
  if (!from.allFinite() || !to.allFinite()) throw InputError("sim::World::RayTest: the ray's end points must be finite");
  Impl& m = *impl_;
  // Colliders move with the robot between steps only through Bullet's own update; a query
  // right after construction or MoveObject needs the current bounding boxes.
  m.world->updateAabbs();
  btCollisionWorld::AllHitsRayResultCallback hits(ToBt(from), ToBt(to));
  m.world->rayTest(ToBt(from), ToBt(to), hits);
  int best = kNoHit;
  double best_f = 2.0;
  for (int i = 0; i < hits.m_collisionObjects.size(); ++i) {
    const int b = m.BodyOf(hits.m_collisionObjects[i]);
    if (std::find(ignore.begin(), ignore.end(), b) != ignore.end()) continue;
    const double f = hits.m_hitFractions[i];
    if (f < best_f) best_f = f, best = b;
  }
  if (fraction) *fraction = best == kNoHit ? 1.0 : best_f;
  return best;
}

}  // namespace motif::sim
