#include "core/labels.h"

#include "core/errors.h"

namespace simip {

Json MatToJson(const Eigen::MatrixXd& m) {
  Json rows = Json::array();
  for (int r = 0; r < m.rows(); ++r) {
    Json row = Json::array();
    for (int c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

Eigen::MatrixXd MatFromJson(const Json& j, int rows, int cols) {
  Eigen::MatrixXd m(rows, cols);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) m(r, c) = j.at(r).at(c).get<double>();
  }
  return m;
}

const ObjectLabel* SceneLabels::FindById(int id) const {
  for (const auto& o : objects) {
    if (o.id == id) return &o;
  }
  return nullptr;
}

const ObjectLabel* SceneLabels::FindByName(const std::string& name) const {
  for (const auto& o : objects) {
    if (o.name == name) return &o;
  }
  return nullptr;
}

Json CameraToJson(const Camera& c) {
  Json j;
  j["width"] = c.width;
  j["height"] = c.height;
  j["K"] = MatToJson(c.K);
  j["X_WC"] = MatToJson(c.X_WC.matrix());
  j["near_m"] = c.near_m;
  j["far_m"] = c.far_m;
  return j;
}

Camera CameraFromJson(const Json& j) {
  Camera c;
  c.width = j.at("width").get<int>();
  c.height = j.at("height").get<int>();
  c.K = MatFromJson(j.at("K"), 3, 3);
  c.X_WC.matrix() = MatFromJson(j.at("X_WC"), 4, 4);
  if (j.contains("near_m")) c.near_m = j.at("near_m").get<double>();
  if (j.contains("far_m")) c.far_m = j.at("far_m").get<double>();
  return c;
}

Json LabelsToJson(const SceneLabels& labels) {
  Json j;
  Json cams = Json::object();
  for (const auto& c : labels.cameras) cams[c.name] = CameraToJson(c);
  j["cameras"] = cams;
  // What the ids of class.png mean (COCO's categories follow the same ids).
  Json classes = Json::object();
  for (int c = 1; c < ClassIdEnd(); ++c)
    classes[std::to_string(c)] = ClassName(static_cast<ObjectClass>(c));
  j["classes"] = classes;
  Json objs = Json::array();
  for (const auto& o : labels.objects) {
    Json jo;
    jo["id"] = o.id;
    jo["name"] = o.name;
    if (!o.asset.empty()) jo["asset"] = o.asset;
    jo["class"] = ClassName(o.cls);
    jo["lying"] = o.vertical ? "vertical" : "horizontal";
    jo["bbox"] = {o.bbox[0], o.bbox[1], o.bbox[2], o.bbox[3]};
    jo["visible_px"] = o.visible_px;
    jo["X_WO"] = MatToJson(o.X_WO.matrix());
    jo["inside_box"] = o.inside_box;
    jo["container"] = o.container;
    objs.push_back(jo);
  }
  j["objects"] = objs;
  Json comps = Json::array();
  for (const auto& c : labels.compartments) comps.push_back({{"part", c.part}, {"name", c.name}});
  j["compartments"] = comps;
  return j;
}

SceneLabels LabelsFromJson(const Json& j, const std::string& file) {
  SceneLabels labels;
  try {
    for (const auto& [name, jc] : j.at("cameras").items()) {
      Camera c = CameraFromJson(jc);
      c.name = name;
      labels.cameras.push_back(c);
    }
    for (const auto& jo : j.at("objects")) {
      ObjectLabel o;
      o.id = jo.at("id").get<int>();
      o.name = jo.at("name").get<std::string>();
      if (jo.contains("asset")) o.asset = jo.at("asset").get<std::string>();
      const std::string cls = jo.at("class").get<std::string>();
      o.cls = ClassFromName(cls);
      if (o.cls == ObjectClass::kNone) o.cls = RegisterClass(cls);  // a user's class
      o.vertical = jo.at("lying").get<std::string>() == "vertical";
      for (int i = 0; i < 4; ++i) o.bbox[i] = jo.at("bbox").at(i).get<int>();
      o.visible_px = jo.at("visible_px").get<int>();
      o.X_WO.matrix() = MatFromJson(jo.at("X_WO"), 4, 4);
      o.inside_box = jo.at("inside_box").get<bool>();
      if (jo.contains("container")) o.container = jo.at("container").get<std::string>();
      labels.objects.push_back(o);
    }
    if (j.contains("compartments")) {
      for (const auto& jc : j.at("compartments")) {
        labels.compartments.push_back({jc.at("part").get<int>(), jc.at("name").get<std::string>()});
      }
    }
  } catch (const Json::exception& e) {
    throw InputError(file, 0, "labels", e.what());
  } catch (const InputError& e) {
    throw InputError(file, 0, "labels", e.problems().front().what);
  }
  return labels;
}

}  // namespace simip
