#include "sim/render/mesh.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <utility>

#include "sim/spec/box_geometry.h"

namespace simip::sim {
namespace {

class Builder {
 public:
  explicit Builder(Mesh& m) : m_(m) {}

  uint32_t Vertex(const Eigen::Vector3d& p, const Eigen::Vector3d& n, const Eigen::Vector3f& c,
                  uint32_t label) {
    MeshVertex v{};
    for (int i = 0; i < 3; ++i) {
      v.p[i] = static_cast<float>(p[i]);
      v.n[i] = static_cast<float>(n[i]);
      v.c[i] = c[i];
    }
    v.label = label;
    m_.vertices.push_back(v);
    return static_cast<uint32_t>(m_.vertices.size() - 1);
  }

  /// A triangle wound counter-clockwise seen from the side its vertex normals point to, so
  /// every closed shape is consistently oriented and back faces can be culled.
  void Tri(uint32_t a, uint32_t b, uint32_t c) {
    const auto P = [&](uint32_t i) {
      const float* p = m_.vertices[i].p;
      return Eigen::Vector3d(p[0], p[1], p[2]);
    };
    const auto N = [&](uint32_t i) {
      const float* n = m_.vertices[i].n;
      return Eigen::Vector3d(n[0], n[1], n[2]);
    };
    const Eigen::Vector3d face = (P(b) - P(a)).cross(P(c) - P(a));
    if (face.dot(N(a) + N(b) + N(c)) < 0) std::swap(b, c);
    m_.indices.insert(m_.indices.end(), {a, b, c});
  }

  void Quad(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
            const Eigen::Vector3d& d, const Eigen::Vector3d& n, const Eigen::Vector3f& col,
            uint32_t label) {
    uint32_t i0 = Vertex(a, n, col, label), i1 = Vertex(b, n, col, label);
    uint32_t i2 = Vertex(c, n, col, label), i3 = Vertex(d, n, col, label);
    Tri(i0, i1, i2);
    Tri(i0, i2, i3);
  }

  /// Axis-aligned cuboid with centre `c` and full size `s`.
  void Box(const Eigen::Vector3d& c, const Eigen::Vector3d& s, const Eigen::Vector3f& col_top,
           uint32_t label_top, const Eigen::Vector3f& col_side, uint32_t label_side) {
    const Eigen::Vector3d h = s / 2;
    auto P = [&](double x, double y, double z) {
      return Eigen::Vector3d(c.x() + x * h.x(), c.y() + y * h.y(), c.z() + z * h.z());
    };
    Quad(P(-1, -1, 1), P(1, -1, 1), P(1, 1, 1), P(-1, 1, 1), {0, 0, 1}, col_top, label_top);
    Quad(P(-1, -1, -1), P(-1, 1, -1), P(1, 1, -1), P(1, -1, -1), {0, 0, -1}, col_side, label_side);
    Quad(P(-1, -1, -1), P(1, -1, -1), P(1, -1, 1), P(-1, -1, 1), {0, -1, 0}, col_side, label_side);
    Quad(P(1, 1, -1), P(-1, 1, -1), P(-1, 1, 1), P(1, 1, 1), {0, 1, 0}, col_side, label_side);
    Quad(P(1, -1, -1), P(1, 1, -1), P(1, 1, 1), P(1, -1, 1), {1, 0, 0}, col_side, label_side);
    Quad(P(-1, 1, -1), P(-1, -1, -1), P(-1, -1, 1), P(-1, 1, 1), {-1, 0, 0}, col_side, label_side);
  }

