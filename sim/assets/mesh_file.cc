#include "sim/assets/mesh_file.h"

#include <assimp/DefaultIOSystem.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <assimp/DefaultLogger.hpp>
#include <assimp/Importer.hpp>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <stdexcept>

#include "core/errors.h"
#include "core/image_codecs.h"
#include "core/io.h"
#include "core/sha256.h"

namespace simip::sim {

std::shared_ptr<const TextureImage> TextureFromImage(const cv::Mat& bgr,
                                                     const std::string& source) {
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

namespace {

constexpr size_t kMaxTriangles = 2'000'000;
// Bumped whenever what ReadMeshFile makes of a file, or the cache layout, changes.
constexpr char kMeshCacheMagic[] = "simip-mesh/2\n";

// Every file a reading looked at besides the mesh file itself (an OBJ's MTL, a glTF's
// buffers, textures), made absolute, in order and once each: a cached reading holds while
// each of them is as it was.
void AddSource(const std::string& path, std::vector<std::string>& sources) {
  std::error_code ec;
  std::string p = std::filesystem::absolute(path, ec).lexically_normal().string();
  if (ec) p = path;
  for (const auto& s : sources) {
    if (s == p) return;
  }
  sources.push_back(p);
}

// Assimp's file access with every path it checks or opens recorded.
class RecordingIOSystem : public Assimp::DefaultIOSystem {
 public:
  RecordingIOSystem(std::string main, std::vector<std::string>& sources)
      : main_(std::move(main)), sources_(sources) {}
  bool Exists(const char* file) const override {
    Record(file);
    return DefaultIOSystem::Exists(file);
  }
  Assimp::IOStream* Open(const char* file, const char* mode) override {
    Record(file);
    return DefaultIOSystem::Open(file, mode);
  }

 private:
  void Record(const char* file) const {
    if (!file) return;
    std::error_code ec;
    if (std::filesystem::equivalent(file, main_, ec)) return;
    AddSource(file, sources_);
  }
  std::string main_;
  std::vector<std::string>& sources_;
};

Eigen::Vector3f Linear(const aiColor4D& c) { return Eigen::Vector3f(c.r, c.g, c.b); }

// The diffuse / base-colour texture of a material: an embedded one ("*N" or by name) or a file
// relative to the mesh file.
std::shared_ptr<const TextureImage> TextureOf(const aiScene& scene, const aiMaterial& mat,
                                              const std::filesystem::path& dir,
                                              const std::string& mesh_path,
                                              std::vector<std::string>& warnings,
                                              std::vector<std::string>& sources) {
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
      img = DecodeImage(bytes, cv::IMREAD_COLOR);
    } else {
      // Raw BGRA texels.
      const cv::Mat bgra(static_cast<int>(embedded->mHeight), static_cast<int>(embedded->mWidth),
                         CV_8UC4, const_cast<aiTexel*>(embedded->pcData));
      img = bgra.clone();
    }
    if (img.empty()) warnings.push_back(mesh_path + ": embedded texture " + ref + " is unreadable");
    return TextureFromImage(img, mesh_path + "#" + ref);
  }
  std::filesystem::path p(ref);
  if (p.is_relative()) p = dir / p;
  AddSource(p.string(), sources);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(p, ec)) {
    warnings.push_back("texture " + p.string() + " is missing; the material's colour is used");
    return nullptr;
  }
  cv::Mat img = ReadImageFile(p.string(), cv::IMREAD_COLOR);
  if (img.empty()) {
    warnings.push_back("texture " + p.string() + " is unreadable; the material's colour is used");
    return nullptr;
  }
  return TextureFromImage(img, p.string());
}

MeshMaterial MaterialOf(const aiScene& scene, const aiMaterial& mat,
                        const std::filesystem::path& dir, const std::string& mesh_path,
                        std::vector<std::string>& warnings, std::vector<std::string>& sources) {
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
  out.texture = TextureOf(scene, mat, dir, mesh_path, warnings, sources);
  return out;
}

