#include "model/collision_shapes.h"

#include "model/collada.h"

#include "model/error.h"

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/detail/convexity_based_algorithm/gjk_libccd.h>
#include <fcl/narrowphase/contact_point.h>
#include <fcl/narrowphase/detail/primitive_shape_algorithm/box_box.h>
#include <fcl/narrowphase/detail/primitive_shape_algorithm/capsule_capsule.h>
#include <fcl/narrowphase/detail/primitive_shape_algorithm/sphere_box.h>
#include <fcl/narrowphase/detail/primitive_shape_algorithm/sphere_cylinder.h>

#include <ccd/ccd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace motif {

namespace fd = fcl::detail;

namespace collision_internal {

// The FCL shapes of one CollisionShape. Spheres and capsules also get a capsule (a sphere is
// a capsule of length 0) for fcl's exact sphere-swept distance.
struct FclShape {
  std::unique_ptr<fcl::Boxd> box;
  std::unique_ptr<fcl::Sphered> sphere;
  std::unique_ptr<fcl::Cylinderd> cylinder;
  std::unique_ptr<fcl::Capsuled> swept;
  std::vector<Vec3> vertices;  // meshes: distinct vertices, scaled, in the shape frame
  Vec3 centroid = Vec3::Zero();
};

struct FclShapes {
  std::vector<FclShape> shapes;
};

// Convex hull of a vertex set, as a libccd object.
struct CcdHull : fd::ccd_obj_t {
  const Vec3* vertices;
  std::size_t count;
  double centroid[3];  // a point inside the hull, shape frame (MPR needs one)
};

// The libccd object of one shape (its pose is refreshed per query).
struct CcdObject {
  union {
    fd::ccd_box_t box;
    fd::ccd_sphere_t sphere;
    fd::ccd_cyl_t cylinder;
    fd::ccd_cap_t capsule;
    CcdHull hull;
  };
  void* object = nullptr;
  fd::ccd_obj_t* pose = nullptr;
  ccd_support_fn support = nullptr;
  ccd_center_fn center = nullptr;
};

// Reused output buffers of fcl's intersection tests.
struct Scratch {
  std::vector<fcl::ContactPoint<double>> contacts;
};

}  // namespace collision_internal

using collision_internal::CcdHull;
using collision_internal::CcdObject;
using collision_internal::FclShape;
using collision_internal::Scratch;
using collision_internal::FclShapes;

namespace {

void SupportHull(const void* obj, const ccd_vec3_t* dir_W, ccd_vec3_t* v) {
  const auto* h = static_cast<const CcdHull*>(obj);
  ccd_vec3_t dir;
  ccdVec3Copy(&dir, dir_W);
  ccdQuatRotVec(&dir, &h->rot_inv);
  const Vec3 d(dir.v[0], dir.v[1], dir.v[2]);
  std::size_t best = 0;
  double best_dot = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < h->count; ++i) {
    const double s = d.dot(h->vertices[i]);
    if (s > best_dot) {
      best_dot = s;
      best = i;
    }
  }
  const Vec3& p = h->vertices[best];
  ccdVec3Set(v, p.x(), p.y(), p.z());
  ccdQuatRotVec(v, &h->rot);
  ccdVec3Add(v, &h->pos);
}

void CenterHull(const void* obj, ccd_vec3_t* c) {
  const auto* h = static_cast<const CcdHull*>(obj);
  ccdVec3Set(c, h->centroid[0], h->centroid[1], h->centroid[2]);
  ccdQuatRotVec(c, &h->rot);
  ccdVec3Add(c, &h->pos);
}

// Half-width of shape s (pose X) projected on the world unit axis L: max over the shape's
// points p of |L·(p − centre)|. Boxes, cylinders, spheres and capsules are symmetric about their
// origin, so this is their support; a mesh gets its bounding radius about its origin.
double ProjectedRadius(const CollisionShape& cs, const FclShape& fs, const Mat3& R, const Vec3& L) {
  switch (cs.kind) {
    case Geometry::Kind::kBox: {
      const Vec3 l = R.transpose() * L;
      return 0.5 * (fs.box->side.x() * std::abs(l.x()) + fs.box->side.y() * std::abs(l.y()) +
                    fs.box->side.z() * std::abs(l.z()));
    }
    case Geometry::Kind::kCylinder: {
      const double lz = std::abs(L.dot(R.col(2)));
      return fs.cylinder->radius * std::sqrt(std::max(0.0, 1.0 - lz * lz)) + 0.5 * fs.cylinder->lz * lz;
    }
    case Geometry::Kind::kSphere:
    case Geometry::Kind::kCapsule:
      return fs.swept->radius + 0.5 * fs.swept->lz * std::abs(L.dot(R.col(2)));
    case Geometry::Kind::kMesh:
      break;
  }
  return cs.bounding_radius;
}

