#include "model/collision.h"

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

struct ShapeStore {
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
using collision_internal::ShapeStore;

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
      if (ext != ".stl") {
        note = ShapeName(model, body, gi) + ": mesh '" + g.mesh + "': only STL meshes are read";
        return false;
      }
      if (!(s.minCoeff() > 0.0)) throw bad("mesh scale > 0");
      std::vector<Vec3> v;
      try {
        v = ReadStlVertices(g.mesh);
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

}  // namespace

// Everything that needs the private parts of both classes.
struct CollisionAccess {
  static void Check(const CollisionModel& cm, const Data& data, CollisionData& cd) {
    if (static_cast<int>(data.X_WB.size()) != cm.num_bodies())
      throw InputError("collision query: Data has " + std::to_string(data.X_WB.size()) +
                       " bodies, the collision model " + std::to_string(cm.num_bodies()) +
                       " (build the CollisionModel for this Model)");
    if (cd.store_.get() != cm.store_.get())
      throw InputError("collision query: CollisionData was built for another CollisionModel");
    // Only after UpdatePairs: the pair list may have changed size.
    if (cd.shape_results.size() != cm.shape_pairs_.size()) cd.shape_results.resize(cm.shape_pairs_.size());
    if (cd.pair_results.size() != cm.pairs_.size()) cd.pair_results.resize(cm.pairs_.size());
    if (++cd.current_stamp_ == 0) {  // wrapped: forget every stamp
      std::fill(cd.stamp_.begin(), cd.stamp_.end(), 0u);
      std::fill(cd.ccd_stamp_.begin(), cd.ccd_stamp_.end(), 0u);
      cd.current_stamp_ = 1;
    }
  }

  static const Iso3& Pose(const CollisionModel& cm, const Data& data, CollisionData& cd, int s) {
    if (cd.stamp_[s] != cd.current_stamp_) {
      const CollisionShape& cs = cm.shapes_[s];
      cd.X_WG_[s] = data.X_WB[cs.body] * cs.X_BG;
      cd.stamp_[s] = cd.current_stamp_;
    }
    return cd.X_WG_[s];
  }

  static void* Ccd(const CollisionModel& cm, const Data& data, CollisionData& cd, int s) {
    const Iso3& X = Pose(cm, data, cd, s);
    CcdObject& o = cd.ccd_[s];
    if (cd.ccd_stamp_[s] != cd.current_stamp_) {
      SetCcdPose(X, o.pose);
      cd.ccd_stamp_[s] = cd.current_stamp_;
    }
    return o.object;
  }

  // A penetration given as contact position, unit normal from A to B and depth.
  static void SetContact(const Vec3& pos, const Vec3& n_AB, double depth, PairDistance& r) {
    r.distance = -depth;
    r.p_WA = pos + 0.5 * depth * n_AB;
    r.p_WB = pos - 0.5 * depth * n_AB;
    r.normal = n_AB;
  }

  // The contact of fcl's exact intersection tests (sphere–box, sphere–cylinder, box–box)
  // with the largest depth; false if they report none (touching).
  static bool DeepestContact(CollisionData& cd, bool flip, PairDistance& r) {
    const auto& contacts = cd.scratch_->contacts;
    if (contacts.empty()) return false;
    const fcl::ContactPoint<double>* best = &contacts[0];
    for (const auto& c : contacts)
      if (c.penetration_depth > best->penetration_depth) best = &c;
    const Vec3 n = best->normal.norm() > 1e-12 ? Vec3(best->normal.normalized()) : Vec3::UnitX();
    SetContact(best->pos, flip ? Vec3(-n) : n, std::max(0.0, best->penetration_depth), r);
    return true;
  }

