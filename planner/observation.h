#pragma once

#include <map>
#include <string>

#include "core/view.h"

namespace simip::planner {

/// The label channels a perception may declare it reads (bit mask). RGB and the camera model
/// are always part of an observation.
enum ObservationChannel : unsigned {
  kChannelDepth = 1u << 0,
  kChannelInstance = 1u << 1,
  kChannelClass = 1u << 2,
  kChannelAffordance = 1u << 3,
  kChannelPart = 1u << 4,
  kChannelAmodal = 1u << 5,
  /// Object identities: instance id → object name, the box's name, part number → compartment
  /// name. Names only — never a pose, a container or "inside the box".
  kChannelNames = 1u << 6,
};
constexpr unsigned kOracleChannels = kChannelDepth | kChannelInstance | kChannelClass |
                                     kChannelAffordance | kChannelPart | kChannelAmodal |
                                     kChannelNames;

/// Names of what the label images number (the oracle's `names` channel).
struct Identity {
  std::map<int, std::string> objects;  ///< instance id → name ("yellow_cup", "jar_2")
  /// instance id → asset ("jar"), the pose dictionary's key; an object not listed is its name
  std::map<int, std::string> assets;
  std::string box;                          ///< "box_a"
  std::map<int, std::string> compartments;  ///< part number → "box_a/compartment_2"
};

/// Everything the planner may see of the world: the top view's RGB and camera model, and only
/// the label channels its perception declared (the others are empty). There is no field for a
/// pose, a container or `inside_box`: those are the judge's, on the other side of the wall.
struct Observation {
  View view;  ///< rgb + camera always; depth/instance/class/affordance/part/amodal if declared
  Identity identity;  ///< empty unless kChannelNames was declared
  unsigned channels = 0;
  bool has(ObservationChannel c) const { return (channels & c) != 0; }
};

/// An observation of `view` with only the declared `channels` copied (shallow: cv::Mat
/// headers share pixels).
Observation Observe(const View& view, unsigned channels, const Identity& identity = {});

}  // namespace simip::planner
