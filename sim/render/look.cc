#include "sim/render/look.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/errors.h"
#include "core/image_codecs.h"
#include "core/rng.h"

namespace simip::sim {
namespace {

constexpr double kTwoPi = 6.283185307179586;

/// Value noise on a periodic lattice of `cells` × `cells`: tileable over the unit square.
class PeriodicNoise {
 public:
  PeriodicNoise(int cells, Rng& rng) : n_(cells), v_(static_cast<size_t>(cells) * cells) {
    for (double& x : v_) x = rng.Uniform();
  }
  /// At (u, v) in [0, 1)², smooth (cubic-eased bilinear), in [0, 1].
  double At(double u, double v) const {
    const double x = u * n_, y = v * n_;
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    const double fx = Ease(x - x0), fy = Ease(y - y0);
    auto g = [&](int i, int j) {
      return v_[static_cast<size_t>(((j % n_) + n_) % n_) * n_ + ((i % n_) + n_) % n_];
    };
    const double a = g(x0, y0) + fx * (g(x0 + 1, y0) - g(x0, y0));
    const double b = g(x0, y0 + 1) + fx * (g(x0 + 1, y0 + 1) - g(x0, y0 + 1));
    return a + fy * (b - a);
  }

 private:
  static double Ease(double t) { return t * t * (3 - 2 * t); }
  int n_;
  std::vector<double> v_;
};

/// Sum of octaves 4, 8, 16, 32 cells, weights halving: in [0, 1].
double Fractal(const std::vector<PeriodicNoise>& octaves, double u, double v) {
  double sum = 0, w = 0.5, norm = 0;
  for (const PeriodicNoise& o : octaves) {
    sum += w * o.At(u, v);
    norm += w;
    w *= 0.5;
  }
  return sum / norm;
}

/// A colour of hue h (0…1), saturation s and value v, sRGB 0…255 as (R, G, B).
std::array<double, 3> Hsv(double h, double s, double v) {
  const double c = v * s, hp = std::fmod(h, 1.0) * 6.0;
  const double x = c * (1 - std::abs(std::fmod(hp, 2.0) - 1));
  std::array<double, 3> rgb{0, 0, 0};
  const int k = static_cast<int>(hp);
  const double t[6][3] = {{c, x, 0}, {x, c, 0}, {0, c, x}, {0, x, c}, {x, 0, c}, {c, 0, x}};
  for (int i = 0; i < 3; ++i) rgb[i] = 255.0 * (t[std::min(k, 5)][i] + (v - c));
  return rgb;
}

std::array<double, 3> Mix(const std::array<double, 3>& a, const std::array<double, 3>& b,
                          double t) {
  t = std::clamp(t, 0.0, 1.0);
  return {a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])};
}

bool IsImageFile(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (const char* e : {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff"}) {
    if (ext == e) return true;
  }
  return false;
}

Json MaterialJson(const Material& m) {
  Json j;
  j["specular"] = m.specular;
  j["roughness"] = m.roughness;
  if (m.texture) {
    j["texture"] = m.texture_name;
    j["texture_size_m"] = m.texture_size_m;
    j["texture_is_color"] = m.replace_color;
  }
  return j;
}

/// Procedural textures are drawn from a pool of this many variants per kind, made once per
/// process (textures are uploaded to the renderer once, by address).
constexpr int kProceduralVariants = 16;

}  // namespace

const Material& Look::MaterialOf(int instance_id, bool is_box) const {
  const auto it = instance.find(instance_id);
  if (it != instance.end()) return it->second;
  return is_box ? box : objects;
}