// The axes of shape s that can separate it from another (a box's three, the axis of a
// cylinder or capsule); returns their number.
int SeparatingAxes(const CollisionShape& cs, const Mat3& R, Vec3* axes) {
  switch (cs.kind) {
    case Geometry::Kind::kBox:
      axes[0] = R.col(0);
      axes[1] = R.col(1);
      axes[2] = R.col(2);
      return 3;
    case Geometry::Kind::kCylinder:
    case Geometry::Kind::kCapsule:
      axes[0] = R.col(2);
      return 1;
    case Geometry::Kind::kSphere:
    case Geometry::Kind::kMesh:
      break;
  }
  return 0;
}

bool IsSwept(Geometry::Kind k) { return k == Geometry::Kind::kSphere || k == Geometry::Kind::kCapsule; }

std::string ShapeName(const Model& model, int body, int geometry) {
  return "body '" + model.body(body).name + "' shape " + std::to_string(geometry) + " (" +
         GeometryKindName(model.body(body).collisions[geometry].kind) + ")";
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Builds the FCL shape of a geometry; returns false (with a note) for shapes left out.
bool MakeShape(const Model& model, int body, int gi, CollisionShape& cs, FclShape& fs, std::string& note) {
  const Geometry& g = model.body(body).collisions[gi];
  const Vec3& s = g.size;
  auto bad = [&](const std::string& what) {
    return InputError("collision model: " + ShapeName(model, body, gi) + ": expected " + what + ", got size (" +
                      std::to_string(s.x()) + ", " + std::to_string(s.y()) + ", " + std::to_string(s.z()) + ")");
  };
  if (!s.allFinite()) throw bad("finite sizes");
  cs.body = body;
  cs.geometry = gi;
  cs.kind = g.kind;
  cs.X_BG = g.X_BG;
  switch (g.kind) {
    case Geometry::Kind::kBox:
      if (!(s.minCoeff() > 0.0)) throw bad("box extents > 0");
      fs.box = std::make_unique<fcl::Boxd>(s.x(), s.y(), s.z());
      cs.bounding_radius = 0.5 * s.norm();
      return true;
    case Geometry::Kind::kSphere:
      if (!(s.x() > 0.0)) throw bad("radius > 0");
      fs.sphere = std::make_unique<fcl::Sphered>(s.x());
      fs.swept = std::make_unique<fcl::Capsuled>(s.x(), 0.0);
      cs.bounding_radius = s.x();
      return true;
    case Geometry::Kind::kCylinder:
      if (!(s.x() > 0.0) || !(s.y() > 0.0)) throw bad("radius > 0 and length > 0");
      fs.cylinder = std::make_unique<fcl::Cylinderd>(s.x(), s.y());
      cs.bounding_radius = std::hypot(s.x(), 0.5 * s.y());
      return true;
    case Geometry::Kind::kCapsule:
      if (!(s.x() > 0.0) || !(s.y() >= 0.0)) throw bad("radius > 0 and length >= 0");
      fs.swept = std::make_unique<fcl::Capsuled>(s.x(), s.y());
      cs.bounding_radius = s.x() + 0.5 * s.y();
      return true;
    case Geometry::Kind::kMesh: {
      const std::string ext = Lower(std::filesystem::path(g.mesh).extension().string());
      if (ext != ".stl" && ext != ".dae") {
        note = ShapeName(model, body, gi) + ": mesh '" + g.mesh + "': only STL and COLLADA (.dae) meshes are read";
        return false;
      }
      if (!(s.minCoeff() > 0.0)) throw bad("mesh scale > 0");
      std::vector<Vec3> v;
      try {
        v = ext == ".dae" ? ReadColladaVertices(g.mesh) : ReadStlVertices(g.mesh);
      } catch (const InputError& e) {
        throw InputError("collision model: " + ShapeName(model, body, gi) + ": " + e.what());
      }
      for (Vec3& p : v) p = p.cwiseProduct(s);
      std::sort(v.begin(), v.end(), [](const Vec3& a, const Vec3& b) {
        return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
      });
      v.erase(std::unique(v.begin(), v.end()), v.end());
      Vec3 c = Vec3::Zero();
      double r = 0.0;
      for (const Vec3& p : v) {
        c += p;
        r = std::max(r, p.norm());
      }
      fs.centroid = c / static_cast<double>(v.size());
      fs.vertices = std::move(v);
      cs.bounding_radius = r;
      return true;
    }
  }
  return false;
}

void InitCcd(const CollisionShape& cs, const FclShape& fs, CcdObject& o) {
  switch (cs.kind) {
    case Geometry::Kind::kBox:
      o.box.dim[0] = 0.5 * fs.box->side[0];
      o.box.dim[1] = 0.5 * fs.box->side[1];
      o.box.dim[2] = 0.5 * fs.box->side[2];
      o.object = &o.box;
      o.pose = &o.box;
      o.support = fd::GJKInitializer<double, fcl::Boxd>::getSupportFunction();
      o.center = fd::GJKInitializer<double, fcl::Boxd>::getCenterFunction();
      break;
    case Geometry::Kind::kSphere:
      o.sphere.radius = fs.sphere->radius;
      o.object = &o.sphere;
      o.pose = &o.sphere;
      o.support = fd::GJKInitializer<double, fcl::Sphered>::getSupportFunction();
      o.center = fd::GJKInitializer<double, fcl::Sphered>::getCenterFunction();
      break;
    case Geometry::Kind::kCylinder:
      o.cylinder.radius = fs.cylinder->radius;
      o.cylinder.height = 0.5 * fs.cylinder->lz;
      o.object = &o.cylinder;
      o.pose = &o.cylinder;
      o.support = fd::GJKInitializer<double, fcl::Cylinderd>::getSupportFunction();
      o.center = fd::GJKInitializer<double, fcl::Cylinderd>::getCenterFunction();
      break;
    case Geometry::Kind::kCapsule:
      o.capsule.radius = fs.swept->radius;
      o.capsule.height = 0.5 * fs.swept->lz;
      o.object = &o.capsule;
      o.pose = &o.capsule;
      o.support = fd::GJKInitializer<double, fcl::Capsuled>::getSupportFunction();
      o.center = fd::GJKInitializer<double, fcl::Capsuled>::getCenterFunction();
      break;
    case Geometry::Kind::kMesh:
      o.hull.vertices = fs.vertices.data();
      o.hull.count = fs.vertices.size();
      for (int k = 0; k < 3; ++k) o.hull.centroid[k] = fs.centroid[k];
      o.object = &o.hull;
      o.pose = &o.hull;
      o.support = &SupportHull;
      o.center = &CenterHull;
      break;
  }
  ccdVec3Set(&o.pose->pos, 0, 0, 0);
  ccdQuatSet(&o.pose->rot, 0, 0, 0, 1);
  ccdQuatSet(&o.pose->rot_inv, 0, 0, 0, 1);
}

void SetCcdPose(const Iso3& X, fd::ccd_obj_t* o) {
  const Eigen::Quaterniond q(X.linear());
  const Vec3& p = X.translation();
  ccdVec3Set(&o->pos, p.x(), p.y(), p.z());
  ccdQuatSet(&o->rot, q.x(), q.y(), q.z(), q.w());
  ccdQuatInvert2(&o->rot_inv, &o->rot);
}

// Unit normal from A towards B for signed distance d and nearest points; `fallback` when the
// points coincide (touching).
Vec3 NormalFrom(double d, const Vec3& p_a, const Vec3& p_b, const Vec3& fallback) {
  const Vec3 diff = p_b - p_a;
  const double len = diff.norm();
  if (len > 1e-12) return (d >= 0.0 ? 1.0 : -1.0) * diff / len;
  const double fl = fallback.norm();
  return fl > 1e-12 ? Vec3(fallback / fl) : Vec3::UnitX();
}

// A penetration given as contact position, unit normal from A to B and depth.
void SetContact(const Vec3& pos, const Vec3& n_AB, double depth, PairDistance& r) {
  r.distance = -depth;
  r.p_WA = pos + 0.5 * depth * n_AB;
  r.p_WB = pos - 0.5 * depth * n_AB;
  r.normal = n_AB;
}

}  // namespace

