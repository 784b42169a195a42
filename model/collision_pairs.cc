#include "model/collision_pairs.h"

#include "model/error.h"

#include <algorithm>

namespace motif {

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

std::vector<BodyRole> AssignRoles(const Model& model) {
  const int nb = model.num_bodies();
  std::vector<BodyRole> roles(nb, BodyRole::kNone);
  for (int b = 0; b < nb; ++b) {
    const Body& body = model.body(b);
    if (!body.is_object) {
      roles[b] = BodyRole::kRobot;
      continue;
    }
    roles[b] = BodyRole::kEnvironment;
    for (int p = body.parent; p > 0; p = model.body(p).parent)
      if (!model.body(p).is_object) {
        roles[b] = BodyRole::kAttached;
        break;
      }
  }
  return roles;
}

int JointSeparation(const Model& model, const ShapeSet& shapes, int a, int b) {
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
      if (x != lca && shapes.body_num_shapes(x) > 0) in_group = false;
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

std::vector<PairCandidate> CandidatePairs(const Model& model, const ShapeSet& shapes,
                                          const std::vector<BodyRole>& roles, const CollisionOptions& options,
                                          bool have_q_attached) {
  const int nb = model.num_bodies();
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
  for (const auto& [x, y] : options.include) include.emplace_back(resolve(x, "include"), resolve(y, "include"));
  for (const auto& [x, y] : options.exclude) exclude.emplace_back(resolve(x, "exclude"), resolve(y, "exclude"));
  auto listed = [&](const std::vector<std::pair<int, int>>& list, int a, int b) {
    for (const auto& [x, y] : list)
      if ((matches(x, a) && matches(y, b)) || (matches(x, b) && matches(y, a))) return true;
    return false;
  };

  std::vector<PairCandidate> candidates;
  for (int a = 0; a < nb; ++a) {
    if (shapes.body_num_shapes(a) == 0) continue;
    for (int b = a + 1; b < nb; ++b) {
      if (shapes.body_num_shapes(b) == 0) continue;
      const bool env_a = roles[a] == BodyRole::kEnvironment, env_b = roles[b] == BodyRole::kEnvironment;
      PairCandidate c;
      c.pair.body_a = env_a && !env_b ? b : a;
      c.pair.body_b = env_a && !env_b ? a : b;
      c.pair.kind = env_a || env_b ? PairKind::kEnvironment : PairKind::kSelf;
      c.pair.attached = roles[a] == BodyRole::kAttached || roles[b] == BodyRole::kAttached;
      const bool forced = listed(include, a, b);
      if (listed(exclude, a, b)) continue;
      if (!forced) {
        if (env_a && env_b) continue;
        const int sep = JointSeparation(model, shapes, a, b);
        if (sep == 0) continue;
        if (c.pair.kind == PairKind::kSelf) {
          if (sep <= options.min_joint_separation) continue;
          if (options.reference_clearance >= 0.0) c.test = c.pair.attached && have_q_attached ? 2 : 1;
        }
      }
      candidates.push_back(c);
    }
  }
  return candidates;
}

void FillPairs(const ShapeSet& shapes, const std::vector<PairCandidate>& candidates,
               std::vector<CollisionPair>& pairs, std::vector<ShapePair>& shape_pairs) {
  pairs.clear();
  shape_pairs.clear();
  for (const PairCandidate& c : candidates) {
    CollisionPair p = c.pair;
    p.first_shape_pair = static_cast<int>(shape_pairs.size());
    const int pi = static_cast<int>(pairs.size());
    for (int i = 0; i < shapes.body_num_shapes(p.body_a); ++i)
      for (int j = 0; j < shapes.body_num_shapes(p.body_b); ++j)
        shape_pairs.push_back({shapes.body_first_shape(p.body_a) + i, shapes.body_first_shape(p.body_b) + j, pi});
    p.num_shape_pairs = static_cast<int>(shape_pairs.size()) - p.first_shape_pair;
    pairs.push_back(p);
  }
}

std::vector<int> SelectPairs(const Model& model, const std::vector<CollisionPair>& pairs, const PairFilter& filter) {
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
  auto in = [](const std::vector<int>& set, int b) {
    return set.empty() || std::find(set.begin(), set.end(), b) != set.end();
  };
  std::vector<int> out;
  for (int i = 0; i < static_cast<int>(pairs.size()); ++i) {
    const CollisionPair& p = pairs[i];
    if (p.kind == PairKind::kSelf && !filter.self) continue;
    if (p.kind == PairKind::kEnvironment && !filter.environment) continue;
    if (filter.attached_only && !p.attached) continue;
    if (!((in(A, p.body_a) && in(B, p.body_b)) || (in(A, p.body_b) && in(B, p.body_a)))) continue;
    out.push_back(i);
  }
  return out;
}

}  // namespace motif
