#include "sim/assets/convex.h"

#include <HACD/hacdHACD.h>
#include <LinearMath/btConvexHullComputer.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <tuple>

#include "core/io.h"
#include "sim/assets/solid.h"

namespace simip::sim {
namespace {

// HACD's settings. The concavity is in the units HACD normalises the mesh to (its bounding box
// diagonal scaled to 1000 … see hacdHACD.cpp); 30 keeps a 4 mm cup wall apart from the cup's
// inside on a 100 mm mug, and a handle separate from the body.
constexpr double kConcavity = 30.0;
constexpr size_t kMinClusters = 1;
constexpr size_t kMaxVerticesPerPart = 64;
constexpr double kConnectDist = 30.0;
// The solid decomposition's grid: voxels along the longest side.
constexpr int kSolidCells = 80;
// Bumped whenever a decomposition or the cache layout changes.
constexpr char kCacheVersion[] = "convex-2";

struct Welded {
  std::vector<HACD::Vec3<HACD::Real>> points;
  std::vector<HACD::Vec3<long>> triangles;
};

// One surface from all groups: equal positions become one vertex.
Welded Weld(const MeshFile& mesh) {
  Welded w;
  std::map<std::tuple<double, double, double>, long> index;
  for (const auto& g : mesh.groups) {
    std::vector<long> map(g.positions.size());
    for (size_t i = 0; i < g.positions.size(); ++i) {
      const auto& p = g.positions[i];
      auto [it, fresh] =
          index.emplace(std::make_tuple(p.x(), p.y(), p.z()), static_cast<long>(w.points.size()));
      if (fresh) w.points.emplace_back(p.x(), p.y(), p.z());
      map[i] = it->second;
    }
    for (const auto& t : g.triangles) {
      const long a = map[t[0]], b = map[t[1]], c = map[t[2]];
      if (a == b || b == c || a == c) continue;
      w.triangles.emplace_back(a, b, c);
    }
  }
  return w;
}

std::string CachePath(const MeshFile& mesh, double scale, const Eigen::Matrix3d& R_up,
                      const char* method) {
  std::string key = mesh.sha256 + "|" + method + "|" + kCacheVersion;
  char s[64];
  std::snprintf(s, sizeof s, "|%.17g", scale);
  key += s;
  for (int i = 0; i < 9; ++i) {
    std::snprintf(s, sizeof s, "|%.17g", R_up(i / 3, i % 3));
    key += s;
  }
  return ConvexCacheDir() + "/" + Sha256Hex(key) + ".parts";
}

std::vector<ConvexPart> Hacd(const MeshFile& mesh) {
  std::vector<ConvexPart> parts;
  Welded w = Weld(mesh);
  HACD::HACD hacd;
  hacd.SetPoints(w.points.data());
  hacd.SetNPoints(w.points.size());
  hacd.SetTriangles(w.triangles.data());
  hacd.SetNTriangles(w.triangles.size());
  hacd.SetCompacityWeight(0.1);
  hacd.SetVolumeWeight(0.0);
  hacd.SetNClusters(kMinClusters);
  hacd.SetNVerticesPerCH(kMaxVerticesPerPart);
  hacd.SetConcavity(kConcavity);
  hacd.SetConnectDist(kConnectDist);
  hacd.SetAddExtraDistPoints(true);
  hacd.SetAddNeighboursDistPoints(false);
  hacd.SetAddFacesPoints(true);
  hacd.Compute();
  for (size_t c = 0; c < hacd.GetNClusters(); ++c) {
    const size_t np = hacd.GetNPointsCH(c), nt = hacd.GetNTrianglesCH(c);
    std::vector<HACD::Vec3<HACD::Real>> pts(np);
    std::vector<HACD::Vec3<long>> tris(nt);
    if (np < 4 || !hacd.GetCH(c, pts.data(), tris.data())) continue;
    std::vector<Eigen::Vector3d> p;
    for (const auto& v : pts) p.emplace_back(v.X(), v.Y(), v.Z());
    parts.push_back(HullOf(p));
  }
  return parts;
}

std::vector<ConvexPart> SolidBoxes(const MeshFile& mesh, const Eigen::Matrix3d& R_up) {
  std::vector<Eigen::Vector3d> pos;
  std::vector<Eigen::Vector3i> tris;
  for (const auto& g : mesh.groups) {
    const int base = static_cast<int>(pos.size());
    for (const auto& p : g.positions) pos.push_back(R_up * p);
    for (const auto& t : g.triangles) tris.push_back(t + Eigen::Vector3i::Constant(base));
  }
  const SolidGrid grid = Voxelize(pos, tris, kSolidCells, /*fit_bounds=*/true);
  std::vector<ConvexPart> parts;
  if (!grid.closed()) return parts;
  for (const auto& box : MergeIntoBoxes(grid)) {
    ConvexPart part;
    for (int i = 0; i < 8; ++i) {
      part.points.push_back(R_up.transpose() *
                            box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(i)));
    }
    parts.push_back(std::move(part));
  }
  return parts;
}

// Cache file: "simip-convex/1\n", part count, then per part its point count and the points as
// raw doubles. Anything unexpected means "not cached".
bool ReadCache(const std::string& path, std::vector<ConvexPart>& parts) {
  std::string bytes;
  try {
    bytes = ReadFile(path);
  } catch (...) {
    return false;
  }
  const std::string magic = "simip-convex/1\n";
  if (bytes.compare(0, magic.size(), magic) != 0) return false;
  size_t at = magic.size();
  auto take = [&](void* out, size_t n) {
    if (at + n > bytes.size()) return false;
    std::memcpy(out, bytes.data() + at, n);
    at += n;
    return true;
  };
  uint64_t count = 0;
  if (!take(&count, sizeof count) || count == 0 || count > 4096) return false;
  std::vector<ConvexPart> out(count);
  for (auto& part : out) {
    uint64_t n = 0;
    if (!take(&n, sizeof n) || n < 4 || n > 100000) return false;
    part.points.resize(n);
    for (auto& p : part.points) {
      if (!take(p.data(), 3 * sizeof(double))) return false;
    }
  }
  if (at != bytes.size()) return false;
  parts = std::move(out);
  return true;
}

void WriteCache(const std::string& path, const std::vector<ConvexPart>& parts) {
  std::string bytes = "simip-convex/1\n";
  auto put = [&](const void* p, size_t n) { bytes.append(static_cast<const char*>(p), n); };
  const uint64_t count = parts.size();
  put(&count, sizeof count);
  for (const auto& part : parts) {
    const uint64_t n = part.points.size();
    put(&n, sizeof n);
    for (const auto& p : part.points) put(p.data(), 3 * sizeof(double));
  }
  try {
    MakeDirs(std::filesystem::path(path).parent_path().string());
    WriteFileAtomic(path, bytes);
  } catch (...) {
    // A cache that cannot be written costs time, not results.
  }
}

}  // namespace