// ---- ShapeSet ---------------------------------------------------------------------------

ShapeSet::ShapeSet(const Model& model) : fcl_(std::make_unique<FclShapes>()) {
  const int nb = model.num_bodies();
  body_first_.assign(nb, 0);
  body_num_.assign(nb, 0);
  for (int b = 0; b < nb; ++b) {
    body_first_[b] = static_cast<int>(shapes_.size());
    const auto& geoms = model.body(b).collisions;
    for (int g = 0; g < static_cast<int>(geoms.size()); ++g) {
      CollisionShape cs;
      FclShape fs;
      std::string note;
      if (MakeShape(model, b, g, cs, fs, note)) {
        shapes_.push_back(cs);
        fcl_->shapes.push_back(std::move(fs));
      } else {
        skipped_.push_back(note);
      }
    }
    body_num_[b] = static_cast<int>(shapes_.size()) - body_first_[b];
  }
}

ShapeSet::~ShapeSet() = default;

// ---- ShapeQuery -------------------------------------------------------------------------

ShapeQuery::ShapeQuery(std::shared_ptr<const ShapeSet> set, const NarrowPhaseOptions& options)
    : set_(std::move(set)),
      options_(options),
      ccd_(new CcdObject[set_->shapes().size()]),
      X_WG_(set_->shapes().size(), Iso3::Identity()),
      stamp_(set_->shapes().size(), 0),
      ccd_stamp_(set_->shapes().size(), 0),
      scratch_(std::make_unique<Scratch>()) {
  scratch_->contacts.reserve(16);  // box–box gives at most 4, sphere pairs 1
  for (std::size_t s = 0; s < set_->shapes().size(); ++s) InitCcd(set_->shapes_[s], set_->fcl_->shapes[s], ccd_[s]);
}

