#include "sim/dataset/generator.h"

#include <LinearMath/btScalar.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <opencv2/core/version.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <thread>

#include "core/errors.h"
#include "core/image_codecs.h"
#include "core/labels.h"
#include "core/rng.h"
#include "core/sha256.h"
#include "sim/dataset/bop.h"
#include "sim/dataset/coco.h"
#include "sim/dataset/dataset_folder.h"
#include "sim/physics/executor.h"
#include "sim/physics/world_gripper.h"
#include "sim/render/capture.h"
#include "sim/render/ipm.h"
#include "sim/spec/distractors.h"

namespace simip::sim {
namespace fs = std::filesystem;

namespace {

constexpr int kMaxViews = 5;        // image id = capture * kMaxViews + view + 1
constexpr int kMaxInstances = 100;  // annotation id = image id * kMaxInstances + instance
constexpr uint64_t kSceneSalt = 1, kActionSalt = 2, kCaptureSalt = 100;

Json Vec(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }
Json Vec(const Eigen::Vector3f& v) {
  return Json::array(
      {static_cast<double>(v.x()), static_cast<double>(v.y()), static_cast<double>(v.z())});
}
Json Mat4(const Eigen::Matrix4d& m) {
  Json rows = Json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

/// Gaussian from the project RNG (Box–Muller; the standard distributions differ by platform).
class Gauss {
 public:
  explicit Gauss(uint64_t seed) : rng_(seed) {}
  double Next() {
    if (have_) {
      have_ = false;
      return spare_;
    }
    const double u = 1.0 - rng_.Uniform(), v = rng_.Uniform();
    const double r = std::sqrt(-2.0 * std::log(u));
    spare_ = r * std::sin(2.0 * M_PI * v);
    have_ = true;
    return r * std::cos(2.0 * M_PI * v);
  }

 private:
  Rng rng_;
  bool have_ = false;
  double spare_ = 0;
};

/// What is randomised for one capture; the same for all its views.
struct CaptureRandom {
  Appearance appearance;
  Eigen::Vector3d jitter_rot_deg = Eigen::Vector3d::Zero();
  Eigen::Vector3d jitter_t_m = Eigen::Vector3d::Zero();
  double rgb_sigma = 0, depth_sigma_m = 0;
  uint64_t noise_seed = 0;
  Look look;  ///< the dataset look (off: the flat look)

  Json ToJson(const Randomize& r) const {
    Json j;
    Json applied = Json::array();
    for (const std::string& k : r.Names()) applied.push_back(k);
    j["applied"] = applied;
    j["table_color"] = Vec(appearance.table_color);
    j["light_dir_W"] = Vec(appearance.light_dir_W);
    j["ambient"] = appearance.ambient;
    j["diffuse"] = appearance.diffuse;
    j["camera_jitter_rot_deg"] = Vec(jitter_rot_deg);
    j["camera_jitter_t_m"] = Vec(jitter_t_m);
    j["rgb_noise_sigma"] = rgb_sigma;
    j["depth_noise_sigma_m"] = depth_sigma_m;
    if (look.on) j["look"] = look.ToJson();
    return j;
  }
};

CaptureRandom DrawRandom(const Randomize& r, uint64_t seed) {
  CaptureRandom c;
  c.appearance = r.AppearanceOf(seed);
  Rng rng(Rng::Derive(seed, 0xCA3E7A));
  if (r.camera) {
    for (int i = 0; i < 3; ++i) c.jitter_rot_deg[i] = rng.Uniform(-1.0, 1.0);
    for (int i = 0; i < 3; ++i) c.jitter_t_m[i] = rng.Uniform(-0.005, 0.005);
  }
  if (r.noise) {
    c.rgb_sigma = rng.Uniform(1.0, 6.0);
    c.depth_sigma_m = 0.001;
    c.noise_seed = Rng::Derive(seed, 0x0015E);
  }
  return c;
}

Camera Jitter(const Camera& cam, const CaptureRandom& r) {
  Camera c = cam;
  const Eigen::Vector3d a = r.jitter_rot_deg * M_PI / 180.0;
  Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
  d.linear() = (Eigen::AngleAxisd(a.z(), Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(a.y(), Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(a.x(), Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  d.translation() = r.jitter_t_m;
  c.X_WC = cam.X_WC * d;
  return c;
}

/// One capture handed from the simulation thread to the writer thread.
struct CaptureJob {
  int capture = 0, episode = 0, step = 0;
  std::string split;
  std::vector<View> views;
  SceneLabels labels;
  CaptureRandom random;
  /// occluder_free: top-view instance id → the top view without the other objects.
  std::map<int, cv::Mat> free_rgb;
};

std::string EncodePng(const cv::Mat& m, int level) {
  std::vector<uchar> buf;
  if (!EncodeImage(".png", m, buf, PngParams(level))) {
    throw std::runtime_error("cannot encode PNG");
  }
  return std::string(reinterpret_cast<const char*>(buf.data()), buf.size());
}

const char* AffordanceName(int bit) {
  switch (bit) {
    case kGrasp:
      return "grasp";
    case kPlaceOn:
      return "place_on";
    case kObstruct:
      return "obstruct";
    case kHole:
      return "hole";
  }
  return "none";
}

Json BboxJson(const std::array<int, 4>& b) { return Json::array({b[0], b[1], b[2], b[3]}); }

/// Encodes `mat` to `out/rel` atomically and lists it (path, sha256, bytes) in `files`.
void WritePngListed(const std::string& out, const std::string& rel, const cv::Mat& mat,
                    int compression, Json& files) {
  const std::string bytes = EncodePng(mat, compression);
  WriteFileAtomic(out + "/" + rel, bytes);
  Sha256 h;
  h.Update(bytes);
  files.push_back({{"path", rel}, {"sha256", h.HexDigest()}, {"bytes", bytes.size()}});
}

/// The IPM maps for these side cameras and top camera, kept per writer thread while the rig
/// stays (it changes per capture only with --randomize camera).
const IpmMapper& CachedIpmMapper(const std::vector<Camera>& sides, const Camera& top) {
  thread_local std::vector<Camera> cams;
  thread_local std::unique_ptr<IpmMapper> mapper;
  std::vector<Camera> want = sides;
  want.push_back(top);
  const auto same = [](const Camera& a, const Camera& b) {
    return a.width == b.width && a.height == b.height && a.K == b.K &&
           a.X_WC.matrix() == b.X_WC.matrix();
  };
  const bool hit = mapper && std::equal(want.begin(), want.end(), cams.begin(), cams.end(), same);
  if (!hit) {
    mapper = std::make_unique<IpmMapper>(sides, top);
    cams = std::move(want);
  }
  return *mapper;
}

/// Encodes the images, writes them atomically, then the fragment (the capture's COCO images
/// and annotations, its BOP entries and its files' hashes).
void WriteCaptureJob(const std::string& out, const DatasetSpec& spec,
                     const std::map<std::string, int>& bop_ids, CaptureJob& job) {
  Json images = Json::array(), annotations = Json::array(), files = Json::array();
  Json bop_entries = Json::array();
  const bool coco = spec.Writes("coco"), bop = spec.Writes("bop");
  const std::string id = CaptureId(job.capture);
  const std::string rel_dir = "images/" + job.split + "/";
  const Json random_json = job.random.ToJson(spec.randomize);
  Gauss gauss(job.random.noise_seed);
  for (size_t vi = 0; vi < job.views.size(); ++vi) {
    View& v = job.views[vi];
    const std::string stem = rel_dir + id + (vi == 0 ? "" : "_" + v.camera.name);
    const int image_id = job.capture * kMaxViews + static_cast<int>(vi) + 1;

    cv::Mat depth_mm, depth_m = v.depth;  // (depth_m: metres as written, noise included)
    // The camera: optics, sensor noise, then the JPEG round trip.
    if (job.random.look.on) ApplyOptics(job.random.look, v.rgb);
    if (spec.randomize.noise) {
      cv::Mat rgb = v.rgb.clone();
      uint8_t* p = rgb.ptr<uint8_t>(0);
      for (size_t i = 0, n = rgb.total() * 3; i < n; ++i) {
        const double x = p[i] + job.random.rgb_sigma * gauss.Next();
        p[i] = static_cast<uint8_t>(std::clamp(std::lround(x), 0L, 255L));
      }
      v.rgb = rgb;
      cv::Mat d = v.depth.clone();
      float* q = d.ptr<float>(0);
      for (size_t i = 0, n = d.total(); i < n; ++i) {
        if (q[i] > 0) q[i] += static_cast<float>(job.random.depth_sigma_m * gauss.Next());
      }
      depth_m = d;
      d.convertTo(depth_mm, CV_16UC1, 1000.0);
    } else {
      v.depth.convertTo(depth_mm, CV_16UC1, 1000.0);
    }
    if (job.random.look.on) ApplyJpeg(job.random.look, v.rgb);
    if (bop) {
      const int im_id = job.step * static_cast<int>(job.views.size()) + static_cast<int>(vi);
      BopView b = MakeBopView(v, depth_m, job.labels, bop_ids, job.split, job.episode, im_id);
      for (const auto& [rel, mat] : b.pngs) {
        WritePngListed(out, rel, mat, spec.png_compression, files);
      }
      bop_entries.push_back(std::move(b.entry));
    }
    if (!coco) continue;
    const std::pair<const char*, const cv::Mat*> pngs[] = {{"rgb", &v.rgb},
                                                           {"depth", &depth_mm},
                                                           {"instance", &v.instance},
                                                           {"class", &v.class_id},
                                                           {"affordance", &v.affordance}};
    Json image;
    image["id"] = image_id;
    image["file_name"] = stem + "_rgb.png";
    image["width"] = v.camera.width;
    image["height"] = v.camera.height;
    image["capture"] = job.capture;
    image["episode"] = job.episode;
    image["step"] = job.step;
    image["split"] = job.split;
    image["camera"] = v.camera.name;
    for (const auto& [kind, mat] : pngs) {
      const std::string rel = stem + "_" + kind + ".png";
      WritePngListed(out, rel, *mat, spec.png_compression, files);
      if (std::string(kind) != "rgb") image[std::string(kind) + "_file"] = rel;
    }
    // The geometry channels asked for (`--channels`).
    for (const auto& [kind, mat] : {std::pair<const char*, const cv::Mat*>{"normals", &v.normals},
                                    std::pair<const char*, const cv::Mat*>{"nocs", &v.nocs}}) {
      if (mat->empty()) continue;
      const std::string rel = stem + "_" + kind + ".png";
      WritePngListed(out, rel, *mat, spec.png_compression, files);
      image[std::string(kind) + "_file"] = rel;
    }
    if (job.capture < spec.vis) {
      // Colour previews beside the label images of the first captures (`--vis`).
      for (const auto& [kind, vis] : LabelPreviews(v)) {
        if (kind == "part") continue;  // (datasets have no part image)
        WritePngListed(out, stem + "_" + kind + "_vis.png", vis, spec.png_compression, files);
      }
    }
    image["depth_unit_m"] = 0.001;
    image["camera_model"] = CameraToJson(v.camera);
    image["randomization"] = random_json;
    images.push_back(image);

    const auto visible = RlesByValue(v.instance);
    const auto afford = AffordanceRles(v.instance, v.affordance);
    for (const auto& [inst, rle] : visible) {
      const ObjectLabel* o = job.labels.FindById(static_cast<int>(inst));
      if (!o || inst >= kMaxInstances) continue;
      Json a;
      a["id"] = static_cast<int64_t>(image_id) * kMaxInstances + inst;
      a["image_id"] = image_id;
      a["category_id"] = static_cast<int>(o->cls);
      a["bbox"] = BboxJson(rle.Bbox());
      a["area"] = rle.Area();
      a["segmentation"] = rle.ToJson();
      a["iscrowd"] = 0;
      const auto am = v.amodal.find(static_cast<int>(inst));
      const Rle amodal = am != v.amodal.end() ? Rle::FromMask(am->second) : rle;
      a["amodal_segmentation"] = amodal.ToJson();
      a["amodal_bbox"] = BboxJson(amodal.Bbox());
      a["amodal_area"] = amodal.Area();
      a["visible_ratio"] =
          amodal.Area() > 0 ? static_cast<double>(rle.Area()) / static_cast<double>(amodal.Area())
                            : 1.0;
      a["object_id"] = o->id;
      a["name"] = o->name;
      a["lying"] = o->vertical ? "vertical" : "horizontal";
      a["inside_box"] = o->inside_box;
      a["container"] = o->container;
      a["X_WO"] = Mat4(o->X_WO.matrix());
      Json aff = Json::object();
      for (int bit = 1; bit <= 8; bit <<= 1) {
        const auto it = afford.find({static_cast<int>(inst), bit});
        if (it != afford.end()) aff[AffordanceName(bit)] = it->second.ToJson();
      }
      a["affordance"] = aff;
      if (const auto f = job.free_rgb.find(static_cast<int>(inst));
          vi == 0 && f != job.free_rgb.end() && am != v.amodal.end()) {
        const std::string base = stem + "_";
        const std::string amodal_rel = base + "amodal" + std::to_string(inst) + ".png";
        const std::string free_rel = base + "free" + std::to_string(inst) + ".png";
        WritePngListed(out, amodal_rel, am->second, spec.png_compression, files);
        WritePngListed(out, free_rel, f->second, spec.png_compression, files);
        a["amodal_file"] = amodal_rel;
        a["occluder_free_file"] = free_rel;
      }
      annotations.push_back(a);
    }
  }
  if (coco && job.views.size() > 1) {
    // The IPM pair: the top view made from the side views (as seen, noise included) beside the
    // true top view and its labels.
    const std::vector<View> sides(job.views.begin() + 1, job.views.end());
    const IpmMapper& mapper = CachedIpmMapper(CamerasOf(sides), job.views[0].camera);
    const IpmView ipm = mapper.Map(sides);
    const std::string stem = rel_dir + id + "_ipm";
    const std::pair<const char*, const cv::Mat*> pngs[] = {{"rgb", &ipm.rgb},
                                                           {"views", &ipm.views}};
    for (const auto& [kind, mat] : pngs) {
      const std::string rel = stem + "_" + kind + ".png";
      WritePngListed(out, rel, *mat, spec.png_compression, files);
      images[0][std::string("ipm_") + kind + "_file"] = rel;
    }
    // Each side view on the table plane alone: the stacked input of the learned correction.
    const std::vector<cv::Mat> warped = mapper.Warp(sides);
    Json side_files = Json::array();
    for (size_t k = 0; k < warped.size(); ++k) {
      const std::string rel = stem + "_side" + std::to_string(k) + ".png";
      WritePngListed(out, rel, warped[k], spec.png_compression, files);
      side_files.push_back(rel);
    }
    images[0]["ipm_side_files"] = side_files;
  }
  Json frag;
  frag["capture"] = job.capture;
  frag["episode"] = job.episode;
  frag["step"] = job.step;
  frag["split"] = job.split;
  frag["images"] = images;
  frag["annotations"] = annotations;
  if (bop) frag["bop"] = bop_entries;
  frag["files"] = files;
  WriteFileAtomic(FragmentPath(out, job.capture), frag.dump() + "\n");
}

/// Encodes and writes captures on a second thread while the simulation thread runs the next
/// action; at most two captures wait, so memory stays flat.
class Writer {
 public:
  Writer(std::string out, const DatasetSpec& spec, std::map<std::string, int> bop_ids,
         std::function<void()> on_done)
      : out_(std::move(out)),
        spec_(spec),
        bop_ids_(std::move(bop_ids)),
        on_done_(std::move(on_done)),
        thread_([this] { Loop(); }) {}
  ~Writer() {
    try {
      Close();
    } catch (...) {
    }
  }
  void Push(CaptureJob job) {
    std::unique_lock lock(mu_);
    cv_.wait(lock, [&] { return queue_.size() < 2 || failure_; });
    if (failure_) std::rethrow_exception(failure_);
    queue_.push_back(std::move(job));
    cv_.notify_all();
  }
  /// Waits for every queued capture; rethrows a writer failure.
  void Close() {
    {
      std::lock_guard lock(mu_);
      closed_ = true;
      cv_.notify_all();
    }
    if (thread_.joinable()) thread_.join();
    if (failure_) std::rethrow_exception(failure_);
  }

 private:
  void Loop() {
    for (;;) {
      CaptureJob job;
      {
        std::unique_lock lock(mu_);
        cv_.wait(lock, [&] { return !queue_.empty() || closed_; });
        if (queue_.empty()) return;
        job = std::move(queue_.front());
      }
      try {
        WriteCaptureJob(out_, spec_, bop_ids_, job);
      } catch (...) {
        std::lock_guard lock(mu_);
        failure_ = std::current_exception();
        queue_.clear();
        cv_.notify_all();
        return;
      }
      {
        std::lock_guard lock(mu_);
        queue_.pop_front();
        cv_.notify_all();
      }
      if (on_done_) on_done_();
    }
  }

  std::string out_;
  const DatasetSpec& spec_;
  std::map<std::string, int> bop_ids_;
  std::function<void()> on_done_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<CaptureJob> queue_;
  bool closed_ = false;
  std::exception_ptr failure_;
  std::thread thread_;
};

/// A random action as in the paper's data collection: one object, a target pixel inside a
/// compartment, on a container or on the table, a rotation in 15° steps, a flip for
/// two-pose objects. The data-collecting robot knows its objects (this is the generator, not a
/// planner): it computes the gripper's target from the object's true bounds.
/// The assets a dataset draws from: the bundled ones and the user's, and with `--randomize
/// distractors` the procedural distractors.
AssetCatalogue DatasetCatalogue(const GenerateOptions& o) {
  AssetCatalogue c = AssetCatalogue::WithUserDirs(o.assets_dir);
  if (o.spec.randomize.distractors) DistractorPool(c);
  return c;
}

GripperCommand RandomAction(Rng& rng, const std::vector<BodyState>& states,
                            const AssetCatalogue& catalogue, const Camera& top,
                            const cv::Mat& depth, bool* any) {
  GripperCommand cmd;
  *any = false;
  std::vector<const BodyState*> objects, containers;
  const BodyState* box = nullptr;
  for (const auto& s : states) {
    if (s.is_box) {
      box = &s;
    } else if (s.X_WO.translation().z() > -0.05 && !IsDistractor(s.cls)) {  // (not the task's)
      objects.push_back(&s);
      if (catalogue.Get(s.asset).is_container()) containers.push_back(&s);
    }
  }
  if (objects.empty()) return cmd;
  const BodyState& o = *objects[rng.Below(objects.size())];
  const AssetDef& a = catalogue.Get(o.asset);
  *any = true;
  // It grasps from above: a container at its rim (so that a ray down hits it, not what it
  // holds), anything else at the top of its bounds' centre.
  Eigen::Vector3d contact = o.X_WO * a.LocalBounds().center();
  std::vector<Eigen::Vector3d> corners;
  double top_z = -1e9;
  for (int i = 0; i < 8; ++i) {
    corners.push_back(o.X_WO *
                      a.LocalBounds().corner(static_cast<Eigen::AlignedBox3d::CornerType>(i)));
    top_z = std::max(top_z, corners.back().z());
  }
  if (a.is_container()) {
    const double rim_r =
        a.shape == ShapeKind::kTube ? a.radius - a.wall / 2 : a.inner_radius() + 0.0015;
    contact = o.X_WO * a.X_OC() * Eigen::Vector3d(rim_r, 0, a.cavity_rim());
  }
  contact.z() = a.is_container() ? contact.z() : top_z;
  cmd.grasp_W = contact;
  const uint64_t kind = rng.Below(3);
  Eigen::Vector3d p_W(rng.Uniform(-0.4, 0.4), rng.Uniform(-0.3, 0.3), 0.0);
  if (kind == 0 && box) {
    const AssetDef& b = catalogue.Get(box->asset);
    if (!b.compartments.empty()) {
      const Compartment& c = b.compartments[rng.Below(b.compartments.size())];
      const Eigen::Vector2d mid = 0.5 * (c.min_m + c.max_m);
      p_W = box->X_WO * Eigen::Vector3d(mid.x(), mid.y(), b.bottom);
    }
  } else if (kind == 1) {
    std::vector<const BodyState*> targets;
    for (const BodyState* c : containers) {
      if (c->name != o.name && c->container != o.name) targets.push_back(c);
    }
    if (!targets.empty()) {
      const BodyState& c = *targets[rng.Below(targets.size())];
      p_W = c.X_WO * Eigen::Vector3d(0, 0, catalogue.Get(c.asset).height);
    }
  }
  cmd.rotate_deg = 15.0 * static_cast<double>(rng.Below(24)) - 165.0;
  cmd.flip = a.has_vertical && rng.Chance(0.3);
  if (cmd.flip) {
    // Roll about the more horizontal of the object's y and z axes: its long (x) axis turns
    // between lying and standing.
    const Eigen::Vector3d y = o.X_WO.linear() * Eigen::Vector3d::UnitY();
    const Eigen::Vector3d z = o.X_WO.linear() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d h = y.head<2>().norm() >= z.head<2>().norm() ? y : z;
    cmd.flip_axis_W = Eigen::Vector3d(h.x(), h.y(), 0.0).normalized();
  }
  const auto px = top.Project(p_W);
  const double u = px ? (*px)[0] : top.width / 2.0, v = px ? (*px)[1] : top.height / 2.0;
  const Eigen::Vector3d place = PixelToWorld(top, depth, std::clamp(u, 0.0, top.width - 1.0),
                                             std::clamp(v, 0.0, top.height - 1.0));
  cmd.place_gripper_W = ContactTarget(
      corners, contact, WristRotation(cmd.rotate_deg, cmd.flip, cmd.flip_axis_W), place);
  return cmd;
}

}  // namespace

SceneSpec EpisodeScene(uint64_t seed, int episode, const AssetCatalogue& catalogue,
                       const std::vector<std::string>& objects) {
  RandomSceneOptions o;
  o.objects = objects;
  return RandomScene(Rng::Derive(Rng::Derive(seed, static_cast<uint64_t>(episode)), kSceneSalt),
                     catalogue, o);
}

namespace {

/// Replays episode `e` from its start and hands the captures marked in `need` to the writer.
void RunEpisode(const DatasetSpec& spec, const AssetCatalogue& catalogue, Renderer& renderer,
                const TextureSet& textures, int e, const std::vector<bool>& need, Writer& writer) {
  const uint64_t episode_seed = Rng::Derive(spec.seed, static_cast<uint64_t>(e));
  RenderFlags channels;
  for (const std::string& c : spec.channels) ParseChannels(c, &channels);
  SceneSpec scene = EpisodeScene(spec.seed, e, catalogue, spec.objects);
  if (spec.randomize.distractors) {
    Rng rng(Rng::Derive(episode_seed, 0xD157));
    AddDistractors(scene, catalogue, DistractorNames(catalogue), 1 + static_cast<int>(rng.Below(4)),
                   rng);
  }
  World world(scene, catalogue);
  world.Settle();
  Rng action_rng(Rng::Derive(episode_seed, kActionSalt));
  const CameraRig base = CameraRig::Default(spec.scale);
  const std::string split = EpisodeSplit(spec, e);
  Camera prev_top;
  cv::Mat prev_depth;
  const int last = static_cast<int>(need.size()) - 1;
  for (int p = 0; p <= last; ++p) {
    if (p > 0) {
      bool any = false;
      const GripperCommand cmd =
          RandomAction(action_rng, world.State(), catalogue, prev_top, prev_depth, &any);
      if (any) {
        WorldGripper gripper(world);
        ExecuteAction(gripper, cmd);
      }
      world.Settle();
    }
    // Later captures depend on this one's top depth; render it even when it exists already.
    const uint64_t capture_seed =
        Rng::Derive(episode_seed, kCaptureSalt + static_cast<uint64_t>(p));
    CaptureRandom random = DrawRandom(spec.randomize, capture_seed);
    CameraRig rig = base;
    rig.top = Jitter(base.top, random);
    for (auto& s : rig.side) s = Jitter(s, random);
    const std::vector<BodyState> states = world.State();
    random.look = spec.randomize.LookOf(states, spec.shadows, capture_seed, textures);
    const bool all = need[p] && spec.all_cameras;
    // A capture that is only replayed for the next one's sake needs no geometry channels.
    const RenderFlags flags = need[p] ? channels : RenderFlags{};
    Capture cap =
        CaptureState(states, catalogue, renderer, rig, all, random.appearance, flags, random.look);
    prev_top = cap.views[0].camera;
    prev_depth = cap.views[0].depth;
    if (!need[p]) continue;
    CaptureJob job;
    if (spec.occluder_free) {
      // Each object others hide part of, alone on the table (the box stays: it is background).
      const View& top = cap.views[0];
      for (const auto& [inst, amodal] : top.amodal) {
        const int hidden = cv::countNonZero(amodal & (top.instance != inst));
        const auto it = std::find_if(states.begin(), states.end(),
                                     [&](const BodyState& s) { return s.id == inst; });
        if (hidden < 20 || it == states.end() || it->is_box) continue;
        std::vector<BodyState> alone;
        for (const auto& s : states) {
          if (s.is_box || s.id == inst) alone.push_back(s);
        }
        renderer.SetScene(DrawablesFromState(alone), random.appearance, random.look);
        cv::Mat free = renderer.Render(top.camera, RenderFlags{false, false}).rgb;
        if (random.look.on) {
          ApplyOptics(random.look, free);
          ApplyJpeg(random.look, free);
        }
        job.free_rgb[inst] = free;
      }
    }
    job.capture = e * spec.episode_length + p;
    job.episode = e;
    job.step = p;
    job.split = split;
    job.views = std::move(cap.views);
    job.labels = std::move(cap.labels);
    job.random = random;
    writer.Push(std::move(job));
  }
}

/// The captures of episode e and which of them still lack a fragment.
std::vector<bool> Missing(const std::string& out, const DatasetSpec& spec, int e) {
  const int first = e * spec.episode_length;
  const int n = std::min(spec.episode_length, spec.captures - first);
  std::vector<bool> need(static_cast<size_t>(std::max(0, n)));
  for (int p = 0; p < n; ++p) need[p] = !fs::exists(FragmentPath(out, first + p));
  // Trailing captures that exist need no replay.
  while (!need.empty() && !need.back()) need.pop_back();
  return need;
}

void RunWorker(const GenerateOptions& o, const std::vector<int>& episodes,
               const std::function<void()>& on_done) {
  const AssetCatalogue catalogue = DatasetCatalogue(o);
  Renderer renderer(catalogue);
  const TextureSet textures = TextureSet::FromArg(o.spec.textures_dir);
  Writer writer(o.out, o.spec, BopObjectIds(catalogue), on_done);
  for (int e : episodes) {
    const std::vector<bool> need = Missing(o.out, o.spec, e);
    if (std::find(need.begin(), need.end(), true) == need.end()) continue;
    RunEpisode(o.spec, catalogue, renderer, textures, e, need, writer);
  }
  writer.Close();
}

/// Progress on stderr with rate and ETA unless --quiet: a rewritten bar on a terminal, else (a
/// Slurm or CI log) a line every 10% or every 30 s, whichever comes first.
class ProgressBar {
 public:
  ProgressBar(int total, bool quiet)
      : total_(total),
        enabled_(!quiet && total > 0),
        tty_(isatty(STDERR_FILENO) != 0),
        start_(std::chrono::steady_clock::now()),
        last_line_(start_) {}
  void Update(int done) {
    if (!enabled_) return;
    const auto now = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(now - start_).count();
    const double rate = s > 0 ? done / s : 0;
    const double eta = rate > 0 ? (total_ - done) / rate : 0;
    if (tty_) {
      const int filled = 30 * done / total_;
      std::fprintf(stderr, "\rgenerate [%.*s%*s] %d/%d  %.1f captures/s  ETA %dm%02ds ", filled,
                   "##############################", 30 - filled, "", done, total_, rate,
                   static_cast<int>(eta) / 60, static_cast<int>(eta) % 60);
    } else {
      const int decile = 10 * done / total_;
      const bool due = std::chrono::duration<double>(now - last_line_).count() >= 30.0;
      if (decile == last_decile_ && !due && done != total_) return;
      last_decile_ = decile;
      last_line_ = std::chrono::steady_clock::now();
      std::fprintf(stderr, "generate: %d/%d captures (%d%%), %.2f captures/s, ETA %dm%02ds\n", done,
                   total_, 100 * done / total_, rate, static_cast<int>(eta) / 60,
                   static_cast<int>(eta) % 60);
    }
    std::fflush(stderr);
  }
  void Done() {
    if (enabled_ && tty_) std::fprintf(stderr, "\n");
  }

 private:
  int total_;
  bool enabled_, tty_;
  int last_decile_ = -1;
  std::chrono::steady_clock::time_point start_, last_line_;
};

/// Removes temporary files a killed run of this shard left behind (other shards writing into
/// the same folder keep theirs).
void RemoveStaleTemporaries(const GenerateOptions& o) {
  std::error_code ec;
  if (!fs::exists(o.out, ec)) return;
  for (auto it = fs::recursive_directory_iterator(o.out, ec);
       it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (ec) break;
    const std::string name = it->path().filename().string();
    if (name.find(".tmp.") == std::string::npos || name.size() < 6) continue;
    if (!std::all_of(name.begin(), name.begin() + 6, ::isdigit)) continue;
    // A BOP image is named by its image id; its scene folder is the episode.
    const auto scene = BopSceneOf(fs::relative(it->path(), o.out, ec).generic_string());
    const int e = scene ? *scene : std::stoi(name.substr(0, 6)) / o.spec.episode_length;
    if (e % o.num_shards == o.shard_index) fs::remove(it->path(), ec);
  }
}

}  // namespace

namespace {

/// Whether every file a capture's fragment lists is there with its size and sha256 (the
/// manifest lists the same), and the fragment itself parses.
bool CaptureIntact(const std::string& dir, const std::string& frag_path) {
  try {
    const Json frag = Json::parse(ReadFile(frag_path));
    for (const auto& f : frag.at("files")) {
      const std::string path = dir + "/" + f.at("path").get<std::string>();
      std::error_code ec;
      if (!fs::is_regular_file(path, ec) ||
          fs::file_size(path, ec) != f.at("bytes").get<uint64_t>()) {
        return false;
      }
      if (Sha256File(path) != f.at("sha256").get<std::string>()) return false;
    }
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

bool IsDatasetDir(const std::string& dir) {
  std::error_code ec;
  return fs::is_directory(dir + "/fragments", ec) || fs::exists(dir + "/generate.json", ec);
}

// The class names of ids 1…n when the catalogue has classes of its own, else empty.
std::vector<std::string> CatalogueClasses(const AssetCatalogue& catalogue) {
  int end = kNumClasses;
  for (const auto& [name, a] : catalogue.all()) {
    if (a.cls != ObjectClass::kUnknown) end = std::max(end, static_cast<int>(a.cls) + 1);
  }
  std::vector<std::string> names;
  if (end == kNumClasses) return names;
  for (int c = 1; c < end; ++c) names.push_back(ClassName(static_cast<ObjectClass>(c)));
  return names;
}

GenerateResult GenerateDataset(const GenerateOptions& given) {
  const auto t0 = std::chrono::steady_clock::now();
  GenerateOptions o = given;
  if (o.spec.classes.empty()) {
    o.spec.classes = CatalogueClasses(DatasetCatalogue(o));
  }
  const DatasetSpec& spec = o.spec;
  if (spec.captures < 1 || spec.episode_length < 1 || spec.splits.empty()) {
    throw InputError("--scenes", 0, "", "nothing to generate");
  }
  // A bad texture folder is an error before anything is written (the workers read it again).
  TextureSet::FromArg(spec.textures_dir);
  GenerateResult result;
  // A split without a scene is made empty, with a warning that says how many scenes fill
  // every split (an episode's split depends only on the seed and its index).
  {
    const std::vector<std::string> names = spec.SplitNames();
    std::map<std::string, int> per;
    for (int e = 0; e < spec.episodes(); ++e) ++per[EpisodeSplit(spec, e)];
    std::string empty;
    int n_empty = 0;
    for (const std::string& name : names) {
      if (per[name] > 0) continue;
      empty += n_empty++ ? ", '" : "'";  // (not `"'" + name`: GCC 12 -Wrestrict)
      empty += name;
      empty += '\'';
    }
    if (n_empty) {
      std::map<std::string, int> m;
      int need = 0;
      for (int e = 0; e < 1000000 && !need; ++e) {
        ++m[EpisodeSplit(spec, e)];
        bool all = true;
        for (const std::string& q : names) all &= m[q] > 0;
        if (all) need = e + 1;
      }
      result.warnings.push_back(std::string(n_empty > 1 ? "splits " : "split ") + empty +
                                (n_empty > 1 ? " get" : " gets") + " no scene of " +
                                std::to_string(spec.episodes()) + " (seed " +
                                std::to_string(spec.seed) +
                                ") and stay empty: every split has one from --scenes " +
                                std::to_string(need) + ", or change --split");
    }
  }
  const std::string spec_file = o.out + "/generate.json";
  if (fs::exists(spec_file)) {
    const DatasetSpec old = DatasetSpec::FromJson(ReadJsonFile(spec_file), spec_file);
    Json a = old.ToJson(), b = spec.ToJson();
    // More scenes with the same options extend a dataset: capture i depends only on the seed
    // and i. Anything else differing is refused, naming what differs.
    const bool grows = a["captures"].get<int>() <= b["captures"].get<int>();
    for (const char* grown : {"captures", "scenes"}) {
      a.erase(grown);
      b.erase(grown);
    }
    if (a != b || !grows) {
      std::string diff;
      const Json was = old.ToJson(), now = spec.ToJson();  // named: items() of a temporary dangles
      Json keys = was;
      keys.update(now);  // (an optional key may be on one side only)
      for (const auto& [k, unused] : keys.items()) {
        const Json v = was.value(k, Json()), n = now.value(k, Json());
        if (n != v) {
          diff += (diff.empty() ? "" : ", ") + k + " " + (v.is_null() ? "not given" : v.dump()) +
                  " (now " + (n.is_null() ? "not given" : n.dump()) + ")";
        }
      }
      throw InputError(spec_file, 0, "",
                       "--out holds a dataset generated with other arguments: " + diff +
                           (grows ? "" : "; it can grow, not shrink") + ". Use another --out");
    }
    if (old.captures != spec.captures) WriteJsonAtomic(spec_file, spec.ToJson());
  } else {
    WriteJsonAtomic(spec_file, spec.ToJson());
  }
  RemoveStaleTemporaries(o);
  // Every shard writes the models (the same bytes): only it knows the catalogue (--assets).
  if (spec.Writes("bop")) WriteBopModels(o.out, DatasetCatalogue(o));

  std::vector<int> episodes;
  int todo = 0;
  for (int e = o.shard_index; e < spec.episodes(); e += o.num_shards) {
    const int first = e * spec.episode_length;
    const int n = std::min(spec.episode_length, spec.captures - first);
    int missing = 0;
    for (int p = 0; p < n; ++p) {
      const std::string frag = FragmentPath(o.out, first + p);
      if (fs::exists(frag) && !CaptureIntact(o.out, frag)) {
        // A file of the capture was deleted or damaged: the capture is made again (the same
        // bytes: everything is a function of the seed and the capture number).
        fs::remove(frag);
        ++result.repaired;
      }
      missing += !fs::exists(frag);
    }
    result.skipped += n - missing;
    todo += missing;
    if (missing > 0) episodes.push_back(e);
  }

  ProgressBar bar(todo, o.quiet);
  int done = 0;
  const int jobs = std::max(1, std::min<int>(o.jobs, static_cast<int>(episodes.size())));
  if (jobs <= 1) {
    if (!episodes.empty()) RunWorker(o, episodes, [&] { bar.Update(++done); });
  } else {
    // Worker processes, as in the bench: each has its own GL context and Bullet worlds.
    // Each finished capture is one byte on the pipe, which drives the progress bar.
    int fds[2];
    if (pipe(fds) != 0) throw std::runtime_error("pipe failed");
    std::vector<pid_t> pids;
    for (int w = 0; w < jobs; ++w) {
      std::vector<int> mine;
      for (size_t i = static_cast<size_t>(w); i < episodes.size(); i += jobs)
        mine.push_back(episodes[i]);
      std::fflush(nullptr);
      const pid_t pid = fork();
      if (pid < 0) throw std::runtime_error("fork failed");
      if (pid == 0) {
        ::close(fds[0]);
        int rc = 0;
        try {
          RunWorker(o, mine, [fd = fds[1]] {
            const char b = 1;
            [[maybe_unused]] const ssize_t n = ::write(fd, &b, 1);
          });
        } catch (const std::exception& e) {
          std::fprintf(stderr, "error: generate worker %d: %s\n", w, e.what());
          rc = 1;
        }
        std::fflush(nullptr);
        _exit(rc);
      }
      pids.push_back(pid);
    }
    ::close(fds[1]);
    int failed = 0;
    for (;;) {
      pollfd pfd{fds[0], POLLIN, 0};
      if (poll(&pfd, 1, 500) > 0) {
        char buf[256];
        const ssize_t n = ::read(fds[0], buf, sizeof buf);
        if (n <= 0) break;  // every worker closed its end
        done += static_cast<int>(n);
        bar.Update(done);
      }
    }
    ::close(fds[0]);
    for (pid_t pid : pids) {
      int status = 0;
      waitpid(pid, &status, 0);
      if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) ++failed;
    }
    if (failed) throw std::runtime_error(std::to_string(failed) + " generate worker(s) failed");
  }
  bar.Done();
  result.done_now = done;
  if (o.num_shards == 1) {
    MergeDataset({o.out}, o.out, o.quiet);
    result.merged = true;
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace simip::sim