ConvexPart HullOf(const std::vector<Eigen::Vector3d>& points) {
  ConvexPart part;
  if (points.size() < 4) {
    part.points = points;
    return part;
  }
  btConvexHullComputer hull;
  hull.compute(points[0].data(), static_cast<int>(sizeof(Eigen::Vector3d)),
               static_cast<int>(points.size()), 0.0, 0.0);
  for (int i = 0; i < hull.vertices.size(); ++i) {
    const btVector3& v = hull.vertices[i];
    part.points.emplace_back(v.x(), v.y(), v.z());
  }
  if (part.points.size() < 4) part.points = points;  // flat: keep what there is
  return part;
}

std::vector<ConvexPart> SingleHull(const MeshFile& mesh) {
  std::vector<Eigen::Vector3d> all;
  for (const auto& g : mesh.groups) all.insert(all.end(), g.positions.begin(), g.positions.end());
  return {HullOf(all)};
}

std::vector<ConvexPart> PartsPerGroup(const MeshFile& mesh) {
  std::vector<ConvexPart> parts;
  for (const auto& g : mesh.groups) parts.push_back(HullOf(g.positions));
  return parts;
}

std::vector<ConvexPart> Decompose(const MeshFile& mesh, double scale, const Eigen::Matrix3d& R_up,
                                  DecomposeMethod method) {
  const bool solid = method == DecomposeMethod::kSolid;
  const std::string cache = CachePath(mesh, scale, R_up, solid ? "solid" : "hacd");
  std::vector<ConvexPart> parts;
  if (ReadCache(cache, parts)) return parts;
  parts = solid ? SolidBoxes(mesh, R_up) : Hacd(mesh);
  if (!parts.empty()) WriteCache(cache, parts);
  return parts;
}

std::string ConvexCacheDir() { return CacheDir("convex"); }

}  // namespace simip::sim
