// Baxter's COLLADA collision meshes (issue 10): the torso and pedestal meshes of
// ../shared/robots/baxter load (no shape of the URDF is skipped), their vertices are those of
// the STL copies beside them, and `motif inspect` lists them.
#include "model/collada.h"
#include "model/collision.h"
#include "model/model.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <sys/wait.h>

namespace motif {
namespace {

std::string Baxter(const std::string& rel) { return std::string(MOTIF_SHARED_DIR) + "/robots/baxter/" + rel; }

std::pair<Vec3, Vec3> Bounds(const std::vector<Vec3>& v) {
  Vec3 lo = Vec3::Constant(1e9), hi = Vec3::Constant(-1e9);
  for (const Vec3& p : v) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return {lo, hi};
}

TEST(BaxterCollada, MeshesMatchTheirStlCopies) {
  for (const char* mesh : {"meshes/torso/base_link_collision", "meshes/base/pedestal_link_collision"}) {
    const auto [dlo, dhi] = Bounds(ReadColladaVertices(Baxter(std::string(mesh) + ".DAE")));
    const auto [slo, shi] = Bounds(ReadStlVertices(Baxter(std::string(mesh) + ".STL")));
    EXPECT_LT((dlo - slo).cwiseAbs().maxCoeff(), 1e-5) << mesh << ": " << dlo.transpose() << " vs " << slo.transpose();
    EXPECT_LT((dhi - shi).cwiseAbs().maxCoeff(), 1e-5) << mesh << ": " << dhi.transpose() << " vs " << shi.transpose();
    EXPECT_GT((dhi - dlo).minCoeff(), 0.1) << mesh;
  }
}

TEST(BaxterCollada, NoShapeIsSkippedAndInspectListsTheMeshes) {
  const Model model = LoadUrdf(Baxter("baxter.urdf"));
  const CollisionModel cmodel(model);
  EXPECT_TRUE(cmodel.skipped_shapes().empty()) << cmodel.skipped_shapes().front();
  int meshes = 0;
  for (const CollisionShape& s : cmodel.shapes()) meshes += s.kind == Geometry::Kind::kMesh;
  EXPECT_EQ(meshes, 2);
  std::string out;
  FILE* p = ::popen((std::string(MOTIF_EXE) + " inspect " + Baxter("baxter.urdf") + " 2>&1").c_str(), "r");
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int s = ::pclose(p);
  ASSERT_TRUE(WIFEXITED(s) && WEXITSTATUS(s) == 0) << out;
  EXPECT_NE(out.find("mesh shape: body 'torso'"), std::string::npos) << out;
  EXPECT_NE(out.find("mesh shape: body 'pedestal'"), std::string::npos) << out;
  EXPECT_NE(out.find("base_link_collision.DAE"), std::string::npos) << out;
  EXPECT_EQ(out.find("skipped shape"), std::string::npos) << out;
}

}  // namespace
}  // namespace motif
