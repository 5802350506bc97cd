#include "sim/assets/mesh_model.h"

#include <cmath>
#include <map>
#include <numbers>
#include <tuple>

#include "core/errors.h"
#include "core/io.h"
#include "sim/assets/solid.h"

namespace simip::sim {
namespace {

constexpr int kAnalysisCells = 96;
constexpr double kMinCavityDepthM = 0.015;
constexpr double kMinCavityRadiusM = 0.010;
constexpr double kMinSupportRadiusM = 0.040;
constexpr double kLevelToleranceM = 0.001;

// Open edges of the surface with equal positions joined: an edge used by other than two
// triangles.
// Also whether every edge used twice is used once each way (a consistent winding).
size_t OpenEdges(const MeshFile& mesh, bool* consistent) {
  std::map<std::tuple<double, double, double>, int> index;
  std::map<std::pair<int, int>, int> uses, forward;
  for (const auto& g : mesh.groups) {
    std::vector<int> id(g.positions.size());
    for (size_t i = 0; i < g.positions.size(); ++i) {
      const auto& p = g.positions[i];
      id[i] = index.emplace(std::make_tuple(p.x(), p.y(), p.z()), static_cast<int>(index.size()))
                  .first->second;
    }
    for (const auto& t : g.triangles) {
      for (int k = 0; k < 3; ++k) {
        int a = id[t[k]], b = id[t[(k + 1) % 3]];
        if (a == b) continue;
        const bool fwd = a < b;
        if (a > b) std::swap(a, b);
        ++uses[{a, b}];
        forward[{a, b}] += fwd;
      }
    }
  }
  size_t open = 0;
  *consistent = true;
  for (const auto& [edge, n] : uses) {
    open += n != 2;
    if (n == 2 && forward[edge] != 1) *consistent = false;
  }
  return open;
}

// Volume, centre of mass and inertia of the closed surface by signed tetrahedra from O's
// origin (either orientation: the signs cancel).
void MassProperties(const MeshFile& mesh, MeshModel& m) {
  double V = 0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const auto& g : mesh.groups) {
    for (const auto& t : g.triangles) {
      const Eigen::Vector3d &a = g.positions[t[0]], &b = g.positions[t[1]], &c = g.positions[t[2]];
      const double v = a.dot(b.cross(c)) / 6.0;
      V += v;
      first += v * (a + b + c) / 4.0;
      const Eigen::Vector3d s = a + b + c;
      C += v / 20.0 *
           (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
    }
  }
  m.volume_m3 = std::abs(V);
  m.signed_volume_m3 = V;
  if (std::abs(V) < 1e-15) return;
  m.com = first / V;
  const Eigen::Matrix3d Cc = C / V - m.com * m.com.transpose();
  m.inertia_per_kg = Cc.trace() * Eigen::Matrix3d::Identity() - Cc;
}

// Bounds-box inertia (per kg) when the surface is not closed.
void BoxMassProperties(MeshModel& m) {
  const Eigen::Vector3d s = m.bounds.sizes();
  m.com = m.bounds.center();
  m.volume_m3 = s.prod();
  m.inertia_per_kg = Eigen::Vector3d(s.y() * s.y() + s.z() * s.z(), s.x() * s.x() + s.z() * s.z(),
                                     s.x() * s.x() + s.y() * s.y())
                         .asDiagonal();
  m.inertia_per_kg /= 12.0;
}

void LabelSurfaces(const SolidGrid& grid, const CavityShape& cavity, MeshModel& m) {
  const double margin = 2.0 * grid.cell;
  for (const auto& g : m.visual.groups) {
    for (const auto& t : g.triangles) {
      const Eigen::Vector3d a = m.R_up * g.positions[t[0]], b = m.R_up * g.positions[t[1]],
                            c = m.R_up * g.positions[t[2]];
      Eigen::Vector3d n = (b - a).cross(c - a);
      const double len = n.norm();
      n = len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::UnitZ();
      // Which way the surface looks: the stored normals (the file's outside).
      Eigen::Vector3f nf = g.normals[t[0]] + g.normals[t[1]] + g.normals[t[2]];
      const Eigen::Vector3d nv = m.R_up * nf.cast<double>();
      if (nv.dot(n) < 0) n = -n;
      const Eigen::Vector3d p = (a + b + c) / 3.0;
      uint8_t kind = n.z() > 0.7 ? 1 : 0;
      if (m.container) {
        const Eigen::Vector2d d = m.cavity_centre - p.head<2>();
        int ix = static_cast<int>(std::floor((p.x() - grid.origin.x()) / grid.cell));
        int iy = static_cast<int>(std::floor((p.y() - grid.origin.y()) / grid.cell));
        bool near_pool = false;
        const int reach = static_cast<int>(std::ceil(margin / grid.cell));
        for (int y = iy - reach; y <= iy + reach && !near_pool; ++y) {
          for (int x = ix - reach; x <= ix + reach && !near_pool; ++x) {
            if (x >= 0 && y >= 0 && x < grid.nx && y < grid.ny &&
                cavity.mask[static_cast<size_t>(y) * grid.nx + x])
              near_pool = true;
          }
        }
        const bool faces_in = n.z() > 0.5 || n.head<2>().dot(d) > 0;
        if (near_pool && faces_in && p.z() < m.cavity_rim - 0.5 * grid.cell) kind = 2;
      }
      m.surface.push_back(kind);
    }
  }
}

// Moves a file's positions and normals by the origin; the content hash follows, so cached
// parts of the moved mesh are its own.
void ApplyOrigin(const Eigen::Isometry3d& origin, MeshFile& f) {
  if (origin.isApprox(Eigen::Isometry3d::Identity(), 0.0)) return;
  const Eigen::Matrix3f R = origin.linear().cast<float>();
  for (auto& g : f.groups) {
    for (auto& p : g.positions) p = origin * p;
    for (auto& n : g.normals) n = R * n;
  }
  std::string key = f.sha256;
  for (int i = 0; i < 16; ++i) {
    key += '|';  // (not `"|" + …`: a GCC 12 -Wrestrict false positive)
    key += std::to_string(origin.matrix()(i / 4, i % 4));
  }
  f.sha256 = Sha256Hex(key);
}

}  // namespace

std::shared_ptr<const MeshModel> LoadMeshModel(const MeshSpec& spec) {
  auto m = std::make_shared<MeshModel>();
  m->visual = LoadMeshFile(spec.visual, spec.scale);
  ApplyOrigin(spec.origin, m->visual);
  m->scale = spec.scale;
  if (spec.up_y) {
    m->R_up = Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  }
  for (const auto& g : m->visual.groups) {
    for (const auto& p : g.positions) m->bounds.extend(p);
  }
  bool consistent = false;
  m->open_edges = OpenEdges(m->visual, &consistent);
  m->closed = m->open_edges == 0;
  m->consistently_wound = m->closed && consistent;

  if (spec.collision == "hull") {
    m->collision = "hull";
    m->parts = SingleHull(m->visual);
  } else if (spec.collision == "decompose" || spec.collision == "hacd") {
    m->collision = spec.collision;
    const bool solid = spec.collision == "decompose";
    m->parts = Decompose(m->visual, spec.scale, m->R_up,
                         solid ? DecomposeMethod::kSolid : DecomposeMethod::kHacd);
    if (m->parts.empty()) {
      throw InputError(spec.visual, 0, "collision",
                       "\"" + spec.collision + "\" needs a closed surface, and this one has " +
                           std::to_string(m->open_edges) +
                           " open edges; use \"hull\" or a file of convex parts");
    }
  } else {
    m->collision = "file";
    try {
      MeshFile parts = LoadMeshFile(spec.collision, spec.scale);
      ApplyOrigin(spec.origin, parts);
      m->parts = PartsPerGroup(parts);
    } catch (const InputError& e) {
      std::vector<InputProblem> problems = e.problems();
      for (auto& p : problems) p.field = "collision";
      throw InputError(std::move(problems));
    }
  }
  for (const auto& part : m->parts) {
    m->hull_points.insert(m->hull_points.end(), part.points.begin(), part.points.end());
  }
  if (m->closed) {
    MassProperties(m->visual, *m);
  } else {
    BoxMassProperties(*m);
  }

  std::vector<Eigen::Vector3d> pos_U;
  std::vector<Eigen::Vector3i> tris;
  for (const auto& g : m->visual.groups) {
    const int base = static_cast<int>(pos_U.size());
    for (const auto& p : g.positions) pos_U.push_back(m->R_up * p);
    for (const auto& t : g.triangles) tris.push_back(t + Eigen::Vector3i::Constant(base));
  }
  const SolidGrid grid = Voxelize(pos_U, tris, kAnalysisCells);
  const CavityShape cavity = FindCavity(grid, kMinCavityDepthM);
  if (cavity.found && cavity.radius >= kMinCavityRadiusM) {
    m->container = true;
    m->cavity_centre = cavity.centre;
    m->cavity_radius = cavity.radius;
    m->cavity_floor = cavity.floor;
    m->cavity_rim = cavity.rim;
  }
  m->support = !m->container && FlatTopRadius(grid, kLevelToleranceM) >= kMinSupportRadiusM;
  LabelSurfaces(grid, cavity, *m);
  return m;
}

}  // namespace simip::sim
