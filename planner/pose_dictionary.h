#pragma once

#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/view.h"
#include "planner/scene.h"

namespace simip::planner {

/// One dictionary entry: an object seen unoccluded in one pose (top view, object centred).
struct PoseEntry {
  std::string name;
  ObjectClass cls = ObjectClass::kNone;
  bool vertical = false;
  Appearance appearance;  ///< depth is the object standing on the table
  /// Top-left pixel of the patch in the view it was seen in (-1: unknown); with the depth it
  /// gives the entry's 3-D surface model.
  cv::Point tl{-1, -1};
  /// The entry's 3-D surface model (resting on the table), built on load/add; may be null.
  std::shared_ptr<const SurfaceModel> model;
};

/// The paper's pose dictionary: (object name, pose) → RGB, mask and affordance patches. A flip
/// swaps an object's layer for the entry of its other pose.
class PoseDictionary {
 public:
  /// Adds the object `object_id` of `view` if it is seen unoccluded (visible px ≥ 0.98 ×
  /// amodal px) and its (name, pose) is not in the dictionary yet. Returns whether it was
  /// added.
  bool AddObservation(const View& view, int object_id, const std::string& name, ObjectClass cls,
                      bool vertical);
  /// Adds or replaces an entry.
  void Put(PoseEntry entry);
  const PoseEntry* Find(const std::string& name, bool vertical) const;
  size_t size() const { return entries_.size(); }
  std::vector<const PoseEntry*> Entries() const;

  /// Writes `dir/posedict.json` and one set of PNGs per entry, atomically.
  void Save(const std::string& dir) const;
  /// Loads a dictionary saved by Save(). Throws InputError (`posedict.json:line: field: what`)
  /// on a missing/malformed index or a missing/unreadable/mis-sized image.
  static PoseDictionary Load(const std::string& dir);

 private:
  std::map<std::pair<std::string, bool>, PoseEntry> entries_;
};

}  // namespace simip::planner