  // libccd penetration depth (MPR, libccd's EPA or FCL's EPA) of two overlapping shapes.
  static void Penetration(const CollisionModel& cm, const Data& data, CollisionData& cd, int sa, int sb,
                          PairDistance& r) {
    void* oa = Ccd(cm, data, cd, sa);
    void* ob = Ccd(cm, data, cd, sb);
    const CcdObject& ca = cd.ccd_[sa];
    const CcdObject& cb = cd.ccd_[sb];
    const CollisionOptions& opt = cm.options_;
    const unsigned iters = static_cast<unsigned>(std::max(1, opt.gjk_max_iterations));
    const Vec3 centres = cd.X_WG_[sb].translation() - cd.X_WG_[sa].translation();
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
      r.p_WA = r.p_WB = 0.5 * (cd.X_WG_[sa].translation() + cd.X_WG_[sb].translation());
      r.normal = NormalFrom(0, r.p_WA, r.p_WB, centres);
    }
  }

  // libccd GJK distance of two shapes; Penetration() when they overlap.
  static void Libccd(const CollisionModel& cm, const Data& data, CollisionData& cd, int sa, int sb, PairDistance& r) {
    void* oa = Ccd(cm, data, cd, sa);
    void* ob = Ccd(cm, data, cd, sb);
    const CcdObject& ca = cd.ccd_[sa];
    const CcdObject& cb = cd.ccd_[sb];
    const CollisionOptions& opt = cm.options_;
    const unsigned iters = static_cast<unsigned>(std::max(1, opt.gjk_max_iterations));
    double d = 0.0;
    Vec3 pa = Vec3::Zero(), pb = Vec3::Zero();
    if (!fd::GJKDistance<double>(oa, ca.support, ob, cb.support, iters, opt.gjk_tolerance, &d, &pa, &pb)) {
      Penetration(cm, data, cd, sa, sb, r);
      return;
    }
    r.distance = d;
    r.p_WA = pa;
    r.p_WB = pb;
    const Vec3 centres = cd.X_WG_[sb].translation() - cd.X_WG_[sa].translation();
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

  static void ShapeDistance(const CollisionModel& cm, const Data& data, CollisionData& cd, int k, double cutoff,
                            PairDistance& r) {
    const ShapePair& sp = cm.shape_pairs_[k];
    const int sa = sp.shape_a, sb = sp.shape_b;
    const CollisionShape& A = cm.shapes_[sa];
    const CollisionShape& B = cm.shapes_[sb];
    const Iso3& Xa = Pose(cm, data, cd, sa);
    const Iso3& Xb = Pose(cm, data, cd, sb);
    r.shape_pair = k;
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
    r.exact = true;
    const FclShape& fa = cm.store_->shapes[sa];
    const FclShape& fb = cm.store_->shapes[sb];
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
        auto& contacts = cd.scratch_->contacts;
        contacts.clear();
        if (ko == Geometry::Kind::kBox)
          fd::sphereBoxIntersect<double>(*fs.sphere, Xs, *fo.box, Xo, &contacts);
        else
          fd::sphereCylinderIntersect<double>(*fs.sphere, Xs, *fo.cylinder, Xo, &contacts);
        if (!DeepestContact(cd, !a_sphere, r)) {
          r.distance = 0.0;
          r.p_WA = r.p_WB = 0.5 * (Xa.translation() + Xb.translation());
          r.normal = NormalFrom(0, r.p_WA, r.p_WB, c);
        }
        return;
      }
    }
    if (ka == Geometry::Kind::kBox && kb == Geometry::Kind::kBox) {
      // GJK when separated (exact for polytopes); fcl's box–box SAT contact when penetrating.
      void* oa = Ccd(cm, data, cd, sa);
      void* ob = Ccd(cm, data, cd, sb);
      double d = 0.0;
      Vec3 pa, pb;
      const unsigned iters = static_cast<unsigned>(std::max(1, cm.options_.gjk_max_iterations));
      if (fd::GJKDistance<double>(oa, cd.ccd_[sa].support, ob, cd.ccd_[sb].support, iters, cm.options_.gjk_tolerance, &d,
                                  &pa, &pb) &&
          (pb - pa).norm() > 1e-12) {
        r.distance = d;
        r.p_WA = pa;
        r.p_WB = pb;
        r.normal = NormalFrom(d, pa, pb, c);
        return;
      }
      auto& contacts = cd.scratch_->contacts;
      contacts.clear();
      Vec3 normal;
      double depth = 0.0;
      int code = 0;
      fd::boxBox2<double>(fa.box->side, Xa, fb.box->side, Xb, normal, &depth, &code, 4, contacts);
      if (!DeepestContact(cd, false, r)) {
        r.distance = 0.0;
        r.p_WA = r.p_WB = 0.5 * (pa + pb);
        r.normal = NormalFrom(0, pa, pb, c);
      }
      return;
    }
    Libccd(cm, data, cd, sa, sb, r);
  }

  // Distances of the listed pairs; `running_min`: use the best distance so far as cutoff.
  // Lower bound of a shape pair's distance from the bounding spheres.
  static double Bound(const CollisionModel& cm, const Data& data, CollisionData& cd, int k) {
    const ShapePair& sp = cm.shape_pairs_[k];
    const Iso3& Xa = Pose(cm, data, cd, sp.shape_a);
    const Iso3& Xb = Pose(cm, data, cd, sp.shape_b);
    return (Xb.translation() - Xa.translation()).norm() - cm.shapes_[sp.shape_a].bounding_radius -
           cm.shapes_[sp.shape_b].bounding_radius;
  }

  // Distance of body pair i (minimum over its shape pairs) into cd.pair_results[i]. The shape
  // pair with the smallest bound goes first; the others are computed exactly only if their
  // bound is below the minimum so far (and below `cutoff`).
  static const PairDistance& PairMinimum(const CollisionModel& cm, const Data& data, CollisionData& cd, int i,
                                         double cutoff) {
    const CollisionPair& p = cm.pairs_[i];
    const int first = p.first_shape_pair, n = p.num_shape_pairs;
    int k0 = first;
    if (n > 1) {
      double b0 = std::numeric_limits<double>::infinity();
      for (int k = first; k < first + n; ++k) {
        const double b = Bound(cm, data, cd, k);
        if (b < b0) {
          b0 = b;
          k0 = k;
        }
      }
    }
    PairDistance& pr = cd.pair_results[i];
    pr = PairDistance{};
    double best = cutoff;
    auto take = [&](int k) {
      PairDistance& r = cd.shape_results[k];
      ShapeDistance(cm, data, cd, k, best, r);
      if (r.exact) {
        if (!pr.exact || r.distance < pr.distance) pr = r;
        best = std::min(best, r.distance);
      } else if (!pr.exact && (pr.shape_pair < 0 || r.distance < pr.distance)) {
        pr = r;
      }
    };
    take(k0);
    for (int k = first; k < first + n; ++k)
      if (k != k0) take(k);
    return pr;
  }

  static void Distances(const CollisionModel& cm, const Data& data, CollisionData& cd, std::span<const int> pairs,
                        double cutoff, bool running_min, int* best_pair, double* best) {
    Check(cm, data, cd);
    const int np = cm.num_pairs();
    double best_d = std::numeric_limits<double>::infinity();
    int best_i = -1;
    for (int i : pairs) {
      if (i < 0 || i >= np)
        throw InputError("collision query: pair index " + std::to_string(i) + " out of range [0, " +
                         std::to_string(np) + ")");
      const PairDistance& pr = PairMinimum(cm, data, cd, i, running_min ? std::min(cutoff, best_d) : cutoff);
      if (pr.exact && pr.distance < best_d) {
        best_d = pr.distance;
        best_i = i;
      }
    }
    if (best) *best = best_d;
    if (best_pair) *best_pair = best_i;
  }

  static std::span<const int> All(const CollisionModel& cm) { return cm.all_pairs_; }

  static double Cost(const CollisionModel& cm, const Model& model, const Data& data, CollisionData& cd,
                     std::span<const int> pairs, double margin, Eigen::Ref<Eigen::VectorXd>& grad) {
    if (!(margin > 0.0) || !std::isfinite(margin))
      throw InputError("proximity cost: margin must be a finite number > 0, got " + std::to_string(margin));
    const bool with_grad = grad.size() > 0;
    if (with_grad && grad.size() != model.nq())
      throw InputError("proximity cost: gradient has " + std::to_string(grad.size()) + " entries, expected nq = " +
                       std::to_string(model.nq()));
    Check(cm, data, cd);
    const int np = cm.num_pairs();
    double H = 0.0;
    for (int i : pairs) {
      if (i < 0 || i >= np)
        throw InputError("proximity cost: pair index " + std::to_string(i) + " out of range [0, " +
                         std::to_string(np) + ")");
      const CollisionPair& p = cm.pairs_[i];
      PairDistance& pr = cd.pair_results[i];
      pr = PairDistance{};
      for (int k = p.first_shape_pair; k < p.first_shape_pair + p.num_shape_pairs; ++k) {
        PairDistance& r = cd.shape_results[k];
        ShapeDistance(cm, data, cd, k, margin, r);
        if (r.distance < pr.distance || pr.shape_pair < 0) pr = r;
        if (!r.exact || r.distance >= margin) continue;
        double dh = 0.0;
        H += ProximityPenalty(r.distance, margin, &dh);
        if (with_grad) {
          AddPointJacobianTransposeTimes(model, data, p.body_b, r.p_WB, r.normal, dh, grad);
          AddPointJacobianTransposeTimes(model, data, p.body_a, r.p_WA, r.normal, -dh, grad);
        }
      }
    }
    return H;
  }

};

