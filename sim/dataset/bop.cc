#include "sim/dataset/bop.h"

#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "core/errors.h"
#include "sim/assets/convex.h"
#include "sim/render/mesh.h"

namespace simip::sim {
namespace {

static_assert(std::endian::native == std::endian::little, "PLY models are written as in memory");

// DrawablesFromState leaves out what fell off the table (z < −0.5 m): it is in no image.
constexpr double kNotDrawnBelowZ = -0.5;

std::string Id6(int id) {
  char b[16];
  std::snprintf(b, sizeof b, "%06d", id);
  return b;
}

std::string SceneDir(const std::string& split, int scene_id) {
  std::string d = "bop/";
  d += split;
  d += '/';
  d += Id6(scene_id);
  return d;
}

/// `v` as Python's json.dumps(v, sort_keys=True) writes it.
void PyDump(const Json& v, std::string& s) {
  if (v.is_object()) {
    std::vector<std::pair<std::string, const Json*>> items;
    for (const auto& [k, x] : v.items()) items.push_back({k, &x});
    std::sort(items.begin(), items.end());
    s += '{';
    for (size_t i = 0; i < items.size(); ++i) {
      if (i) s += ", ";
      s += Json(items[i].first).dump();
      s += ": ";
      PyDump(*items[i].second, s);
    }
    s += '}';
  } else if (v.is_array()) {
    s += '[';
    for (size_t i = 0; i < v.size(); ++i) {
      if (i) s += ", ";
      PyDump(v[i], s);
    }
    s += ']';
  } else {
    s += v.dump();
  }
}

/// A dict as bop_toolkit's inout.save_json writes it: one item a line, in the given order (it
/// sorts the keys: numerically for image and object ids).
std::string SaveJson(const std::vector<std::pair<std::string, Json>>& items) {
  std::string s = "{\n";
  for (size_t i = 0; i < items.size(); ++i) {
    s += "  ";
    s += Json(items[i].first).dump();
    s += ": ";
    PyDump(items[i].second, s);
    if (i + 1 < items.size()) s += ',';
    s += '\n';
  }
  s += '}';
  return s;
}

std::vector<std::pair<std::string, Json>> ById(const std::map<int, Json>& m) {
  std::vector<std::pair<std::string, Json>> items;
  for (const auto& [id, v] : m) items.push_back({std::to_string(id), v});
  return items;
}

Json RowMajor(const Eigen::Matrix3d& m) {
  Json j = Json::array();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) j.push_back(m(r, c));
  }
  return j;
}

Json Millimetres(const Eigen::Vector3d& t_m) {
  return Json::array({1000.0 * t_m.x(), 1000.0 * t_m.y(), 1000.0 * t_m.z()});
}

/// bop_toolkit's calc_2d_bbox of the set pixels: [x, y, x_max − x, y_max − y]; -1s if none.
Json Bbox(const cv::Mat& mask) {
  if (cv::countNonZero(mask) == 0) return Json::array({-1, -1, -1, -1});
  const cv::Rect r = cv::boundingRect(mask);
  return Json::array({r.x, r.y, r.width - 1, r.height - 1});
}

/// PLY as bop_toolkit's load_ply reads it: binary little-endian, vertex x y z nx ny nz red
/// green blue, face vertex_indices. Positions in mm; colours as the renderer shows them
/// (the square root of the linear colour).
std::string PlyBytes(const std::string& asset, const Mesh& m) {
  std::string s = "ply\nformat binary_little_endian 1.0\ncomment simip asset ";
  s += asset;
  s += ", object frame, mm\nelement vertex ";
  s += std::to_string(m.vertices.size());
  s += "\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\n"
       "property float ny\nproperty float nz\nproperty uchar red\nproperty uchar green\n"
       "property uchar blue\nelement face ";
  s += std::to_string(m.triangles());
  s += "\nproperty list uchar int vertex_indices\nend_header\n";
  const auto put = [&s](const void* p, size_t n) { s.append(static_cast<const char*>(p), n); };
  for (const MeshVertex& v : m.vertices) {
    const float p_mm[3] = {1000.0f * v.p[0], 1000.0f * v.p[1], 1000.0f * v.p[2]};
    put(p_mm, sizeof p_mm);
    put(v.n, sizeof v.n);
    for (float c : v.c) {
      const auto u8 =
          static_cast<uint8_t>(std::lround(255.0 * std::sqrt(std::clamp(c, 0.0f, 1.0f))));
      put(&u8, 1);
    }
  }
  for (size_t t = 0; t < m.triangles(); ++t) {
    const uint8_t n = 3;
    put(&n, 1);
    for (int k = 0; k < 3; ++k) {
      const auto i = static_cast<int32_t>(m.indices[3 * t + k]);
      put(&i, sizeof i);
    }
  }
  return s;
}

