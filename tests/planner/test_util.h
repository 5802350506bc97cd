#pragma once

#include "core/labels.h"
#include "planner/observation.h"
#include "planner/perception.h"
#include "planner/pose_dictionary.h"
#include "planner/search.h"
#include "synthetic_scene.h"

namespace simip::planner::testing {

/// The oracle's observation of a synthetic view: every label channel, and names from
/// `labels` when given (never poses).
inline Observation Obs(const View& v, const SceneLabels* labels) {
  Identity id;
  if (labels) {
    for (const ObjectLabel& o : labels->objects) {
      if (o.cls == ObjectClass::kBox) {
        id.box = o.name;
      } else {
        id.objects[o.id] = o.name;
      }
    }
    for (const CompartmentLabel& c : labels->compartments) id.compartments[c.part] = c.name;
  }
  return Observe(v, kOracleChannels, id);
}

/// The synthetic scenes are drawn orthographically (flat shapes at one depth each), so the
/// perspective-aware surface models do not apply to them: these tests use the paper's flat
/// layers. The surface models are tested on real renders in tests/loop.
inline PerceptionOptions FlatPerception() {
  PerceptionOptions o;
  o.perspective = false;
  return o;
}

inline SynthObject Apple(cv::Point2d c) {
  SynthObject o;
  o.name = "red_apple";
  o.cls = ObjectClass::kApple;
  o.shape = Shape::kDisc;
  o.centre = c;
  o.radius = 28;
  o.color = cv::Scalar(30, 30, 200);
  return o;
}

inline SynthObject Cup(cv::Point2d c, std::string name = "yellow_cup") {
  SynthObject o;
  o.name = std::move(name);
  o.cls = ObjectClass::kCup;
  o.shape = Shape::kContainer;
  o.centre = c;
  o.radius = 45;
  o.hole_radius = 37;
  o.color = cv::Scalar(40, 200, 230);
  o.height_m = 0.09;
  return o;
}

inline SynthObject Can(cv::Point2d c) {
  SynthObject o = Cup(c, "black_can");
  o.cls = ObjectClass::kCan;
  o.radius = 40;
  o.hole_radius = 33;
  o.color = cv::Scalar(30, 30, 30);
  return o;
}

inline SynthObject Plate(cv::Point2d c) {
  SynthObject o;
  o.name = "blue_plate";
  o.cls = ObjectClass::kPlate;
  o.shape = Shape::kPlate;
  o.centre = c;
  o.radius = 70;
  o.color = cv::Scalar(200, 120, 40);
  o.height_m = 0.02;
  return o;
}

inline SynthObject Cuboid(cv::Point2d c, double angle, bool vertical = false) {
  SynthObject o;
  o.name = "blue_cuboid";
  o.cls = ObjectClass::kCuboid;
  o.shape = Shape::kRect;
  o.centre = c;
  o.size = vertical ? cv::Size2d(45, 45) : cv::Size2d(150, 45);
  o.angle_deg = angle;
  o.vertical = vertical;
  o.color = cv::Scalar(180, 60, 20);
  return o;
}

/// Apple, cup and cuboid outside the default box.
inline SynthScene EasyScene() {
  SynthScene s = DefaultBoxScene();
  s.objects = {Apple({620, 180}), Cup({780, 180}), Cuboid({700, 500}, 30)};
  return s;
}

/// Five objects for five compartments: the plate needs a large one, the cuboid fits the narrow
/// one only rotated.
inline SynthScene HardScene() {
  SynthScene s = DefaultBoxScene();
  s.objects = {Apple({600, 160}), Cup({760, 170}), Plate({880, 560}), Cuboid({640, 420}, 30),
               Can({600, 650})};
  return s;
}

/// Everything already inside the box.
inline SynthScene PackedScene() {
  SynthScene s = DefaultBoxScene();
  s.objects = {Apple({187, 212}), Cup({392, 212}), Cuboid({187, 387}, 0)};
  return s;
}

inline ParsedScene Parse(const SynthScene& s, bool completion = true,
                         const PoseDictionary* dict = nullptr) {
  SceneLabels labels;
  const View v = RenderSynthetic(s, &labels);
  PerceptionOptions o = FlatPerception();
  o.completion = completion;
  o.dictionary = dict;
  return OraclePerception(o).Parse(Obs(v, &labels));
}

/// Dictionary of every object of the test set, each rendered alone, horizontal and (cuboid)
/// vertical.
inline PoseDictionary TestDictionary(int width = 1024) {
  PoseDictionary dict;
  std::vector<SynthObject> all = {Apple({500, 400}),     Cup({500, 400}),
                                  Can({500, 400}),       Plate({500, 400}),
                                  Cuboid({500, 400}, 0), Cuboid({500, 400}, 0, true)};
  for (const SynthObject& o : all) {
    SynthScene s;
    s.width = width;
    s.height = width * 3 / 4;
    s.with_box = false;
    s.objects = {o};
    SceneLabels labels;
    const View v = RenderSynthetic(s, &labels);
    const ObjectLabel& l = labels.objects.front();
    dict.AddObservation(v, l.id, l.name, l.cls, l.vertical);
  }
  return dict;
}

}  // namespace simip::planner::testing
