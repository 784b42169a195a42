// COLLADA (.dae) collision meshes (model/collada.h, issue 10): read with assimp into the
// convex-hull mesh shape, in the document's coordinates (its Z_UP not turned into Y-up, its
// unit and node transforms applied); a malformed file is an InputError naming it, exit 2 on
// the command line.
#include "model/collada.h"
#include "model/collision.h"
#include "model/error.h"
#include "model/kinematics.h"
#include "model/model.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sys/wait.h>
#include <unistd.h>

namespace motif {
namespace {

namespace fs = std::filesystem;

fs::path TempDir() {
  const fs::path d = fs::temp_directory_path() / ("motif_collada_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

// A box [0, 2] x [0, 1] x [0, 1] in centimetres (unit 0.01 m), shifted by a node translation of
// (100, 0, 0) cm: in metres x ∈ [1, 1.02], y, z ∈ [0, 0.01].
std::string BoxDae(const std::string& up_axis = "Z_UP") {
  return R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="centimeter" meter="0.01"/><up_axis>)" + up_axis + R"(</up_axis></asset>
  <library_geometries>
    <geometry id="box-mesh" name="box">
      <mesh>
        <source id="box-positions">
          <float_array id="box-positions-array" count="24">0 0 0 2 0 0 2 1 0 0 1 0 0 0 1 2 0 1 2 1 1 0 1 1</float_array>
          <technique_common><accessor source="#box-positions-array" count="8" stride="3">
            <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
          </accessor></technique_common>
        </source>
        <vertices id="box-vertices"><input semantic="POSITION" source="#box-positions"/></vertices>
        <triangles count="12">
          <input semantic="VERTEX" source="#box-vertices" offset="0"/>
          <p>0 2 1 0 3 2 4 5 6 4 6 7 0 1 5 0 5 4 1 2 6 1 6 5 2 3 7 2 7 6 3 0 4 3 4 7</p>
        </triangles>
      </mesh>
    </geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="Scene" name="Scene">
      <node id="box" name="box"><translate>100 0 0</translate><instance_geometry url="#box-mesh"/></node>
    </visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#Scene"/></scene>
</COLLADA>
)";
}

std::string Write(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
  return p.string();
}

std::string MeshUrdf(const fs::path& dir, const std::string& mesh) {
  return Write(dir / ("robot_" + fs::path(mesh).stem().string() + ".urdf"),
               "<robot name='r'><link name='base'/><link name='arm'><collision><geometry><mesh filename='" + mesh +
                   "'/></geometry></collision></link><joint name='j' type='revolute'><parent link='base'/><child "
                   "link='arm'/><axis xyz='0 0 1'/><limit lower='-1' upper='1' effort='1' velocity='1'/></joint>"
                   "<link name='ball'><collision><origin xyz='1.01 0.005 0.1'/><geometry><sphere radius='0.01'/>"
                   "</geometry></collision></link><joint name='f' type='fixed'><parent link='base'/><child "
                   "link='ball'/></joint></robot>");
}

int RunMotif(const std::string& args, std::string* out) {
  FILE* p = ::popen((std::string(MOTIF_EXE) + " " + args + " 2>&1").c_str(), "r");
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) *out += buf.data();
  const int s = ::pclose(p);
  return WIFEXITED(s) ? WEXITSTATUS(s) : -1;
}

TEST(Collada, VerticesInTheDocumentsFrameWithUnitAndNodeTransform) {
  const fs::path dir = TempDir();
  for (const char* up : {"Z_UP", "Y_UP"}) {
    const std::vector<Vec3> v = ReadColladaVertices(Write(dir / "box.dae", BoxDae(up)));
    Vec3 lo = Vec3::Constant(1e9), hi = Vec3::Constant(-1e9);
    for (const Vec3& p : v) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    // assimp keeps single-precision vertices.
    EXPECT_NEAR(lo.x(), 1.0, 1e-6) << up;
    EXPECT_NEAR(hi.x(), 1.02, 1e-6) << up;
    EXPECT_NEAR(lo.y(), 0.0, 1e-6) << up;
    EXPECT_NEAR(hi.y(), 0.01, 1e-6) << up;
    EXPECT_NEAR(lo.z(), 0.0, 1e-6) << up;
    EXPECT_NEAR(hi.z(), 0.01, 1e-6) << up;
  }
}

TEST(Collada, MeshShapeInTheCollisionModel) {
  const fs::path dir = TempDir();
  const std::string dae = Write(dir / "box.dae", BoxDae());
  const Model model = LoadUrdf(MeshUrdf(dir, dae));
  CollisionOptions options;
  options.min_joint_separation = 0;  // the ball hangs from the base, one joint from the arm
  const CollisionModel cmodel(model, options);
  EXPECT_TRUE(cmodel.skipped_shapes().empty()) << cmodel.skipped_shapes().front();
  const int pair = cmodel.FindPair(model.BodyIndex("arm"), model.BodyIndex("ball"));
  ASSERT_GE(pair, 0);
  Data data(model);
  ForwardKinematics(model, data, Eigen::VectorXd::Zero(model.nq()));
  CollisionData cdata(cmodel);
  const std::vector<int> pairs{pair};
  ComputeDistances(cmodel, data, cdata, pairs);
  // The ball's centre is 0.09 m above the box top (z = 0.01), radius 0.01.
  EXPECT_NEAR(cdata.pair_results[pair].distance, 0.08, 1e-5);
}

TEST(Collada, MalformedFilesAreNamedErrors) {
  const fs::path dir = TempDir();
  const std::string truncated = Write(dir / "truncated.dae", BoxDae().substr(0, 700));
  const std::string not_xml = Write(dir / "garbage.dae", "this is not COLLADA\n");
  const std::string empty = Write(dir / "empty.dae", R"(<?xml version="1.0"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1"><asset/>
<library_visual_scenes><visual_scene id="S"/></library_visual_scenes><scene><instance_visual_scene url="#S"/></scene></COLLADA>
)");
  for (const std::string& f : {truncated, not_xml, empty}) {
    try {
      ReadColladaVertices(f);
      ADD_FAILURE() << f << " was read";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("COLLADA file '" + f + "'"), std::string::npos) << e.what();
    }
    std::string out;
    EXPECT_EQ(RunMotif("inspect " + MeshUrdf(dir, f), &out), 2) << out;
    EXPECT_NE(out.find(f), std::string::npos) << out;
  }
  std::string out;
  EXPECT_EQ(RunMotif("inspect " + MeshUrdf(dir, Write(dir / "box.dae", BoxDae())), &out), 0) << out;
  EXPECT_NE(out.find("mesh shape: body 'arm'"), std::string::npos) << out;
  EXPECT_EQ(out.find("skipped shape"), std::string::npos) << out;
}

}  // namespace
}  // namespace motif
