#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/view.h"
#include "sim/render/look.h"
#include "sim/spec/asset.h"

namespace simip::sim {

/// One thing to draw: an asset at a pose, with its label ids.
struct Drawable {
  std::string asset;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  int instance = 0;  ///< written to instance.png; must be 1…65535
  ObjectClass cls = ObjectClass::kNone;
};

/// Lighting and table colour. `Random(seed)` draws them the way the dataset randomises them.
struct Appearance {
  Eigen::Vector3f table_color{0.80f, 0.78f, 0.74f};
  Eigen::Vector3f background_color{0.30f, 0.30f, 0.33f};
  Eigen::Vector3d light_dir_W{0.35, 0.25, 1.0};  ///< towards the light
  float ambient = 0.45f;
  float diffuse = 0.60f;

  static Appearance Random(uint64_t seed);
};

/// What a Render call produces besides RGB.
struct RenderFlags {
  bool labels = true;    ///< depth, instance, class, affordance, part
  bool amodal = true;    ///< per-object amodal masks (in the same pass)
  bool normals = false;  ///< View::normals (a pass of its own)
  bool nocs = false;     ///< View::nocs (the same pass as normals)
};

/// Off-screen OpenGL 4.5 core renderer on OSMesa (llvmpipe). One multi-render-target pass
/// writes colour, a packed label word (instance | class << 16 | affordance << 20 |
/// compartment << 24) and linear depth; an optional second pass ORs one bit per object into an
/// integer target for the amodal masks. Label passes have no anti-aliasing, so labels are
/// exact. Not thread-safe: one Renderer per thread.
class Renderer {
 public:
  explicit Renderer(const AssetCatalogue& catalogue);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// The scene to draw, lit by `appearance`; `look` (when on) is the dataset look, drawn with
  /// the same labels. Its camera effects are not applied here (ApplyOptics, ApplyJpeg).
  void SetScene(std::vector<Drawable> drawables, const Appearance& appearance = {},
                const Look& look = {});
  /// Renders one camera. Throws std::runtime_error on a GL failure.
  View Render(const Camera& camera, const RenderFlags& flags = {});

  /// "vendor | renderer | version" of the GL context.
  std::string GlInfo();
  size_t triangles() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace simip::sim