// ---- CollisionModel ---------------------------------------------------------------------

const char* PairKindName(PairKind kind) { return kind == PairKind::kSelf ? "self" : "environment"; }

const char* BodyRoleName(BodyRole role) {
  switch (role) {
    case BodyRole::kNone: return "none";
    case BodyRole::kRobot: return "robot";
    case BodyRole::kEnvironment: return "environment";
    case BodyRole::kAttached: return "attached";
  }
  return "?";
}

CollisionModel::CollisionModel(const Model& model, CollisionOptions options) : options_(std::move(options)) {
  if (options_.reference_q.size() != 0 && options_.reference_q.size() != model.nq())
    throw InputError("collision model: reference_q has " + std::to_string(options_.reference_q.size()) +
                     " entries, model '" + model.name() + "' has " + std::to_string(model.nq()) + " coordinates");
  if (!(options_.gjk_tolerance > 0.0) || !(options_.epa_tolerance > 0.0))
    throw InputError("collision model: gjk_tolerance and epa_tolerance must be > 0, got " +
                     std::to_string(options_.gjk_tolerance) + " and " + std::to_string(options_.epa_tolerance));
  auto store = std::make_shared<ShapeStore>();
  const int nb = model.num_bodies();
  body_first_shape_.assign(nb, 0);
  body_num_shapes_.assign(nb, 0);
  for (int b = 0; b < nb; ++b) {
    body_first_shape_[b] = static_cast<int>(shapes_.size());
    const auto& geoms = model.body(b).collisions;
    for (int g = 0; g < static_cast<int>(geoms.size()); ++g) {
      CollisionShape cs;
      FclShape fs;
      std::string note;
      if (MakeShape(model, b, g, cs, fs, note)) {
        shapes_.push_back(cs);
        store->shapes.push_back(std::move(fs));
      } else {
        skipped_.push_back(note);
      }
    }
    body_num_shapes_[b] = static_cast<int>(shapes_.size()) - body_first_shape_[b];
  }
  store_ = std::move(store);
  roles_.assign(nb, BodyRole::kNone);
  UpdatePairs(model);
}

