#include "model/collada.h"

#include "model/error.h"
#include "model/input_limits.h"
#include "model/safe_io.h"

#include <assimp/Importer.hpp>
#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/version.h>

#include <cmath>

namespace motif {
namespace {

void Collect(const aiScene& scene, const aiNode& node, const aiMatrix4x4& parent, std::vector<Vec3>& out,
             const std::string& path, int depth) {
  if (depth > 256) throw InputError("COLLADA file '" + path + "': node tree deeper than 256 levels");
  const aiMatrix4x4 X = parent * node.mTransformation;
  for (unsigned k = 0; k < node.mNumMeshes; ++k) {
    if (node.mMeshes[k] >= scene.mNumMeshes) throw InputError("COLLADA file '" + path + "': a node names a missing mesh");
    const aiMesh& mesh = *scene.mMeshes[node.mMeshes[k]];
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D p = X * mesh.mVertices[v];
      const Vec3 x(p.x, p.y, p.z);
      if (!x.allFinite() || x.cwiseAbs().maxCoeff() > limits::kMaxCoordinate)
        throw InputError("COLLADA file '" + path + "': mesh '" + mesh.mName.C_Str() + "' vertex " + std::to_string(v) +
                         ": expected finite coordinates within ±1000 m");
      out.push_back(x);
    }
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c) Collect(scene, *node.mChildren[c], X, out, path, depth + 1);
}

}  // namespace

std::vector<Vec3> ReadColladaVertices(const std::string& path) {
  const std::string bytes = ReadInputFile(path, "COLLADA file");
  Assimp::Importer importer;
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  const aiScene* scene = importer.ReadFileFromMemory(bytes.data(), bytes.size(), aiProcess_Triangulate, "dae");
  if (!scene || !scene->mRootNode || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE))
    throw InputError("COLLADA file '" + path + "': not a readable COLLADA document (assimp: " +
                     std::string(importer.GetErrorString()) + ")");
  std::vector<Vec3> v;
  Collect(*scene, *scene->mRootNode, aiMatrix4x4(), v, path, 0);
  if (v.empty()) throw InputError("COLLADA file '" + path + "': no mesh vertices");
  return v;
}

std::string AssimpVersion() {
  return std::to_string(aiGetVersionMajor()) + "." + std::to_string(aiGetVersionMinor()) + "." +
         std::to_string(aiGetVersionPatch());
}

}  // namespace motif