Json Look::ToJson() const {
  Json j;
  j["shadows"] = shadows;
  if (shadows) j["shadow_soft_m"] = shadow_soft_m;
  j["table"] = MaterialJson(table);
  j["box"] = MaterialJson(box);
  Json inst = Json::object();
  for (const auto& [id, m] : instance) inst[std::to_string(id)] = MaterialJson(m);
  j["objects"] = inst;
  j["background"] = background ? background_name : std::string();
  j["exposure"] = exposure;
  j["white_balance"] = Json::array({white_balance.x(), white_balance.y(), white_balance.z()});
  j["blur_sigma_px"] = blur_sigma_px;
  j["jpeg_quality"] = jpeg_quality;
  return j;
}

std::shared_ptr<const TextureImage> ProceduralTexture(const std::string& kind, uint64_t seed,
                                                      int size) {
  Rng rng(Rng::Derive(seed, 0x7E47));
  std::vector<PeriodicNoise> oct;
  for (int cells : {4, 8, 16, 32}) oct.emplace_back(cells, rng);
  const double hue = rng.Uniform();
  cv::Mat bgr(size, size, CV_8UC3);
  std::array<double, 3> a, b;
  int k = 1 + static_cast<int>(rng.Below(6));  // repeats across the tile (integer: tileable)
  const bool along_y = rng.Chance(0.5);
  if (kind == "wood") {
    a = Hsv(0.05 + 0.06 * rng.Uniform(), rng.Uniform(0.45, 0.75), rng.Uniform(0.45, 0.8));
    b = Hsv(0.04 + 0.05 * rng.Uniform(), rng.Uniform(0.5, 0.85), rng.Uniform(0.2, 0.45));
    k = 6 + static_cast<int>(rng.Below(10));
  } else if (kind == "marble") {
    a = Hsv(hue, rng.Uniform(0.0, 0.12), rng.Uniform(0.8, 0.97));
    b = Hsv(hue, rng.Uniform(0.0, 0.2), rng.Uniform(0.25, 0.55));
    k = 1 + static_cast<int>(rng.Below(3));
  } else if (kind == "fabric") {
    a = Hsv(hue, rng.Uniform(0.2, 0.8), rng.Uniform(0.4, 0.9));
    b = Hsv(hue + rng.Uniform(-0.08, 0.08), rng.Uniform(0.2, 0.8), rng.Uniform(0.2, 0.6));
    k = 24 + 8 * static_cast<int>(rng.Below(4));
  } else if (kind == "stripes") {
    a = Hsv(hue, rng.Uniform(0.3, 0.9), rng.Uniform(0.5, 0.95));
    b = Hsv(hue + rng.Uniform(0.2, 0.8), rng.Uniform(0.3, 0.9), rng.Uniform(0.3, 0.9));
    k = 3 + static_cast<int>(rng.Below(10));
  } else if (kind == "noise") {
    a = Hsv(hue, rng.Uniform(0.1, 0.7), rng.Uniform(0.6, 0.95));
    b = Hsv(hue + rng.Uniform(-0.15, 0.15), rng.Uniform(0.1, 0.7), rng.Uniform(0.15, 0.5));
  } else {
    throw std::invalid_argument("unknown procedural texture " + kind);
  }
  const double duty = rng.Uniform(0.3, 0.7);
  enum Kind { kWood, kMarble, kFabric, kStripes, kNoise };
  const Kind which = kind == "wood"      ? kWood
                     : kind == "marble"  ? kMarble
                     : kind == "fabric"  ? kFabric
                     : kind == "stripes" ? kStripes
                                         : kNoise;
  for (int y = 0; y < size; ++y) {
    auto* row = bgr.ptr<cv::Vec3b>(y);
    for (int x = 0; x < size; ++x) {
      const double u = (x + 0.5) / size, v = (y + 0.5) / size;
      const double s = along_y ? v : u, t = along_y ? u : v;
      double m = 0;
      switch (which) {
        case kWood: {
          // Grain: rings along one axis, warped by low-frequency noise, with fine fibres.
          const double ring = std::fmod(s * k + 1.5 * oct[0].At(u, v) + 8.0, 1.0);
          m = 0.75 * std::pow(ring, 2.5) + 0.25 * oct[3].At(u, v);
          break;
        }
        case kMarble: {
          const double vein = std::sin(kTwoPi * (s * k + t) + 9.0 * (Fractal(oct, u, v) - 0.5));
          m = std::pow(1.0 - std::abs(vein), 6.0);
          break;
        }
        case kFabric: {
          // Plain weave: warp and weft threads alternating over and under.
          const double wu = std::sin(kTwoPi * u * k), wv = std::sin(kTwoPi * v * k);
          const bool over = (wu > 0) == (wv > 0);
          m = over ? 0.25 + 0.5 * std::abs(wu) : 0.75 - 0.5 * std::abs(wv);
          m = 0.8 * m + 0.2 * oct[3].At(u, v);
          break;
        }
        case kStripes: {
          const double f = Fractal(oct, u, v);
          m = std::fmod(s * k + 0.02 * (f - 0.5), 1.0) < duty ? 0.0 : 1.0;
          m = 0.9 * m + 0.1 * f;
          break;
        }
        case kNoise: {
          const double f = Fractal(oct, u, v);
          m = f * f * 1.6;
          break;
        }
      }
      const auto c = Mix(a, b, m);
      row[x] =
          cv::Vec3b(static_cast<uchar>(std::lround(c[2])), static_cast<uchar>(std::lround(c[1])),
                    static_cast<uchar>(std::lround(c[0])));
    }
  }
  return TextureFromImage(bgr, kind);
}