/// models_info.json's entry: the bounding box and the diameter (the largest distance between
/// two vertices, found among the hull's) of the vertices as the PLY stores them, mm.
Json ModelInfo(const Mesh& m) {
  std::vector<Eigen::Vector3d> p;
  p.reserve(m.vertices.size());
  for (const MeshVertex& v : m.vertices) {
    p.emplace_back(1000.0f * v.p[0], 1000.0f * v.p[1], 1000.0f * v.p[2]);
  }
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  if (!p.empty()) lo = hi = p[0];
  for (const auto& q : p) {
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  const std::vector<Eigen::Vector3d> hull = HullOf(p).points;
  double d2 = 0;
  for (size_t i = 0; i < hull.size(); ++i) {
    for (size_t k = i + 1; k < hull.size(); ++k)
      d2 = std::max(d2, (hull[i] - hull[k]).squaredNorm());
  }
  const Eigen::Vector3d size = hi - lo;
  return {{"diameter", std::sqrt(d2)}, {"min_x", lo.x()},    {"min_y", lo.y()},   {"min_z", lo.z()},
          {"size_x", size.x()},        {"size_y", size.y()}, {"size_z", size.z()}};
}

std::string ModelFile(int obj_id) { return "bop/models/obj_" + Id6(obj_id) + ".ply"; }

}  // namespace

std::map<std::string, int> BopObjectIds(const AssetCatalogue& catalogue) {
  std::map<std::string, int> ids;
  int next = 1;
  for (const auto& [name, asset] : catalogue.all()) ids[name] = next++;
  return ids;
}

void WriteBopModels(const std::string& out, const AssetCatalogue& catalogue) {
  std::map<int, Json> info, names;
  for (const auto& [name, id] : BopObjectIds(catalogue)) {
    const Mesh m = BuildAssetMesh(catalogue.Get(name));
    WriteFileAtomic(out + "/" + ModelFile(id), PlyBytes(name, m));
    info[id] = ModelInfo(m);
    names[id] = name;
  }
  WriteFileAtomic(out + "/bop/models/models_info.json", SaveJson(ById(info)));
  WriteFileAtomic(out + "/bop/models/obj_names.json", SaveJson(ById(names)));
}

std::vector<BopFile> BopDatasetFiles(const std::vector<std::string>& dirs, const Camera& top) {
  const std::string names_rel = "bop/models/obj_names.json";
  const std::string names_path = dirs.at(0) + "/" + names_rel;
  const std::string names = ReadFile(names_path);
  for (const std::string& d : dirs) {
    if (ReadFile(d + "/" + names_rel) != names) {
      throw InputError(d + "/" + names_rel, 0, "",
                       "the BOP models differ from " + names_path + " (other --assets?)");
    }
  }
  std::vector<int> ids;
  try {
    const Json j = Json::parse(names);
    for (const auto& [id, name] : j.items()) ids.push_back(std::stoi(id));
  } catch (const std::exception& e) {  // (Json::exception, std::stoi's)
    throw InputError(names_path, 0, "", std::string("malformed: ") + e.what());
  }
  std::vector<BopFile> files;
  for (int id : ids) files.push_back({ModelFile(id), ReadFile(dirs[0] + "/" + ModelFile(id))});
  files.push_back(
      {"bop/models/models_info.json", ReadFile(dirs[0] + "/bop/models/models_info.json")});
  files.push_back({names_rel, names});
  files.push_back({"bop/camera.json", SaveJson({{"cx", top.K(0, 2)},
                                                {"cy", top.K(1, 2)},
                                                {"depth_scale", kBopDepthScale},
                                                {"fx", top.K(0, 0)},
                                                {"fy", top.K(1, 1)},
                                                {"height", top.height},
                                                {"width", top.width}})});
  return files;
}