CollisionModel::~CollisionModel() = default;
CollisionModel::CollisionModel(const CollisionModel&) = default;
CollisionModel& CollisionModel::operator=(const CollisionModel&) = default;
CollisionModel::CollisionModel(CollisionModel&&) noexcept = default;
CollisionModel& CollisionModel::operator=(CollisionModel&&) noexcept = default;

void CollisionModel::UpdatePairs(const Model& model) { BuildPairs(model, Eigen::VectorXd(), false); }

void CollisionModel::UpdatePairs(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q) {
  if (q.size() != model.nq())
    throw InputError("collision pairs: q has " + std::to_string(q.size()) + " entries, model '" + model.name() +
                     "' has " + std::to_string(model.nq()) + " coordinates");
  BuildPairs(model, q, true);
}

int CollisionModel::JointSeparation(const Model& model, int a, int b) const {
  if (a < 0 || b < 0 || a >= model.num_bodies() || b >= model.num_bodies())
    throw InputError("joint separation: body index out of range");
  int lca = a;
  while (!model.IsAncestor(lca, b)) lca = model.body(lca).parent;
  // Groups of coordinates along each side of the path; a body with shapes ends a group.
  std::vector<std::vector<int>> groups;
  auto side = [&](int x) {
    bool in_group = false;
    while (x != lca) {
      const Joint& j = model.body(x).joint;
      if (j.moving()) {
        if (!in_group) groups.emplace_back();
        groups.back().push_back(j.q_index);
        in_group = true;
      }
      x = model.body(x).parent;
      if (x != lca && body_num_shapes_[x] > 0) in_group = false;
    }
  };
  side(a);
  side(b);
  // Groups driven by a common coordinate (a mimic joint and its master, e.g. the two fingers
  // of a parallel gripper) count once.
  int count = 0;
  std::vector<bool> merged(groups.size(), false);
  for (std::size_t i = 0; i < groups.size(); ++i) {
    if (merged[i]) continue;
    ++count;
    std::vector<int> coords = groups[i];
    for (bool grew = true; grew;) {
      grew = false;
      for (std::size_t k = i + 1; k < groups.size(); ++k) {
        if (merged[k]) continue;
        const bool shares = std::any_of(groups[k].begin(), groups[k].end(), [&](int c) {
          return std::find(coords.begin(), coords.end(), c) != coords.end();
        });
        if (!shares) continue;
        merged[k] = grew = true;
        coords.insert(coords.end(), groups[k].begin(), groups[k].end());
      }
    }
  }
  return count;
}

