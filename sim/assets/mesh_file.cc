#include "sim/assets/mesh_file.h"

#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/DefaultLogger.hpp>
#include <assimp/Importer.hpp>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/errors.h"
#include "core/sha256.h"

namespace simip::sim {
namespace {

constexpr size_t kMaxTriangles = 2'000'000;

Eigen::Vector3f Linear(const aiColor4D& c) { return Eigen::Vector3f(c.r, c.g, c.b); }

std::shared_ptr<const TextureImage> ImageOf(const cv::Mat& bgr, const std::string& source) {
  if (bgr.empty()) return nullptr;
  cv::Mat rgb;
  if (bgr.channels() == 1) {
    cv::cvtColor(bgr, rgb, cv::COLOR_GRAY2RGB);
  } else if (bgr.channels() == 4) {
    cv::cvtColor(bgr, rgb, cv::COLOR_BGRA2RGB);
  } else {
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  }
  if (rgb.depth() != CV_8U) rgb.convertTo(rgb, CV_8U, 1.0 / 257.0);
  auto t = std::make_shared<TextureImage>();
  t->width = rgb.cols;
  t->height = rgb.rows;
  t->rgb.assign(rgb.data, rgb.data + rgb.total() * 3);
  t->source = source;
  return t;
}

// The diffuse / base-colour texture of a material: an embedded one ("*N" or by name) or a file
// relative to the mesh file.
std::shared_ptr<const TextureImage> TextureOf(const aiScene& scene, const aiMaterial& mat,
                                              const std::filesystem::path& dir,
                                              const std::string& mesh_path,
                                              std::vector<std::string>& warnings) {
  aiString name;
  bool found = false;
  for (aiTextureType type : {aiTextureType_BASE_COLOR, aiTextureType_DIFFUSE}) {
    if (mat.GetTextureCount(type) > 0 && mat.GetTexture(type, 0, &name) == AI_SUCCESS) {
      found = true;
      break;
    }
  }
  if (!found || name.length == 0) return nullptr;
  const std::string ref = name.C_Str();
  if (const aiTexture* embedded = scene.GetEmbeddedTexture(name.C_Str())) {
    cv::Mat img;
    if (embedded->mHeight == 0) {
      const cv::Mat bytes(1, static_cast<int>(embedded->mWidth), CV_8U,
                          const_cast<aiTexel*>(embedded->pcData));
      img = cv::imdecode(bytes, cv::IMREAD_COLOR);
    } else {
      // Raw BGRA texels.
      const cv::Mat bgra(static_cast<int>(embedded->mHeight), static_cast<int>(embedded->mWidth),
                         CV_8UC4, const_cast<aiTexel*>(embedded->pcData));
      img = bgra.clone();
    }
    if (img.empty()) warnings.push_back(mesh_path + ": embedded texture " + ref + " is unreadable");
    return ImageOf(img, mesh_path + "#" + ref);
  }
  std::filesystem::path p(ref);
  if (p.is_relative()) p = dir / p;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(p, ec)) {
    warnings.push_back("texture " + p.string() + " is missing; the material's colour is used");
    return nullptr;
  }
  cv::Mat img = cv::imread(p.string(), cv::IMREAD_COLOR);
  if (img.empty()) {
    warnings.push_back("texture " + p.string() + " is unreadable; the material's colour is used");
    return nullptr;
  }
  return ImageOf(img, p.string());
}

MeshMaterial MaterialOf(const aiScene& scene, const aiMaterial& mat,
                        const std::filesystem::path& dir, const std::string& mesh_path,
                        std::vector<std::string>& warnings) {
  MeshMaterial out;
  // Assimp gives files without materials (STL, most PLY) one named "DefaultMaterial".
  const bool is_default = mat.GetName() == aiString(AI_DEFAULT_MATERIAL_NAME);
  aiColor4D c;
  if (!is_default && aiGetMaterialColor(&mat, AI_MATKEY_BASE_COLOR, &c) == AI_SUCCESS) {
    out.color = Linear(c);
    out.color_from_file = true;
  } else if (!is_default && aiGetMaterialColor(&mat, AI_MATKEY_COLOR_DIFFUSE, &c) == AI_SUCCESS) {
    out.color = Linear(c);
    out.color_from_file = true;
  }
  out.color = out.color.cwiseMax(0.0f).cwiseMin(1.0f);
  out.texture = TextureOf(scene, mat, dir, mesh_path, warnings);
  return out;
}

void AddNode(const aiScene& scene, const aiNode& node, const aiMatrix4x4& parent, double scale,
             MeshFile& out) {
  const aiMatrix4x4 X = parent * node.mTransformation;
  aiMatrix3x3 N(X);  // normals: inverse transpose of the linear part
  N.Inverse().Transpose();
  for (unsigned k = 0; k < node.mNumMeshes; ++k) {
    const aiMesh& m = *scene.mMeshes[node.mMeshes[k]];
    if (!(m.mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    MeshGroup g;
    g.name = m.mName.length ? m.mName.C_Str() : node.mName.C_Str();
    g.material = static_cast<int>(m.mMaterialIndex);
    const bool uv = m.HasTextureCoords(0), col = m.HasVertexColors(0);
    for (unsigned i = 0; i < m.mNumVertices; ++i) {
      const aiVector3D p = X * m.mVertices[i];
      g.positions.emplace_back(scale * p.x, scale * p.y, scale * p.z);
      aiVector3D n = m.HasNormals() ? N * m.mNormals[i] : aiVector3D(0, 0, 1);
      const float len = n.Length();
      if (len > 0 && std::isfinite(len)) n /= len;
      g.normals.emplace_back(n.x, n.y, n.z);
      if (uv) g.uvs.emplace_back(m.mTextureCoords[0][i].x, m.mTextureCoords[0][i].y);
      if (col) {
        const aiColor4D& c = m.mColors[0][i];
        g.colors.emplace_back(std::clamp(c.r, 0.0f, 1.0f), std::clamp(c.g, 0.0f, 1.0f),
                              std::clamp(c.b, 0.0f, 1.0f));
      }
    }
    for (unsigned f = 0; f < m.mNumFaces; ++f) {
      const aiFace& face = m.mFaces[f];
      if (face.mNumIndices != 3) continue;
      g.triangles.emplace_back(face.mIndices[0], face.mIndices[1], face.mIndices[2]);
    }
    if (!g.triangles.empty()) out.groups.push_back(std::move(g));
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c)
    AddNode(scene, *node.mChildren[c], X, scale, out);
}

}  // namespace

size_t MeshFile::triangles() const {
  size_t n = 0;
  for (const auto& g : groups) n += g.triangles.size();
  return n;
}

size_t MeshFile::vertices() const {
  size_t n = 0;
  for (const auto& g : groups) n += g.positions.size();
  return n;
}

MeshFile LoadMeshFile(const std::string& path, double scale) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(path, 0, "mesh", "no such mesh file");
  MeshFile out;
  out.path = path;
  out.sha256 = Sha256File(path);

  Assimp::Importer importer;
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  importer.SetPropertyFloat(AI_CONFIG_PP_GSN_MAX_SMOOTHING_ANGLE, 60.0f);
  // Identical vertices are joined so that the mesh is one connected surface (convex
  // decomposition and open-edge counts need that); normals are made only where the file has
  // none.
  const unsigned flags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                         aiProcess_GenSmoothNormals | aiProcess_SortByPType |
                         aiProcess_ValidateDataStructure;
  const aiScene* scene = importer.ReadFile(path, flags);
  if (!scene || !scene->mRootNode || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE)) {
    std::string why = importer.GetErrorString();
    if (why.empty()) why = "not a mesh Assimp can read";
    throw InputError(path, 0, "mesh", why);
  }
  const fs::path dir = fs::path(path).parent_path();
  for (unsigned i = 0; i < scene->mNumMaterials; ++i) {
    out.materials.push_back(MaterialOf(*scene, *scene->mMaterials[i], dir, path, out.warnings));
  }
  if (out.materials.empty()) out.materials.emplace_back();
  AddNode(*scene, *scene->mRootNode, aiMatrix4x4(), scale, out);

  if (out.triangles() == 0) throw InputError(path, 0, "mesh", "has no triangles");
  if (out.triangles() > kMaxTriangles) {
    throw InputError(path, 0, "mesh",
                     std::to_string(out.triangles()) + " triangles; at most 2000000 are read");
  }
  for (auto& g : out.groups) {
    for (const auto& p : g.positions) {
      if (!p.allFinite()) throw InputError(path, 0, "mesh", "a vertex is not a finite number");
    }
    for (const auto& t : g.triangles) {
      if (t.minCoeff() < 0 || t.maxCoeff() >= static_cast<int>(g.positions.size())) {
        throw InputError(path, 0, "mesh", "a face refers to a vertex that does not exist");
      }
    }
    if (g.material < 0 || g.material >= static_cast<int>(out.materials.size())) g.material = 0;
  }
  return out;
}

}  // namespace simip::sim