BopView MakeBopView(const View& view, const cv::Mat& depth_m, const SceneLabels& labels,
                    const std::map<std::string, int>& obj_ids, const std::string& split,
                    int scene_id, int im_id) {
  BopView out;
  const std::string dir = SceneDir(split, scene_id) + "/";
  const std::string im = Id6(im_id);
  cv::Mat depth;
  depth_m.convertTo(depth, CV_16UC1, 1000.0 / kBopDepthScale);
  out.pngs.push_back({dir + "rgb/" + im + ".png", view.rgb});
  out.pngs.push_back({dir + "depth/" + im + ".png", depth});

  const Eigen::Isometry3d X_CW = view.camera.X_WC.inverse();
  Json& e = out.entry;
  e["im_id"] = im_id;
  e["scene_camera"] = {{"cam_K", RowMajor(view.camera.K)},
                       {"cam_R_w2c", RowMajor(X_CW.linear())},
                       {"cam_t_w2c", Millimetres(X_CW.translation())},
                       {"depth_scale", kBopDepthScale}};
  Json gts = Json::array(), infos = Json::array();
  const cv::Mat valid = depth > 0;
  for (const ObjectLabel& o : labels.objects) {
    if (o.X_WO.translation().z() < kNotDrawnBelowZ) continue;
    const Eigen::Isometry3d X_CO = X_CW * o.X_WO;
    gts.push_back({{"obj_id", obj_ids.at(o.asset)},
                   {"cam_R_m2c", RowMajor(X_CO.linear())},
                   {"cam_t_m2c", Millimetres(X_CO.translation())}});
    const cv::Mat visib = view.instance == o.id;
    const auto amodal = view.amodal.find(o.id);
    const cv::Mat mask = amodal != view.amodal.end() ? amodal->second : visib;
    const int all = cv::countNonZero(mask), visible = cv::countNonZero(visib);
    infos.push_back({{"bbox_obj", Bbox(mask)},
                     {"bbox_visib", Bbox(visib)},
                     {"px_count_all", all},
                     {"px_count_valid", cv::countNonZero(mask & valid)},
                     {"px_count_visib", visible},
                     {"visib_fract", all > 0 ? static_cast<double>(visible) / all : 0.0}});
    const std::string name = im + "_" + Id6(static_cast<int>(gts.size()) - 1) + ".png";
    out.pngs.push_back({dir + "mask/" + name, mask});
    out.pngs.push_back({dir + "mask_visib/" + name, visib});
  }
  e["scene_gt"] = gts;
  e["scene_gt_info"] = infos;
  return out;
}

std::optional<int> BopSceneOf(const std::string& rel) {
  // bop/<split>/<6 digits>/…
  if (rel.rfind("bop/", 0) != 0) return std::nullopt;
  const size_t b = rel.find('/', 4);
  if (b == std::string::npos || rel.size() < b + 8 || rel[b + 7] != '/') return std::nullopt;
  const std::string scene = rel.substr(b + 1, 6);
  if (!std::all_of(scene.begin(), scene.end(), ::isdigit)) return std::nullopt;
  return std::stoi(scene);
}

std::vector<BopFile> BopSceneFiles(const std::string& split, int scene_id,
                                   const std::vector<Json>& entries) {
  std::vector<BopFile> files;
  const std::string dir = SceneDir(split, scene_id) + "/";
  for (const char* key : {"scene_camera", "scene_gt", "scene_gt_info"}) {
    std::map<int, Json> by_image;
    for (const Json& e : entries) by_image[e.at("im_id").get<int>()] = e.at(key);
    files.push_back({dir + key + ".json", SaveJson(ById(by_image))});
  }
  return files;
}

}  // namespace simip::sim