  /// Disc at height z facing `nz` (+1 up, −1 down), or an annulus when r_in > 0.
  void Disc(double r_out, double r_in, double z, double nz, const Eigen::Vector3f& col,
            uint32_t label) {
    const int n = kRoundSegments;
    const Eigen::Vector3d normal(0, 0, nz);
    if (r_in <= 0) {
      uint32_t centre = Vertex({0, 0, z}, normal, col, label);
      std::vector<uint32_t> ring;
      for (int i = 0; i < n; ++i) {
        const double t = 2 * std::numbers::pi * i / n;
        ring.push_back(Vertex({r_out * std::cos(t), r_out * std::sin(t), z}, normal, col, label));
      }
      for (int i = 0; i < n; ++i) Tri(centre, ring[i], ring[(i + 1) % n]);
      return;
    }
    for (int i = 0; i < n; ++i) {
      const double t0 = 2 * std::numbers::pi * i / n, t1 = 2 * std::numbers::pi * (i + 1) / n;
      Quad({r_in * std::cos(t0), r_in * std::sin(t0), z},
           {r_out * std::cos(t0), r_out * std::sin(t0), z},
           {r_out * std::cos(t1), r_out * std::sin(t1), z},
           {r_in * std::cos(t1), r_in * std::sin(t1), z}, normal, col, label);
    }
  }

  /// Cylinder side between z0 and z1; `inward` flips the normals (inner wall of a tube).
  void Side(double r, double z0, double z1, bool inward, const Eigen::Vector3f& col,
            uint32_t label) {
    const int n = kRoundSegments;
    for (int i = 0; i < n; ++i) {
      const double t0 = 2 * std::numbers::pi * i / n, t1 = 2 * std::numbers::pi * (i + 1) / n;
      const double tm = (t0 + t1) / 2;
      Eigen::Vector3d nrm(std::cos(tm), std::sin(tm), 0);
      if (inward) nrm = -nrm;
      Quad({r * std::cos(t0), r * std::sin(t0), z0}, {r * std::cos(t1), r * std::sin(t1), z0},
           {r * std::cos(t1), r * std::sin(t1), z1}, {r * std::cos(t0), r * std::sin(t0), z1}, nrm,
           col, label);
    }
  }

  void Sphere(double r, const Eigen::Vector3d& c, const Eigen::Vector3f& col, uint32_t top,
              uint32_t side) {
    const int n_lon = 32, n_lat = 16;
    std::vector<uint32_t> idx;
    for (int i = 0; i <= n_lat; ++i) {
      const double phi = std::numbers::pi * i / n_lat;  // 0 at the top
      for (int j = 0; j <= n_lon; ++j) {
        const double th = 2 * std::numbers::pi * j / n_lon;
        Eigen::Vector3d nrm(std::sin(phi) * std::cos(th), std::sin(phi) * std::sin(th),
                            std::cos(phi));
        idx.push_back(Vertex(c + r * nrm, nrm, col, nrm.z() > 0.5 ? top : side));
      }
    }
    for (int i = 0; i < n_lat; ++i) {
      for (int j = 0; j < n_lon; ++j) {
        uint32_t a = idx[i * (n_lon + 1) + j], b = idx[i * (n_lon + 1) + j + 1];
        uint32_t c2 = idx[(i + 1) * (n_lon + 1) + j + 1], d = idx[(i + 1) * (n_lon + 1) + j];
        Tri(a, d, c2);
        Tri(a, c2, b);
      }
    }
  }