// Normals for a group the file gives none: at each triangle corner the area-weighted mean of
// the faces around that vertex within 60° of the triangle (so a rim's edge stays sharp and a
// bottle's side smooth); the corners of a vertex that get the same normal stay one vertex, the
// others become vertices of their own. (Assimp's GenSmoothNormals does the same but takes 0.3 s
// on a 10k-triangle mesh as Debian builds it.)
void SmoothNormals(MeshGroup& g) {
  const size_t nv = g.positions.size(), nt = g.triangles.size();
  std::vector<Eigen::Vector3d> area(nt), unit(nt);
  std::vector<std::vector<uint32_t>> around(nv);
  for (size_t t = 0; t < nt; ++t) {
    const auto& tri = g.triangles[t];
    area[t] = 0.5 * (g.positions[tri[1]] - g.positions[tri[0]])
                        .cross(g.positions[tri[2]] - g.positions[tri[0]]);
    const double len = area[t].norm();
    unit[t] = len > 0 ? Eigen::Vector3d(area[t] / len) : Eigen::Vector3d::UnitZ();
    for (int k = 0; k < 3; ++k) around[tri[k]].push_back(static_cast<uint32_t>(t));
  }
  const double cos_max = 0.5;  // 60°
  // A vertex's corners whose faces look the same way get the same normal (a disc's centre has
  // hundreds of them): computed once per distinct face normal.
  std::vector<std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>>> memo(nv);
  // The output vertices made of each input vertex, by their normal.
  std::vector<std::vector<std::pair<Eigen::Vector3f, int>>> made(nv);
  MeshGroup out;
  out.name = g.name;
  out.material = g.material;
  for (size_t t = 0; t < nt; ++t) {
    Eigen::Vector3i corners;
    for (int k = 0; k < 3; ++k) {
      const int v = g.triangles[t][k];
      Eigen::Vector3d n = Eigen::Vector3d::Zero();
      bool known = false;
      for (const auto& [face, normal] : memo[v]) {
        if (face == unit[t]) {
          n = normal;
          known = true;
          break;
        }
      }
      if (!known) {
        for (uint32_t f : around[v]) {
          if (unit[f].dot(unit[t]) >= cos_max) n += area[f];
        }
        const double len = n.norm();
        n = len > 0 ? Eigen::Vector3d(n / len) : unit[t];
        if (memo[v].size() < 16) memo[v].emplace_back(unit[t], n);
      }
      const Eigen::Vector3f nf = n.cast<float>();
      int index = -1;
      for (const auto& [normal, i] : made[v]) {
        if (normal == nf) {
          index = i;
          break;
        }
      }
      if (index < 0) {
        index = static_cast<int>(out.positions.size());
        made[v].emplace_back(nf, index);
        out.positions.push_back(g.positions[v]);
        out.normals.push_back(nf);
        if (!g.uvs.empty()) out.uvs.push_back(g.uvs[v]);
        if (!g.colors.empty()) out.colors.push_back(g.colors[v]);
      }
      corners[k] = index;
    }
    out.triangles.push_back(corners);
  }
  g = std::move(out);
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
    if (g.triangles.empty()) continue;
    if (!m.HasNormals()) SmoothNormals(g);
    out.groups.push_back(std::move(g));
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

namespace {

// Reads the file with Assimp in this process (LoadMeshFile runs it in a child).
MeshFile ReadMeshFile(const std::string& path, double scale, const std::string& sha256) {
  namespace fs = std::filesystem;
  MeshFile out;
  out.path = path;
  out.sha256 = sha256;  // (LoadMeshFile hashed the file to find its cached reading)

  Assimp::Importer importer;
  importer.SetIOHandler(new RecordingIOSystem(path, out.sources));  // the importer owns it
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  // Identical vertices are joined so that the mesh is one connected surface (open-edge counts
  // and the normals made where the file has none need that: SmoothNormals).
  const unsigned flags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                         aiProcess_SortByPType | aiProcess_ValidateDataStructure;
  const aiScene* scene = importer.ReadFile(path, flags);
  if (!scene || !scene->mRootNode || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE)) {
    std::string why = importer.GetErrorString();
    if (why.empty()) why = "not a mesh Assimp can read";
    throw InputError(path, 0, "mesh", why);
  }
  const fs::path dir = fs::path(path).parent_path();
  for (unsigned i = 0; i < scene->mNumMaterials; ++i) {
    out.materials.push_back(
        MaterialOf(*scene, *scene->mMaterials[i], dir, path, out.warnings, out.sources));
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

// A MeshFile (or the InputError that reading it gave) as bytes through a pipe.
class Writer {
 public:
  void Raw(const void* p, size_t n) {
    if (n > 0) b.append(static_cast<const char*>(p), n);  // an empty vector's data() may be null
  }
  template <class T>
  void Pod(const T& v) {
    Raw(&v, sizeof v);
  }
  void Str(const std::string& s) {
    Pod<uint64_t>(s.size());
    Raw(s.data(), s.size());
  }
  template <class T>
  void Vec(const std::vector<T>& v) {
    Pod<uint64_t>(v.size());
    Raw(v.data(), v.size() * sizeof(T));
  }
  std::string b;
};

class Reader {
 public:
  explicit Reader(const std::string& bytes) : b_(bytes) {}
  void Raw(void* p, size_t n) {
    if (at_ + n > b_.size()) throw std::runtime_error("short");
    if (n == 0) return;
    std::memcpy(p, b_.data() + at_, n);
    at_ += n;
  }
  template <class T>
  T Pod() {
    T v;
    Raw(&v, sizeof v);
    return v;
  }
  std::string Str() {
    const auto n = Pod<uint64_t>();
    if (n > b_.size() - at_) throw std::runtime_error("short");
    std::string s(b_.data() + at_, n);
    at_ += n;
    return s;
  }
  template <class T>
  std::vector<T> Vec() {
    const auto n = Pod<uint64_t>();
    if (n > (b_.size() - at_) / sizeof(T)) throw std::runtime_error("short");
    std::vector<T> v(n);
    Raw(v.data(), n * sizeof(T));
    return v;
  }

  bool AtEnd() const { return at_ == b_.size(); }

 private:
  const std::string& b_;
  size_t at_ = 0;
};

void Encode(const MeshFile& m, Writer& w) {
  w.Str(m.path);
  w.Str(m.sha256);
  w.Pod<uint64_t>(m.warnings.size());
  for (const auto& s : m.warnings) w.Str(s);
  w.Pod<uint64_t>(m.sources.size());
  for (const auto& s : m.sources) w.Str(s);
  w.Pod<uint64_t>(m.materials.size());
  for (const auto& mat : m.materials) {
    w.Pod(mat.color);
    w.Pod<uint8_t>(mat.color_from_file);
    w.Pod<uint8_t>(mat.texture != nullptr);
    if (mat.texture) {
      w.Pod<int32_t>(mat.texture->width);
      w.Pod<int32_t>(mat.texture->height);
      w.Vec(mat.texture->rgb);
      w.Str(mat.texture->source);
    }
  }
  w.Pod<uint64_t>(m.groups.size());
  for (const auto& g : m.groups) {
    w.Str(g.name);
    w.Pod<int32_t>(g.material);
    w.Vec(g.positions);
    w.Vec(g.normals);
    w.Vec(g.uvs);
    w.Vec(g.colors);
    w.Vec(g.triangles);
  }
}

MeshFile Decode(Reader& r) {
  MeshFile m;
  m.path = r.Str();
  m.sha256 = r.Str();
  for (auto n = r.Pod<uint64_t>(); n > 0; --n) m.warnings.push_back(r.Str());
  for (auto n = r.Pod<uint64_t>(); n > 0; --n) m.sources.push_back(r.Str());
  for (auto n = r.Pod<uint64_t>(); n > 0; --n) {
    MeshMaterial mat;
    mat.color = r.Pod<Eigen::Vector3f>();
    mat.color_from_file = r.Pod<uint8_t>() != 0;
    if (r.Pod<uint8_t>()) {
      auto t = std::make_shared<TextureImage>();
      t->width = r.Pod<int32_t>();
      t->height = r.Pod<int32_t>();
      t->rgb = r.Vec<uint8_t>();
      t->source = r.Str();
      mat.texture = std::move(t);
    }
    m.materials.push_back(std::move(mat));
  }
  for (auto n = r.Pod<uint64_t>(); n > 0; --n) {
    MeshGroup g;
    g.name = r.Str();
    g.material = r.Pod<int32_t>();
    g.positions = r.Vec<Eigen::Vector3d>();
    g.normals = r.Vec<Eigen::Vector3f>();
    g.uvs = r.Vec<Eigen::Vector2f>();
    g.colors = r.Vec<Eigen::Vector3f>();
    g.triangles = r.Vec<Eigen::Vector3i>();
    m.groups.push_back(std::move(g));
  }
  return m;
}

}  // namespace

namespace {

// Assimp (as Debian builds it) stops the process on its internal checks (ai_assert) when a
// file is malformed in some ways, and image decoders may fail as badly: the file is read in a
// child process, so bad bytes are an error, never a crash of simip.
MeshFile ReadInChild(const std::string& path, double scale, const std::string& sha256) {
  int fds[2];
  if (pipe(fds) != 0) return ReadMeshFile(path, scale, sha256);
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    return ReadMeshFile(path, scale, sha256);
  }
  if (pid == 0) {
    close(fds[0]);
    // The default action for a crash in the reader: no handler of the parent's (a fuzzer's
    // crash report) runs in the child.
    for (int sig : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL}) signal(sig, SIG_DFL);
    Writer w;
    try {
      const MeshFile m = ReadMeshFile(path, scale, sha256);
      w.Pod<uint8_t>(0);
      Encode(m, w);
    } catch (const InputError& e) {
      w.b.clear();
      w.Pod<uint8_t>(1);
      w.Pod<uint64_t>(e.problems().size());
      for (const auto& p : e.problems()) {
        w.Str(p.file);
        w.Pod<int32_t>(p.line);
        w.Str(p.field);
        w.Str(p.what);
      }
    } catch (const std::exception& e) {
      w.b.clear();
      w.Pod<uint8_t>(2);
      w.Str(e.what());
    }
    size_t done = 0;
    while (done < w.b.size()) {
      const ssize_t n = write(fds[1], w.b.data() + done, w.b.size() - done);
      if (n <= 0) break;
      done += static_cast<size_t>(n);
    }
    _exit(0);
  }
  close(fds[1]);
  // A reader that hangs on a malformed file is stopped: $SIMIP_MESH_READ_TIMEOUT_S seconds
  // without a byte (default 120; an error path only, never a result).
  int timeout_s = 120;
  if (const char* t = std::getenv("SIMIP_MESH_READ_TIMEOUT_S"); t && std::atoi(t) > 0) {
    timeout_s = std::atoi(t);
  }
  std::string bytes;
  char buf[1 << 16];
  bool hung = false;
  for (;;) {
    pollfd pfd{fds[0], POLLIN, 0};
    const int ready = poll(&pfd, 1, timeout_s * 1000);
    if (ready == 0) {
      hung = true;
      kill(pid, SIGKILL);
      break;
    }
    if (ready < 0 && errno == EINTR) continue;
    const ssize_t n = read(fds[0], buf, sizeof buf);
    if (n > 0) {
      bytes.append(buf, static_cast<size_t>(n));
    } else if (n == 0 || errno != EINTR) {
      break;
    }
  }
  close(fds[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (hung) {
    throw InputError(
        path, 0, "mesh",
        "the mesh reader found no end in " + std::to_string(timeout_s) + " s (a malformed file)");
  }
  const bool clean = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  try {
    if (!clean || bytes.empty()) throw std::runtime_error("stopped");
    Reader r(bytes);
    const auto kind = r.Pod<uint8_t>();
    if (kind == 0) return Decode(r);
    if (kind == 1) {
      std::vector<InputProblem> problems;
      for (auto n = r.Pod<uint64_t>(); n > 0; --n) {
        InputProblem p;
        p.file = r.Str();
        p.line = r.Pod<int32_t>();
        p.field = r.Str();
        p.what = r.Str();
        problems.push_back(std::move(p));
      }
      throw InputError(std::move(problems));
    }
    throw InputError(path, 0, "mesh", "cannot be read: " + r.Str());
  } catch (const InputError&) {
    throw;
  } catch (const std::exception&) {
    throw InputError(path, 0, "mesh",
                     "malformed: the mesh reader stopped on an internal check (Assimp's "
                     "ai_assert) or crashed on it");
  }
}

// What a cached reading's source is now: its SHA-256, "missing" or "other" (not a file).
std::string SourceState(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(path, ec)) {
    try {
      return Sha256File(path);
    } catch (...) {
      return "unreadable";
    }
  }
  return std::filesystem::exists(path, ec) ? "other" : "missing";
}

// The cache entry of a reading of `path` at `scale` whose bytes hash to `sha256`.
std::string MeshCachePath(const std::string& path, double scale, const std::string& sha256) {
  std::error_code ec;
  std::string key = std::filesystem::absolute(path, ec).lexically_normal().string();
  key += '|';
  key += kMeshCacheMagic;
  key += '|';
  key += sha256;
  char buf[32];
  std::snprintf(buf, sizeof buf, "|%a", scale);
  key += buf;
  return CacheDir("mesh") + "/" + Sha256Hex(key) + ".mesh";
}

// A cache entry: the magic, the encoded MeshFile, then the state of each of its sources when it
// was read. It holds when the file's hash and every source's state are unchanged; anything
// unexpected means "not cached".
std::optional<MeshFile> ReadMeshCache(const std::string& cache, const std::string& sha256) {
  std::string bytes;
  try {
    bytes = ReadFile(cache);
  } catch (...) {
    return std::nullopt;
  }
  const std::string_view magic = kMeshCacheMagic;
  if (bytes.compare(0, magic.size(), magic) != 0) return std::nullopt;
  bytes.erase(0, magic.size());
  try {
    Reader r(bytes);
    MeshFile m = Decode(r);
    if (m.sha256 != sha256 || r.Pod<uint64_t>() != m.sources.size()) return std::nullopt;
    for (const auto& source : m.sources) {
      if (r.Str() != SourceState(source)) return std::nullopt;
    }
    if (!r.AtEnd()) return std::nullopt;
    return m;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

void WriteMeshCache(const std::string& cache, const MeshFile& m) {
  Writer w;
  w.Raw(kMeshCacheMagic, std::strlen(kMeshCacheMagic));
  Encode(m, w);
  w.Pod<uint64_t>(m.sources.size());
  for (const auto& source : m.sources) w.Str(SourceState(source));
  try {
    WriteFileAtomic(cache, w.b);
  } catch (...) {
    // A cache that cannot be written costs time, not results.
  }
}

}  // namespace

// A reading is cached by the file's path, bytes and scale, and checked against every file it
// looked at: a cached load skips Assimp and the child process.
MeshFile LoadMeshFile(const std::string& path, double scale) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InputError(path, 0, "mesh", "no such mesh file");
  }
  std::string sha256;
  try {
    sha256 = Sha256File(path);
  } catch (const InputError&) {
    throw InputError(path, 0, "mesh", "cannot be read");
  }
  const std::string cache = MeshCachePath(path, scale, sha256);
  if (auto m = ReadMeshCache(cache, sha256)) {
    // The key is the absolute path; the reading names the file as this caller does (a cached
    // reading made through a relative path from another folder named it by that path).
    m->path = path;
    return std::move(*m);
  }
  MeshFile m = ReadInChild(path, scale, sha256);
  WriteMeshCache(cache, m);
  return m;
}

}  // namespace simip::sim