ShapeQuery::~ShapeQuery() = default;
ShapeQuery::ShapeQuery(ShapeQuery&&) noexcept = default;
ShapeQuery& ShapeQuery::operator=(ShapeQuery&&) noexcept = default;

void ShapeQuery::NewQuery() {
  if (++current_stamp_ == 0) {  // wrapped: forget every stamp
    std::fill(stamp_.begin(), stamp_.end(), 0u);
    std::fill(ccd_stamp_.begin(), ccd_stamp_.end(), 0u);
    current_stamp_ = 1;
  }
}

const Iso3& ShapeQuery::Pose(const Data& data, int s) {
  if (stamp_[s] != current_stamp_) {
    const CollisionShape& cs = set_->shapes_[s];
    X_WG_[s] = data.X_WB[cs.body] * cs.X_BG;
    stamp_[s] = current_stamp_;
  }
  return X_WG_[s];
}

void* ShapeQuery::Ccd(const Data& data, int s) {
  const Iso3& X = Pose(data, s);
  CcdObject& o = ccd_[s];
  if (ccd_stamp_[s] != current_stamp_) {
    SetCcdPose(X, o.pose);
    ccd_stamp_[s] = current_stamp_;
  }
  return o.object;
}

double ShapeQuery::Bound(const Data& data, int sa, int sb) {
  const Iso3& Xa = Pose(data, sa);
  const Iso3& Xb = Pose(data, sb);
  return (Xb.translation() - Xa.translation()).norm() - set_->shapes_[sa].bounding_radius -
         set_->shapes_[sb].bounding_radius;
}

// The contact of fcl's exact intersection tests (sphere–box, sphere–cylinder, box–box)
// with the largest depth; false if they report none (touching).
bool ShapeQuery::DeepestContact(bool flip, PairDistance& r) const {
  const auto& contacts = scratch_->contacts;
  if (contacts.empty()) return false;
  const fcl::ContactPoint<double>* best = &contacts[0];
  for (const auto& c : contacts)
    if (c.penetration_depth > best->penetration_depth) best = &c;
  const Vec3 n = best->normal.norm() > 1e-12 ? Vec3(best->normal.normalized()) : Vec3::UnitX();
  SetContact(best->pos, flip ? Vec3(-n) : n, std::max(0.0, best->penetration_depth), r);
  return true;
}