int CollisionModel::FindPair(int body_a, int body_b) const {
  for (int i = 0; i < num_pairs(); ++i) {
    const CollisionPair& p = pairs_[i];
    if ((p.body_a == body_a && p.body_b == body_b) || (p.body_a == body_b && p.body_b == body_a)) return i;
  }
  return -1;
}

void CollisionModel::BuildPairs(const Model& model, const Eigen::VectorXd& q_attached, bool have_q_attached) {
  const int nb = model.num_bodies();
  if (nb != num_bodies())
    throw InputError("collision pairs: model '" + model.name() + "' has " + std::to_string(nb) +
                     " bodies, the collision model was built for " + std::to_string(num_bodies()) +
                     " (build a new CollisionModel after Model::AddBody)");
  // Roles.
  for (int b = 0; b < nb; ++b) {
    const Body& body = model.body(b);
    if (!body.is_object) {
      roles_[b] = BodyRole::kRobot;
      continue;
    }
    roles_[b] = BodyRole::kEnvironment;
    for (int p = body.parent; p > 0; p = model.body(p).parent)
      if (!model.body(p).is_object) {
        roles_[b] = BodyRole::kAttached;
        break;
      }
  }
  auto resolve = [&](const std::string& name, const char* list) {
    if (name == "*") return -1;
    const int i = model.FindBody(name);
    if (i < 0)
      throw InputError(std::string("collision pairs: ") + list + " names unknown body '" + name + "' in model '" +
                       model.name() + "'");
    return i;
  };
  auto matches = [](int want, int body) { return want < 0 || want == body; };
  std::vector<std::pair<int, int>> include, exclude;
  for (const auto& [x, y] : options_.include) include.emplace_back(resolve(x, "include"), resolve(y, "include"));
  for (const auto& [x, y] : options_.exclude) exclude.emplace_back(resolve(x, "exclude"), resolve(y, "exclude"));
  auto listed = [&](const std::vector<std::pair<int, int>>& list, int a, int b) {
    for (const auto& [x, y] : list)
      if ((matches(x, a) && matches(y, b)) || (matches(x, b) && matches(y, a))) return true;
    return false;
  };

  // Candidates; `test` marks self pairs that need the distance test at a reference pose
  // (1: reference configuration, 2: the attach configuration).
  struct Candidate {
    CollisionPair pair;
    int test = 0;
  };
  std::vector<Candidate> candidates;
  for (int a = 0; a < nb; ++a) {
    if (body_num_shapes_[a] == 0) continue;
    for (int b = a + 1; b < nb; ++b) {
      if (body_num_shapes_[b] == 0) continue;
      const bool env_a = roles_[a] == BodyRole::kEnvironment, env_b = roles_[b] == BodyRole::kEnvironment;
      Candidate c;
      c.pair.body_a = env_a && !env_b ? b : a;
      c.pair.body_b = env_a && !env_b ? a : b;
      c.pair.kind = env_a || env_b ? PairKind::kEnvironment : PairKind::kSelf;
      c.pair.attached = roles_[a] == BodyRole::kAttached || roles_[b] == BodyRole::kAttached;
      const bool forced = listed(include, a, b);
      if (listed(exclude, a, b)) continue;
      if (!forced) {
        if (env_a && env_b) continue;
        const int sep = JointSeparation(model, a, b);
        if (sep == 0) continue;
        if (c.pair.kind == PairKind::kSelf) {
          if (sep <= options_.min_joint_separation) continue;
          if (options_.reference_clearance >= 0.0) c.test = c.pair.attached && have_q_attached ? 2 : 1;
        }
      }
      candidates.push_back(c);
    }
  }
  auto fill = [&](const std::vector<Candidate>& list) {
    pairs_.clear();
    shape_pairs_.clear();
    for (const Candidate& c : list) {
      CollisionPair p = c.pair;
      p.first_shape_pair = static_cast<int>(shape_pairs_.size());
      const int pi = static_cast<int>(pairs_.size());
      for (int i = 0; i < body_num_shapes_[p.body_a]; ++i)
        for (int j = 0; j < body_num_shapes_[p.body_b]; ++j)
          shape_pairs_.push_back({body_first_shape_[p.body_a] + i, body_first_shape_[p.body_b] + j, pi});
      p.num_shape_pairs = static_cast<int>(shape_pairs_.size()) - p.first_shape_pair;
      pairs_.push_back(p);
    }
    all_pairs_.resize(pairs_.size());
    for (std::size_t i = 0; i < all_pairs_.size(); ++i) all_pairs_[i] = static_cast<int>(i);
  };
  fill(candidates);

  // Distance test of self pairs at the reference / attach configuration.
  bool any1 = false, any2 = false;
  for (const Candidate& c : candidates) {
    any1 |= c.test == 1;
    any2 |= c.test == 2;
  }
  if (!any1 && !any2) return;
  std::vector<double> d1, d2;
  auto distances_at = [&](const Eigen::VectorXd& q, std::vector<double>& out) {
    Data data(model);
    ForwardKinematics(model, data, q);
    CollisionData cd(*this);
    ComputeDistances(*this, data, cd);
    out.resize(pairs_.size());
    for (std::size_t i = 0; i < pairs_.size(); ++i) out[i] = cd.pair_results[i].distance;
  };
  if (any1) {
    Eigen::VectorXd q_ref = options_.reference_q;
    if (q_ref.size() == 0) {
      q_ref = Eigen::VectorXd::Zero(model.nq());
      ClampToLimits(model, q_ref);
    }
    distances_at(q_ref, d1);
  }
  if (any2) distances_at(q_attached, d2);
  std::vector<Candidate> kept;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    const Candidate& c = candidates[i];
    if (c.test == 1 && d1[i] <= options_.reference_clearance) continue;
    if (c.test == 2 && d2[i] <= options_.reference_clearance) continue;
    kept.push_back(c);
  }
  fill(kept);
}

