#include "planner/learned/dataset.h"

#include <filesystem>
#include <map>
#include <opencv2/imgcodecs.hpp>

#include "core/errors.h"
#include "core/image_codecs.h"
#include "core/io.h"
#include "core/labels.h"

namespace simip::planner::learned {

std::vector<DatasetImage> LoadDataset(const std::string& dir, const std::string& split) {
  const std::string file = dir + "/annotations.json";
  if (!std::filesystem::exists(file)) {
    throw InputError(file, 0, "", "dataset annotations missing (make one with `simip generate`)");
  }
  Json j;
  try {
    j = Json::parse(ReadFile(file));
  } catch (const Json::exception& e) {
    throw InputError(file, 0, "", std::string("malformed JSON: ") + e.what());
  }
  std::vector<DatasetImage> out;
  try {
    // The dataset's category ids as this process numbers their classes (a user's classes may
    // have other ids here than where the dataset was made).
    std::map<int, ObjectClass> category;
    if (j.contains("categories")) {
      for (const auto& jc : j.at("categories")) {
        const std::string name = jc.at("name").get<std::string>();
        try {
          category[jc.at("id").get<int>()] = RegisterClass(name);
        } catch (const InputError& e) {
          throw InputError(file, 0, "categories", e.problems().front().what);
        }
      }
    }
    std::map<int, size_t> index;
    for (const auto& ji : j.at("images")) {
      const std::string s = ji.value("split", "");
      if (!split.empty() && s != split) continue;
      if (ji.value("camera", "top") != "top") continue;
      DatasetImage im;
      im.image_id = ji.at("id").get<int>();
      im.split = s;
      im.rgb = dir + "/" + ji.at("file_name").get<std::string>();
      im.instance = dir + "/" + ji.at("instance_file").get<std::string>();
      im.class_id = dir + "/" + ji.at("class_file").get<std::string>();
      im.affordance = dir + "/" + ji.at("affordance_file").get<std::string>();
      im.depth = dir + "/" + ji.at("depth_file").get<std::string>();
      im.camera = CameraFromJson(ji.at("camera_model"));
      im.camera.name = "top";
      if (ji.contains("ipm_rgb_file"))
        im.ipm_rgb = dir + "/" + ji.at("ipm_rgb_file").get<std::string>();
      if (ji.contains("ipm_side_files")) {
        for (const auto& f : ji.at("ipm_side_files"))
          im.ipm_sides.push_back(dir + "/" + f.get<std::string>());
      }
      index[im.image_id] = out.size();
      out.push_back(std::move(im));
    }
    for (const auto& ja : j.at("annotations")) {
      const auto it = index.find(ja.at("image_id").get<int>());
      if (it == index.end()) continue;
      DatasetObject o;
      o.object_id = ja.at("object_id").get<int>();
      const int cat = ja.at("category_id").get<int>();
      const auto c = category.find(cat);
      if (!j.contains("categories") && cat >= 1 && cat < kNumClasses) {
        o.cls = static_cast<ObjectClass>(cat);  // the built-in ids
      } else if (c == category.end()) {
        throw InputError(file, 0, "annotations",
                         "category_id " + std::to_string(cat) + " is not among the categories");
      } else {
        o.cls = c->second;
      }
      const auto& b = ja.at("bbox");
      o.bbox =
          cv::Rect(b.at(0).get<int>(), b.at(1).get<int>(), b.at(2).get<int>(), b.at(3).get<int>());
      o.vertical = ja.value("lying", "horizontal") == "vertical";
      o.name = ja.value("name", "");
      if (ja.contains("amodal_file") && ja.contains("occluder_free_file")) {
        o.amodal = dir + "/" + ja.at("amodal_file").get<std::string>();
        o.occluder_free = dir + "/" + ja.at("occluder_free_file").get<std::string>();
      }
      if (o.bbox.area() <= 0) continue;
      out[it->second].objects.push_back(std::move(o));
    }
  } catch (const Json::exception& e) {
    throw InputError(file, 0, "", std::string("not a simip COCO dataset: ") + e.what());
  }
  if (out.empty()) {
    throw InputError(file, 0, "", "no top-view images in split '" + split + "'");
  }
  return out;
}

cv::Mat ReadImage(const std::string& path, int expected_type) {
  cv::Mat m = ReadImageFile(path, cv::IMREAD_UNCHANGED);
  if (m.empty()) throw InputError(path, 0, "", "missing or unreadable image");
  if (m.type() != expected_type) throw InputError(path, 0, "", "unexpected image type");
  return m;
}

}  // namespace simip::planner::learned