TextureSet TextureSet::FromDir(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir, 0, "--textures", "not a folder");
  std::vector<fs::path> files;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->is_regular_file(ec) && IsImageFile(it->path())) files.push_back(it->path());
  }
  if (ec) throw InputError(dir, 0, "--textures", "cannot read the folder: " + ec.message());
  std::sort(files.begin(), files.end());
  if (files.empty()) {
    throw InputError(dir, 0, "--textures", "no images (.png, .jpg, .jpeg, .bmp, .tif) in it");
  }
  TextureSet set;
  set.dir_ = dir;
  for (const fs::path& f : files) {
    const cv::Mat img = ReadImageFile(f.string(), cv::IMREAD_COLOR);
    if (img.empty()) throw InputError(f.string(), 0, "--textures", "not a readable image");
    if (img.cols < 2 || img.rows < 2 || img.cols > 8192 || img.rows > 8192) {
      throw InputError(f.string(), 0, "--textures", "image size must be 2…8192 px a side");
    }
    set.images_.emplace_back(f.filename().string(), TextureFromImage(img, f.string()));
  }
  return set;
}

TextureSet TextureSet::FromArg(const std::string& arg) {
  if (arg.empty() || arg == "builtin") return TextureSet();
  if (arg == "builtin:held-out") {
    TextureSet set;
    set.first_variant_ = kProceduralVariants;
    return set;
  }
  return FromDir(arg);
}

std::pair<std::string, std::shared_ptr<const TextureImage>> TextureSet::Draw(uint64_t seed) const {
  Rng rng(Rng::Derive(seed, 0x7E5E));
  if (!images_.empty()) return images_[rng.Below(images_.size())];
  const auto& kinds = ProceduralKinds();
  const size_t kind = rng.Below(kinds.size());
  const int variant = first_variant_ + static_cast<int>(rng.Below(kProceduralVariants));
  static std::mutex mu;
  static std::map<std::pair<size_t, int>, std::shared_ptr<const TextureImage>> pool;
  std::lock_guard<std::mutex> lock(mu);
  auto& t = pool[{kind, variant}];
  if (!t) t = ProceduralTexture(kinds[kind], static_cast<uint64_t>(variant));
  return {kinds[kind] + "#" + std::to_string(variant), t};
}

