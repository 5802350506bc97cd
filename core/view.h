#pragma once

#include <cstdint>
#include <map>
#include <opencv2/core.hpp>
#include <string>

#include "core/camera.h"

namespace simip {

/// Affordance bits of docs/outputs.md (paper Table I).
enum AffordanceBit : uint8_t {
  kGrasp = 1,
  kPlaceOn = 2,
  kObstruct = 4,
  kHole = 8,
};

/// Object classes; 0 is background. Values are written into class.png.
enum class ObjectClass : uint8_t {
  kNone = 0,
  kCan = 1,
  kCup = 2,
  kPlate = 3,
  kBowl = 4,
  kApple = 5,
  kCuboid = 6,
  kBox = 7,
};
constexpr int kNumClasses = 8;
const char* ClassName(ObjectClass c);
/// Parses a class name ("can", …); returns kNone if unknown.
ObjectClass ClassFromName(const std::string& name);

/// One rendered camera view with exact ground truth. All images are `camera.height` rows by
/// `camera.width` columns, row 0 at the top.
struct View {
  Camera camera;
  cv::Mat rgb;         ///< CV_8UC3, BGR order (OpenCV)
  cv::Mat depth;       ///< CV_32FC1, metres along the optical axis; 0 where nothing was hit
  cv::Mat instance;    ///< CV_16UC1, object id, 0 = none
  cv::Mat class_id;    ///< CV_8UC1, ObjectClass
  cv::Mat affordance;  ///< CV_8UC1, AffordanceBit mask of the visible surface
  cv::Mat part;        ///< CV_8UC1, compartment number (1…n) on box floors, else 0
  std::map<int, cv::Mat> amodal;  ///< object id → CV_8UC1 mask (255) of the whole object
};

}  // namespace simip