// libccd penetration depth (MPR, libccd's EPA or FCL's EPA) of two overlapping shapes.
void ShapeQuery::Penetration(const Data& data, int sa, int sb, PairDistance& r) {
  void* oa = Ccd(data, sa);
  void* ob = Ccd(data, sb);
  const CcdObject& ca = ccd_[sa];
  const CcdObject& cb = ccd_[sb];
  const NarrowPhaseOptions& opt = options_;
  const unsigned iters = static_cast<unsigned>(std::max(1, opt.gjk_max_iterations));
  const Vec3 centres = X_WG_[sb].translation() - X_WG_[sa].translation();
  if (opt.penetration == PenetrationMethod::kEpa) {
    ccd_t ccd;
    CCD_INIT(&ccd);
    ccd.support1 = ca.support;
    ccd.support2 = cb.support;
    ccd.center1 = ca.center;
    ccd.center2 = cb.center;
    ccd.max_iterations = iters;
    ccd.epa_tolerance = opt.epa_tolerance;
    ccd_real_t depth = 0;
    ccd_vec3_t dir, pos;
    if (ccdGJKPenetration(oa, ob, &ccd, &depth, &dir, &pos) == 0 && std::isfinite(depth)) {
      const Vec3 n(dir.v[0], dir.v[1], dir.v[2]);
      if (n.allFinite() && n.norm() > 1e-12) {
        SetContact(Vec3(pos.v[0], pos.v[1], pos.v[2]), n.normalized(), depth, r);
        return;
      }
    }
  } else if (opt.penetration == PenetrationMethod::kFclEpa) {
    double d = 0.0;
    Vec3 pa = Vec3::Zero(), pb = Vec3::Zero();
    try {
      fd::GJKSignedDistance<double>(oa, ca.support, ob, cb.support, iters, opt.epa_tolerance, &d, &pa, &pb);
      if (std::isfinite(d) && d <= 0.0 && pa.allFinite() && pb.allFinite()) {
        r.distance = d;
        r.p_WA = pa;
        r.p_WB = pb;
        r.normal = NormalFrom(d, pa, pb, centres);
        return;
      }
    } catch (const std::exception&) {
      // EPA gave up on a degenerate polytope: MPR below
    }
  }
  Vec3 pos, dir;
  double depth = 0.0;
  if (fd::GJKCollide<double>(oa, ca.support, ca.center, ob, cb.support, cb.center, iters, opt.gjk_tolerance, &pos,
                             &depth, &dir) &&
      dir.norm() > 1e-12) {
    SetContact(pos, dir.normalized(), depth, r);
  } else {  // GJK saw contact, MPR none: touching within the tolerances
    r.distance = 0.0;
    r.p_WA = r.p_WB = 0.5 * (X_WG_[sa].translation() + X_WG_[sb].translation());
    r.normal = NormalFrom(0, r.p_WA, r.p_WB, centres);
  }
}

// libccd GJK distance of two shapes; Penetration() when they overlap.
void ShapeQuery::Libccd(const Data& data, int sa, int sb, PairDistance& r) {
  void* oa = Ccd(data, sa);
  void* ob = Ccd(data, sb);
  const CcdObject& ca = ccd_[sa];
  const CcdObject& cb = ccd_[sb];
  const NarrowPhaseOptions& opt = options_;
  const unsigned iters = static_cast<unsigned>(std::max(1, opt.gjk_max_iterations));
  double d = 0.0;
  Vec3 pa = Vec3::Zero(), pb = Vec3::Zero();
  if (!fd::GJKDistance<double>(oa, ca.support, ob, cb.support, iters, opt.gjk_tolerance, &d, &pa, &pb)) {
    Penetration(data, sa, sb, r);
    return;
  }
  r.distance = d;
  r.p_WA = pa;
  r.p_WB = pb;
  const Vec3 centres = X_WG_[sb].translation() - X_WG_[sa].translation();
  if ((pb - pa).norm() > 1e-12) {
    r.normal = NormalFrom(d, pa, pb, centres);
    return;
  }
  // Touching: the points coincide; take the contact normal from MPR if it finds one.
  Vec3 pos, dir;
  double depth = 0.0;
  const bool mpr = fd::GJKCollide<double>(oa, ca.support, ca.center, ob, cb.support, cb.center, iters,
                                          opt.gjk_tolerance, &pos, &depth, &dir);
  r.normal = NormalFrom(0, pa, pb, mpr ? dir : centres);
}