std::vector<int> CollisionModel::SelectPairs(const Model& model, const PairFilter& filter) const {
  auto ids = [&](const std::vector<std::string>& names, const char* what) {
    std::vector<int> out;
    for (const std::string& n : names) {
      const int i = model.FindBody(n);
      if (i < 0) throw InputError(std::string("pair filter: ") + what + " names unknown body '" + n + "'");
      out.push_back(i);
    }
    return out;
  };
  const std::vector<int> A = ids(filter.bodies, "bodies"), B = ids(filter.others, "others");
  auto in = [](const std::vector<int>& set, int b) { return set.empty() || std::find(set.begin(), set.end(), b) != set.end(); };
  std::vector<int> out;
  for (int i = 0; i < num_pairs(); ++i) {
    const CollisionPair& p = pairs_[i];
    if (p.kind == PairKind::kSelf && !filter.self) continue;
    if (p.kind == PairKind::kEnvironment && !filter.environment) continue;
    if (filter.attached_only && !p.attached) continue;
    if (!((in(A, p.body_a) && in(B, p.body_b)) || (in(A, p.body_b) && in(B, p.body_a)))) continue;
    out.push_back(i);
  }
  return out;
}

// ---- CollisionData ----------------------------------------------------------------------

CollisionData::CollisionData(const CollisionModel& cm)
    : shape_results(cm.shape_pairs().size()),
      pair_results(cm.pairs().size()),
      store_(cm.store_),
      ccd_(new CcdObject[cm.shapes().size()]),
      X_WG_(cm.shapes().size(), Iso3::Identity()),
      stamp_(cm.shapes().size(), 0),
      ccd_stamp_(cm.shapes().size(), 0),
      scratch_(std::make_unique<collision_internal::Scratch>()) {
  scratch_->contacts.reserve(16);  // box–box gives at most 4, sphere pairs 1
  for (std::size_t s = 0; s < cm.shapes().size(); ++s) InitCcd(cm.shapes()[s], store_->shapes[s], ccd_[s]);
}