Look DrawLook(const LookKinds& kinds, const Look& base, uint64_t seed, const TextureSet& set,
              const std::vector<int>& instances, int box_instance) {
  Look l = base;
  l.on = true;
  // One stream per kind: switching one kind on or off leaves the others' draws as they were.
  auto stream = [&](uint64_t salt) { return Rng(Rng::Derive(seed, salt)); };
  std::vector<int> ids = instances;
  std::sort(ids.begin(), ids.end());
  auto textured = [&](Rng& rng, float lo, float hi, bool is_color) {
    Material m;
    const auto [name, tex] = set.Draw(rng.Next());
    m.texture = tex;
    m.texture_name = name;
    m.texture_size_m = static_cast<float>(rng.Uniform(lo, hi));
    m.replace_color = is_color;
    return m;
  };
  if (kinds.textures) {
    Rng rng = stream(0x1001);
    l.table = textured(rng, 0.25f, 0.6f, true);
    l.box = textured(rng, 0.15f, 0.4f, true);
    for (int id : ids) {
      if (id != box_instance && rng.Chance(0.5)) {
        l.instance[id] = textured(rng, 0.04f, 0.15f, false);
      }
    }
  }
  if (kinds.materials) {
    Rng rng = stream(0x1002);
    auto shine = [&](Material& m, double spec_hi, double rough_lo) {
      m.specular = static_cast<float>(rng.Uniform(0.0, spec_hi));
      m.roughness = static_cast<float>(rng.Uniform(rough_lo, 1.0));
    };
    shine(l.table, 0.3, 0.3);
    shine(l.box, 0.2, 0.4);
    for (int id : ids) {
      if (id != box_instance) shine(l.instance[id], 0.7, 0.08);
    }
  }
  if (kinds.shadows) {
    Rng rng = stream(0x1003);
    l.shadows = rng.Chance(0.8);
    l.shadow_soft_m = static_cast<float>(rng.Uniform(0.001, 0.01));
  }
  if (kinds.background) {
    Rng rng = stream(0x1004);
    const auto [name, tex] = set.Draw(rng.Next());
    l.background = tex;
    l.background_name = name;
  }
  if (kinds.blur) l.blur_sigma_px = static_cast<float>(stream(0x1005).Uniform(0.0, 1.5));
  if (kinds.exposure) {
    Rng rng = stream(0x1006);
    l.exposure = static_cast<float>(rng.Uniform(0.7, 1.3));
    for (int c = 0; c < 3; ++c) l.white_balance[c] = static_cast<float>(rng.Uniform(0.92, 1.08));
  }
  if (kinds.jpeg) l.jpeg_quality = 40 + static_cast<int>(stream(0x1007).Below(56));
  return l;
}

void ApplyOptics(const Look& look, cv::Mat& bgr) {
  if (look.exposure != 1.0f || look.white_balance != Eigen::Vector3f::Ones()) {
    // The image is the square root of linear intensity: a gain g on intensity is √g on it.
    cv::Mat lut(1, 256, CV_8UC3);
    for (int i = 0; i < 256; ++i) {
      for (int c = 0; c < 3; ++c) {
        const double g = look.exposure * look.white_balance[2 - c];  // BGR order
        lut.at<cv::Vec3b>(0, i)[c] = cv::saturate_cast<uchar>(i * std::sqrt(g));
      }
    }
    cv::LUT(bgr, lut, bgr);
  }
  if (look.blur_sigma_px >= 0.3f) {
    cv::GaussianBlur(bgr, bgr, cv::Size(0, 0), look.blur_sigma_px, look.blur_sigma_px,
                     cv::BORDER_REFLECT);
  }
}

void ApplyJpeg(const Look& look, cv::Mat& bgr) {
  if (look.jpeg_quality <= 0) return;
  std::vector<uchar> buf;
  EncodeImage(".jpg", bgr, buf, {cv::IMWRITE_JPEG_QUALITY, std::min(look.jpeg_quality, 100)});
  bgr = DecodeImage(buf, cv::IMREAD_COLOR);
}

}  // namespace simip::sim