void ShapeQuery::Distance(const Data& data, int sa, int sb, double cutoff, PairDistance& r) {
  const CollisionShape& A = set_->shapes_[sa];
  const CollisionShape& B = set_->shapes_[sb];
  const Iso3& Xa = Pose(data, sa);
  const Iso3& Xb = Pose(data, sb);
  const Vec3 c = Xb.translation() - Xa.translation();
  const double cn = c.norm();
  const double lower = cn - A.bounding_radius - B.bounding_radius;
  if (lower >= cutoff) {
    r.exact = false;
    r.distance = lower;
    r.normal = cn > 1e-12 ? Vec3(c / cn) : Vec3::UnitX();
    r.p_WA = Xa.translation() + A.bounding_radius * r.normal;
    r.p_WB = Xb.translation() - B.bounding_radius * r.normal;
    return;
  }
  const FclShape& fa = set_->fcl_->shapes[sa];
  const FclShape& fb = set_->fcl_->shapes[sb];
  if (std::isfinite(cutoff) && cn > 1e-12) {
    // A tighter bound before the narrow phase: for any unit axis L the gap between the shapes'
    // projections, |L·c| − ρ_A(L) − ρ_B(L), is at most their distance. Tried on the centre
    // line and on the shapes' own axes (the separating axes of two boxes' faces).
    Vec3 axes[7];
    axes[0] = c / cn;
    int na = 1;
    na += SeparatingAxes(A, Xa.linear(), axes + na);
    na += SeparatingAxes(B, Xb.linear(), axes + na);
    double gap = lower;
    int best = -1;
    for (int k = 0; k < na; ++k) {
      const double g = std::abs(axes[k].dot(c)) - ProjectedRadius(A, fa, Xa.linear(), axes[k]) -
                       ProjectedRadius(B, fb, Xb.linear(), axes[k]);
      if (g > gap) {
        gap = g;
        best = k;
      }
    }
    if (gap >= cutoff) {
      r.exact = false;
      r.distance = gap;
      r.normal = axes[best].dot(c) >= 0 ? axes[best] : Vec3(-axes[best]);
      r.p_WA = Xa.translation() + A.bounding_radius * r.normal;
      r.p_WB = Xb.translation() - B.bounding_radius * r.normal;
      return;
    }
  }
  r.exact = true;
  const Geometry::Kind ka = A.kind, kb = B.kind;
  if (IsSwept(ka) && IsSwept(kb)) {
    double d = 0.0;
    Vec3 pa, pb;
    fd::capsuleCapsuleDistance<double>(*fa.swept, Xa, *fb.swept, Xb, &d, &pa, &pb);
    r.distance = d;
    r.p_WA = pa;
    r.p_WB = pb;
    r.normal = NormalFrom(d, pa, pb, c);
    return;
  }
  // fcl's closed forms for a separated sphere and box/cylinder (sphere first).
  const bool a_sphere = ka == Geometry::Kind::kSphere, b_sphere = kb == Geometry::Kind::kSphere;
  if (a_sphere || b_sphere) {
    const FclShape& fs = a_sphere ? fa : fb;
    const FclShape& fo = a_sphere ? fb : fa;
    const Iso3& Xs = a_sphere ? Xa : Xb;
    const Iso3& Xo = a_sphere ? Xb : Xa;
    const Geometry::Kind ko = a_sphere ? kb : ka;
    double d = 0.0;
    Vec3 ps, po;
    bool separated = false;
    if (ko == Geometry::Kind::kBox)
      separated = fd::sphereBoxDistance<double>(*fs.sphere, Xs, *fo.box, Xo, &d, &ps, &po);
    else if (ko == Geometry::Kind::kCylinder)
      separated = fd::sphereCylinderDistance<double>(*fs.sphere, Xs, *fo.cylinder, Xo, &d, &ps, &po);
    if (separated) {
      r.distance = d;
      r.p_WA = a_sphere ? ps : po;
      r.p_WB = a_sphere ? po : ps;
      r.normal = NormalFrom(d, r.p_WA, r.p_WB, c);
      return;
    }
    if (ko == Geometry::Kind::kBox || ko == Geometry::Kind::kCylinder) {
      // Penetrating: fcl's exact sphere–box / sphere–cylinder contact (normal from the sphere).
      auto& contacts = scratch_->contacts;
      contacts.clear();
      if (ko == Geometry::Kind::kBox)
        fd::sphereBoxIntersect<double>(*fs.sphere, Xs, *fo.box, Xo, &contacts);
      else
        fd::sphereCylinderIntersect<double>(*fs.sphere, Xs, *fo.cylinder, Xo, &contacts);
      if (!DeepestContact(!a_sphere, r)) {
        r.distance = 0.0;
        r.p_WA = r.p_WB = 0.5 * (Xa.translation() + Xb.translation());
        r.normal = NormalFrom(0, r.p_WA, r.p_WB, c);
      }
      return;
    }
  }
  if (ka == Geometry::Kind::kBox && kb == Geometry::Kind::kBox) {
    // GJK when separated (exact for polytopes); fcl's box–box SAT contact when penetrating.
    void* oa = Ccd(data, sa);
    void* ob = Ccd(data, sb);
    double d = 0.0;
    Vec3 pa, pb;
    const unsigned iters = static_cast<unsigned>(std::max(1, options_.gjk_max_iterations));
    if (fd::GJKDistance<double>(oa, ccd_[sa].support, ob, ccd_[sb].support, iters, options_.gjk_tolerance, &d,
                                &pa, &pb) &&
        (pb - pa).norm() > 1e-12) {
      r.distance = d;
      r.p_WA = pa;
      r.p_WB = pb;
      r.normal = NormalFrom(d, pa, pb, c);
      return;
    }
    auto& contacts = scratch_->contacts;
    contacts.clear();
    Vec3 normal;
    double depth = 0.0;
    int code = 0;
    fd::boxBox2<double>(fa.box->side, Xa, fb.box->side, Xb, normal, &depth, &code, 4, contacts);
    if (!DeepestContact(false, r)) {
      r.distance = 0.0;
      r.p_WA = r.p_WB = 0.5 * (pa + pb);
      r.normal = NormalFrom(0, pa, pb, c);
    }
    return;
  }
  Libccd(data, sa, sb, r);
}

