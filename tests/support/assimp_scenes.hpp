// Scenes for assimp's exporters: the mesh-import tests and the mesh fuzzing seeds
// write every format trj reads from meshes they build (both link trj::assimp).
#pragma once

#include <assimp/Exporter.hpp>
#include <assimp/scene.h>

#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "trj/geometry/mesh.hpp"

namespace trj::test {

/// An assimp mesh of `m` (positions and triangles only).
inline aiMesh* toAiMesh(const Mesh& m, const std::string& name) {
  auto* a = new aiMesh;
  a->mName = name;
  a->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  a->mNumVertices = unsigned(m.numVertices());
  a->mVertices = new aiVector3D[a->mNumVertices];
  for (int v = 0; v < m.numVertices(); ++v) a->mVertices[v] = aiVector3D(float(m.V(v, 0)), float(m.V(v, 1)), float(m.V(v, 2)));
  a->mNumFaces = unsigned(m.numFaces());
  a->mFaces = new aiFace[a->mNumFaces];
  for (int f = 0; f < m.numFaces(); ++f) {
    a->mFaces[f].mNumIndices = 3;
    a->mFaces[f].mIndices = new unsigned[3]{unsigned(m.F(f, 0)), unsigned(m.F(f, 1)), unsigned(m.F(f, 2))};
  }
  return a;
}

/// A scene with one node per mesh under the root, node k translated by offsets[k].
inline std::unique_ptr<aiScene> sceneOf(const std::vector<std::pair<std::string, Mesh>>& meshes,
                                 const std::vector<aiVector3D>& offsets = {}) {
  auto s = std::make_unique<aiScene>();
  s->mRootNode = new aiNode("root");
  s->mNumMaterials = 1;
  s->mMaterials = new aiMaterial*[1]{new aiMaterial};
  s->mNumMeshes = unsigned(meshes.size());
  s->mMeshes = new aiMesh*[meshes.size()];
  s->mRootNode->mNumChildren = unsigned(meshes.size());
  s->mRootNode->mChildren = new aiNode*[meshes.size()];
  for (size_t k = 0; k < meshes.size(); ++k) {
    s->mMeshes[k] = toAiMesh(meshes[k].second, meshes[k].first);
    auto* node = new aiNode(meshes[k].first + "_node");
    node->mParent = s->mRootNode;
    node->mNumMeshes = 1;
    node->mMeshes = new unsigned[1]{unsigned(k)};
    if (k < offsets.size()) aiMatrix4x4::Translation(offsets[k], node->mTransformation);
    s->mRootNode->mChildren[k] = node;
  }
  return s;
}

/// Writes `s` with assimp's exporter `formatId` ("ply", "fbxa", "glb2", ...); "" on
/// success, else the exporter's message.
inline std::string exportScene(const aiScene& s, const std::string& formatId, const std::filesystem::path& path) {
  Assimp::Exporter ex;
  if (ex.Export(&s, formatId, path.string()) == AI_SUCCESS) return "";
  return formatId + ": " + ex.GetErrorString();
}

}  // namespace trj::test
