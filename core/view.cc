#include "core/view.h"

namespace simip {

const char* ClassName(ObjectClass c) {
  switch (c) {
    case ObjectClass::kNone:
      return "none";
    case ObjectClass::kCan:
      return "can";
    case ObjectClass::kCup:
      return "cup";
    case ObjectClass::kPlate:
      return "plate";
    case ObjectClass::kBowl:
      return "bowl";
    case ObjectClass::kApple:
      return "apple";
    case ObjectClass::kCuboid:
      return "cuboid";
    case ObjectClass::kBox:
      return "box";
  }
  return "none";
}

ObjectClass ClassFromName(const std::string& name) {
  for (int i = 1; i < kNumClasses; ++i) {
    auto c = static_cast<ObjectClass>(i);
    if (name == ClassName(c)) return c;
  }
  return ObjectClass::kNone;
}

}  // namespace simip