// ---- STL --------------------------------------------------------------------------------

std::vector<Vec3> ReadStlVertices(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("STL file '" + path + "': cannot be opened");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<Vec3> v;
  // Binary: 80-byte header, uint32 count, 50 bytes per triangle. Checked first, since many
  // binary files also begin with "solid".
  if (bytes.size() >= 84) {
    std::uint32_t n = 0;
    std::memcpy(&n, bytes.data() + 80, 4);
    if (84 + 50 * static_cast<std::uint64_t>(n) == bytes.size()) {
      if (n == 0) throw InputError("STL file '" + path + "': no triangles");
      v.reserve(3 * n);
      for (std::uint32_t t = 0; t < n; ++t) {
        const char* tri = bytes.data() + 84 + 50 * static_cast<std::size_t>(t) + 12;
        for (int k = 0; k < 3; ++k) {
          float xyz[3];
          std::memcpy(xyz, tri + 12 * k, 12);
          v.emplace_back(xyz[0], xyz[1], xyz[2]);
          if (!v.back().allFinite())
            throw InputError("STL file '" + path + "': triangle " + std::to_string(t) + " has a non-finite vertex");
        }
      }
      return v;
    }
  }
  const auto start = bytes.find_first_not_of(" \t\r\n");
  if (start == std::string::npos || bytes.compare(start, 5, "solid") != 0)
    throw InputError("STL file '" + path + "': expected a binary STL (84 + 50·n bytes) or an ASCII STL starting with "
                     "'solid'");
  std::istringstream text(bytes);
  std::string word;
  while (text >> word) {
    if (word != "vertex") continue;
    Vec3 p;
    if (!(text >> p.x() >> p.y() >> p.z()) || !p.allFinite())
      throw InputError("STL file '" + path + "': vertex " + std::to_string(v.size()) + ": expected three numbers");
    v.push_back(p);
  }
  if (v.empty() || v.size() % 3 != 0)
    throw InputError("STL file '" + path + "': expected triangles of three vertices, got " + std::to_string(v.size()) +
                     " vertices");
  return v;
}

}  // namespace motif

