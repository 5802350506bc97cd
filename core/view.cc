#include "core/view.h"

#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "core/errors.h"

namespace simip {
namespace {

const char* const kBuiltIn[kNumClasses] = {"none", "can",   "cup",    "plate",
                                           "bowl", "apple", "cuboid", "box"};

// The user classes, id kNumClasses + index. Names are never removed, so the pointers that
// ClassName hands out stay valid.
struct Registry {
  std::mutex mu;
  std::vector<std::unique_ptr<std::string>> names;
};
Registry& Classes() {
  static Registry* r = new Registry;  // never destroyed: ClassName may run at exit
  return *r;
}

bool ValidName(const std::string& n) {
  if (n.empty() || n.size() > 32 || n[0] < 'a' || n[0] > 'z') return false;
  for (char c : n) {
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return false;
  }
  return true;
}

// A built-in or registered class's id, kNone if `name` is neither; `r.mu` held.
ObjectClass FindLocked(const Registry& r, const std::string& name) {
  for (int i = 1; i < kNumClasses; ++i) {
    if (name == kBuiltIn[i]) return static_cast<ObjectClass>(i);
  }
  for (size_t i = 0; i < r.names.size(); ++i) {
    if (*r.names[i] == name) return static_cast<ObjectClass>(kNumClasses + i);
  }
  return ObjectClass::kNone;
}

}  // namespace

const char* ClassName(ObjectClass c) {
  const int id = static_cast<int>(c);
  if (id < kNumClasses) return kBuiltIn[id];
  if (c == ObjectClass::kUnknown) return "unknown";
  Registry& r = Classes();
  std::lock_guard<std::mutex> lock(r.mu);
  const size_t i = static_cast<size_t>(id - kNumClasses);
  return i < r.names.size() ? r.names[i]->c_str() : "none";
}

ObjectClass ClassFromName(const std::string& name) {
  if (name == "unknown") return ObjectClass::kUnknown;
  Registry& r = Classes();
  std::lock_guard<std::mutex> lock(r.mu);
  return FindLocked(r, name);
}

ObjectClass RegisterClass(const std::string& name) {
  if (name == "none" || name == "unknown" || !ValidName(name)) {
    throw InputError("", 0, "class",
                     "\"" + name +
                         "\" is not a class name (lower-case letters, digits and '_', 1 to 32, "
                         "starting with a letter; not \"none\" or \"unknown\")");
  }
  Registry& r = Classes();
  std::lock_guard<std::mutex> lock(r.mu);
  if (const ObjectClass known = FindLocked(r, name); known != ObjectClass::kNone) return known;
  if (kNumClasses + static_cast<int>(r.names.size()) > kMaxClassId) {
    throw InputError("", 0, "class",
                     "more than " + std::to_string(kMaxClassId) + " classes (\"" + name + "\")");
  }
  r.names.push_back(std::make_unique<std::string>(name));
  return static_cast<ObjectClass>(kNumClasses + r.names.size() - 1);
}

int ClassIdEnd() {
  Registry& r = Classes();
  std::lock_guard<std::mutex> lock(r.mu);
  return kNumClasses + static_cast<int>(r.names.size());
}

bool IsDistractor(ObjectClass c) {
  // (The planner asks this of every layer of every imagined scene: the built-in classes
  // answer without the registry.)
  if (static_cast<int>(c) < kNumClasses || c == ObjectClass::kUnknown) return false;
  return std::strcmp(ClassName(c), "distractor") == 0;
}

}  // namespace simip