 private:
  Mesh& m_;
};

// A user's mesh: every triangle its own three vertices (so each carries its surface's label),
// coloured by vertex colours, else the file's material, else the asset's colour; one range
// per texture.
Mesh BuildMeshAssetMesh(const AssetDef& a) {
  Mesh m;
  const MeshModel& model = *a.mesh;
  // A closed, consistently wound surface is drawn with back faces culled, as the primitives
  // are (wound inward, its triangles are turned); any other is drawn from both sides.
  m.closed = model.consistently_wound && model.signed_volume_m3 != 0;
  const bool turn = m.closed && model.signed_volume_m3 < 0;
  const SurfaceAffordances& af = a.affordances;
  const uint32_t label_of[3] = {af.side, af.top, af.inside};
  std::map<const TextureImage*, std::vector<uint32_t>> by_texture;
  size_t tri = 0;
  for (const MeshGroup& g : model.visual.groups) {
    const MeshMaterial& mat = model.visual.materials[static_cast<size_t>(g.material)];
    const TextureImage* tex = g.uvs.empty() ? nullptr : mat.texture.get();
    auto& indices = by_texture[tex];
    for (const auto& t : g.triangles) {
      const uint32_t label = label_of[model.surface[tri++]];
      for (int k = 0; k < 3; ++k) {
        const int i = t[turn && k > 0 ? 3 - k : k];
        MeshVertex v{};
        for (int d = 0; d < 3; ++d) {
          v.p[d] = static_cast<float>(g.positions[i][d]);
          v.n[d] = g.normals[i][d];
        }
        Eigen::Vector3f c = mat.color_from_file ? mat.color : a.color;
        if (!g.colors.empty()) c = g.colors[i];
        if (tex) c = mat.color_from_file ? mat.color : Eigen::Vector3f::Ones();
        for (int d = 0; d < 3; ++d) v.c[d] = c[d];
        if (!g.uvs.empty()) {
          v.uv[0] = g.uvs[i].x();
          v.uv[1] = g.uvs[i].y();
        }
        v.label = label;
        indices.push_back(static_cast<uint32_t>(m.vertices.size()));
        m.vertices.push_back(v);
      }
    }
  }
  // Untextured first, then by texture in the order the materials list them (deterministic).
  std::vector<const TextureImage*> order;
  if (by_texture.count(nullptr)) order.push_back(nullptr);
  for (const auto& mat : model.visual.materials) {
    if (mat.texture && by_texture.count(mat.texture.get()) &&
        std::find(order.begin(), order.end(), mat.texture.get()) == order.end())
      order.push_back(mat.texture.get());
  }
  for (const TextureImage* tex : order) {
    MeshRange r;
    r.first = static_cast<uint32_t>(m.indices.size());
    const auto& idx = by_texture[tex];
    m.indices.insert(m.indices.end(), idx.begin(), idx.end());
    r.count = static_cast<uint32_t>(idx.size());
    for (const auto& mat : model.visual.materials) {
      if (mat.texture.get() == tex) r.texture = mat.texture;
    }
    m.ranges.push_back(std::move(r));
  }
  return m;
}

}  // namespace

Mesh BuildAssetMesh(const AssetDef& a) {
  Mesh m;
  Builder b(m);
  const SurfaceAffordances& af = a.affordances;
  switch (a.shape) {
    case ShapeKind::kBox:
      b.Box({0, 0, a.size.z() / 2}, a.size, a.color, af.top, a.color, af.side);
      break;
    case ShapeKind::kCylinder:
      b.Disc(a.radius, 0, a.height, 1, a.color, af.top);
      b.Disc(a.radius, 0, 0, -1, a.color, af.side);
      b.Side(a.radius, 0, a.height, false, a.color, af.side);
      break;
    case ShapeKind::kSphere:
      // The top cap carries the "top" affordances, the rest "side"; for the apple both are
      // grasp|obstruct.
      b.Sphere(a.radius, {0, 0, a.radius}, a.color, af.top, af.side);
      break;
    case ShapeKind::kTube: {
      const double ri = a.radius - a.wall;
      b.Side(a.radius, 0, a.height, false, a.color, af.side);
      b.Side(ri, a.bottom, a.height, true, a.inside_color, af.inside);
      b.Disc(a.radius, ri, a.height, 1, a.color, af.top);
      b.Disc(ri, 0, a.bottom, 1, a.inside_color, af.inside);
      b.Disc(a.radius, 0, 0, -1, a.color, af.side);
      break;
    }
    case ShapeKind::kMesh:
      return BuildMeshAssetMesh(a);
    case ShapeKind::kCompartmentBox:
      for (const BoxPiece& p : BoxPieces(a)) {
        if (p.kind == BoxPiece::Kind::kFloor) {
          b.Box(p.center, p.size, a.inside_color,
                af.inside | (static_cast<uint32_t>(p.compartment) << 8), a.inside_color, 0);
        } else {
          b.Box(p.center, p.size, a.color, af.top, a.color, af.side);
        }
      }
      break;
  }
  return m;
}

Mesh BuildTableMesh(double half_x, double half_y, const Eigen::Vector3f& color) {
  Mesh m;
  Builder b(m);
  b.Quad({-half_x, -half_y, 0}, {half_x, -half_y, 0}, {half_x, half_y, 0}, {-half_x, half_y, 0},
         {0, 0, 1}, color, 0);
  return m;
}

}  // namespace simip::sim
