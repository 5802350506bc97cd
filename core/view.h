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

/// Object classes; 0 is background. Values are written into class.png. Ids 1…7 are the
/// built-in classes; a user's asset may name any other class, which gets the next free id
/// (8, 9, …) in the order it is first named in the process (RegisterClass), so the same
/// inputs give the same ids. labels.json's `classes` and the COCO categories say what each id
/// means; readers go by the names.
enum class ObjectClass : uint8_t {
  kNone = 0,
  kCan = 1,
  kCup = 2,
  kPlate = 3,
  kBowl = 4,
  kApple = 5,
  kCuboid = 6,
  kBox = 7,
  /// What learned perception reports for an object whose class its weights cannot tell.
  kUnknown = 255,
};
/// The built-in ids are 1 … kNumClasses - 1.
constexpr int kNumClasses = 8;
/// At most this many classes in all (ids 1…254).
constexpr int kMaxClassId = 254;
/// "can", …, a registered class's name, "unknown" (kUnknown), "none" for an unused id.
const char* ClassName(ObjectClass c);
/// Parses a class name ("can", …, or a registered one); returns kNone if unknown.
ObjectClass ClassFromName(const std::string& name);
/// A class name's id: a built-in or registered one, else the next free id. Throws InputError
/// (field "class") for a name that is not lower-case letters, digits and '_' (1 to 32, starting
/// with a letter), for "none" and "unknown", and beyond kMaxClassId classes.
ObjectClass RegisterClass(const std::string& name);
/// One past the largest id in use (kNumClasses when no user class is registered).
int ClassIdEnd();
/// Whether `c` is the class `distractor`: objects that are not part of the task (labelled like
/// any other, never packed by the planner, never judged).
bool IsDistractor(ObjectClass c);
/// Whether `c` is one of the built-in classes (1…7).
inline bool IsBuiltInClass(ObjectClass c) {
  return c != ObjectClass::kNone && static_cast<int>(c) < kNumClasses;
}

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
  /// On request (RenderFlags): CV_16UC3, the surface normal n in the camera frame (x right,
  /// y down, z forward) as 65535 (n + 1) / 2, channels in x, y, z order; 0 where nothing is.
  cv::Mat normals;
  /// On request: CV_16UC3, object coordinates normalised by the object's bounding box (NOCS:
  /// its centre 0.5, its diagonal 1) as 65535 v, x, y, z order; 0 off objects.
  cv::Mat nocs;
};

}  // namespace simip