CollisionData::~CollisionData() = default;
CollisionData::CollisionData(CollisionData&&) noexcept = default;
CollisionData& CollisionData::operator=(CollisionData&&) noexcept = default;

// ---- queries ----------------------------------------------------------------------------

void ComputeDistances(const CollisionModel& cm, const Data& data, CollisionData& cd, double cutoff) {
  CollisionAccess::Distances(cm, data, cd, CollisionAccess::All(cm), cutoff, false, nullptr, nullptr);
}

void ComputeDistances(const CollisionModel& cm, const Data& data, CollisionData& cd, std::span<const int> pairs,
                      double cutoff) {
  CollisionAccess::Distances(cm, data, cd, pairs, cutoff, false, nullptr, nullptr);
}

double ProximityPenalty(double d, double margin, double* dh) {
  if (d >= margin) {
    if (dh) *dh = 0.0;
    return 0.0;
  }
  const double u = 1.0 - d / margin;
  if (dh) *dh = -3.0 * u * u / margin;
  return u * u * u;
}

double ProximityCost(const CollisionModel& cm, const Model& model, const Data& data, CollisionData& cd, double margin,
                     Eigen::Ref<Eigen::VectorXd> grad) {
  return CollisionAccess::Cost(cm, model, data, cd, CollisionAccess::All(cm), margin, grad);
}

double ProximityCost(const CollisionModel& cm, const Model& model, const Data& data, CollisionData& cd,
                     std::span<const int> pairs, double margin, Eigen::Ref<Eigen::VectorXd> grad) {
  return CollisionAccess::Cost(cm, model, data, cd, pairs, margin, grad);
}

double MinimumDistance(const CollisionModel& cm, const Data& data, CollisionData& cd, int* pair) {
  return MinimumDistance(cm, data, cd, CollisionAccess::All(cm), pair);
}

double MinimumDistance(const CollisionModel& cm, const Data& data, CollisionData& cd, std::span<const int> pairs,
                       int* pair) {
  double best = 0.0;
  CollisionAccess::Distances(cm, data, cd, pairs, std::numeric_limits<double>::infinity(), true, pair, &best);
  return best;
}

std::vector<ClosestPair> ClosestPairs(const CollisionModel& cm, const Model& model, const Data& data,
                                      CollisionData& cd, int count) {
  ComputeDistances(cm, data, cd);
  std::vector<int> order(cm.num_pairs());
  for (int i = 0; i < cm.num_pairs(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](int x, int y) { return cd.pair_results[x].distance < cd.pair_results[y].distance; });
  if (count >= 0 && static_cast<int>(order.size()) > count) order.resize(count);
  std::vector<ClosestPair> out;
  for (int i : order) {
    const CollisionPair& p = cm.pairs()[i];
    out.push_back({i, model.body(p.body_a).name, model.body(p.body_b).name, p.kind, cd.pair_results[i]});
  }
  return out;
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
