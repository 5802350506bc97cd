#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/io.h"
#include "sim/assets/mesh_file.h"

namespace simip::sim {

/// How a surface reflects light in the dataset look: per-pixel Blinn-Phong, optionally with an
/// image texture mapped in the object's own frame.
struct Material {
  float specular = 0.0f;   ///< strength of the highlight, 0…1
  float roughness = 0.7f;  ///< 0.05 (glossy) … 1 (matte); Blinn-Phong exponent 2/r⁴ − 2
  /// Null: the mesh's own colour (and its own texture, if it has one).
  std::shared_ptr<const TextureImage> texture;
  std::string texture_name;     ///< what the texture is: "wood#3", a file of --textures DIR
  float texture_size_m = 0.2f;  ///< one repeat of the texture, metres
  /// True: the texture is the colour (the table, the box). False: it only modulates the
  /// surface's own colour (its mean is 1), so an object keeps its colour and gains detail.
  bool replace_color = false;
};

/// The dataset look: everything that changes the colour image and never a label. Off, the
/// renderer draws the flat look (one light, per-vertex Lambert, no shadows), the look the
/// planner's networks were trained on.
struct Look {
  bool on = false;
  bool shadows = false;          ///< shadow map of the key light (appearance.light_dir_W)
  float shadow_soft_m = 0.004f;  ///< penumbra radius (percentage-closer filtering), metres
  Material table;
  Material box;
  Material objects;                  ///< objects without a material of their own
  std::map<int, Material> instance;  ///< instance id → material
  /// Seen beyond the table (side cameras); null: the appearance's background colour.
  std::shared_ptr<const TextureImage> background;
  std::string background_name;
  // Camera effects, applied to the colour image after rendering (in this order).
  float exposure = 1.0f;                            ///< gain on linear intensity
  Eigen::Vector3f white_balance{1.0f, 1.0f, 1.0f};  ///< per-channel gain (R, G, B)
  float blur_sigma_px = 0.0f;                       ///< Gaussian defocus/motion blur
  int jpeg_quality = 0;                             ///< > 0: JPEG round trip at this quality

  const Material& MaterialOf(int instance_id, bool is_box) const;
  /// The record of the choices (generate.json / render's look.json).
  Json ToJson() const;
};

/// The built-in procedural texture kinds, made in code.
inline const std::vector<std::string>& ProceduralKinds() {
  static const std::vector<std::string> k = {"wood", "fabric", "noise", "stripes", "marble"};
  return k;
}

/// A procedural texture (size × size, tileable): `kind` from ProceduralKinds(), its colours and
/// pattern from `seed`. Deterministic.
std::shared_ptr<const TextureImage> ProceduralTexture(const std::string& kind, uint64_t seed,
                                                      int size = 256);

/// Textures to draw from: the procedural set, or every image of a folder (`--textures DIR`).
class TextureSet {
 public:
  /// The built-in procedural set.
  TextureSet() = default;
  /// Every .png/.jpg/.jpeg/.bmp/.tif(f) of `dir` in file-name order. Throws InputError on an
  /// unreadable folder, an unreadable image or a folder without images.
  static TextureSet FromDir(const std::string& dir);
  /// `--textures ARG`: empty or "builtin" the procedural set; "builtin:held-out" the
  /// procedural variants no other set draws (for a test domain no training image has seen);
  /// anything else a folder (FromDir).
  static TextureSet FromArg(const std::string& arg);

  bool procedural() const { return images_.empty(); }
  /// A texture drawn from `seed`: (name, image).
  std::pair<std::string, std::shared_ptr<const TextureImage>> Draw(uint64_t seed) const;
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
  std::vector<std::pair<std::string, std::shared_ptr<const TextureImage>>> images_;
  int first_variant_ = 0;  ///< procedural: variants first_variant_ … + kVariants − 1
};

/// The kinds of look randomisation (`--randomize`), beside lighting, table, camera and noise.
struct LookKinds {
  bool textures = false;    ///< textures on the table, the box and the objects
  bool materials = false;   ///< specular strength and roughness
  bool shadows = false;     ///< shadows on or off, and their softness
  bool background = false;  ///< a texture beyond the table
  bool blur = false;        ///< Gaussian blur, σ 0–1.5 px
  bool exposure = false;    ///< exposure ×0.7–1.3 and white balance ±8% per channel
  bool jpeg = false;        ///< JPEG round trip, quality 40–95
  bool any() const {
    return textures || materials || shadows || background || blur || exposure || jpeg;
  }
};

/// Draws a look from `seed`: the kinds not randomised keep `base` (the `--shadows` choice, no
/// textures, matte materials, no camera effects). `instances` are the objects' instance ids and
/// `box_instance` the box's (0: none). Deterministic in its inputs.
Look DrawLook(const LookKinds& kinds, const Look& base, uint64_t seed, const TextureSet& set,
              const std::vector<int>& instances, int box_instance);

/// The look's optics on a BGR image, in place: exposure, white balance, then blur.
void ApplyOptics(const Look& look, cv::Mat& bgr);
/// The look's JPEG round trip on a BGR image, in place (after sensor noise, as in a camera).
void ApplyJpeg(const Look& look, cv::Mat& bgr);

}  // namespace simip::sim
