#include "planner/observation.h"

namespace simip::planner {

Observation Observe(const View& view, unsigned channels, const Identity& identity) {
  Observation o;
  o.channels = channels;
  o.view.camera = view.camera;
  o.view.rgb = view.rgb;
  if (channels & kChannelDepth) o.view.depth = view.depth;
  if (channels & kChannelInstance) o.view.instance = view.instance;
  if (channels & kChannelClass) o.view.class_id = view.class_id;
  if (channels & kChannelAffordance) o.view.affordance = view.affordance;
  if (channels & kChannelPart) o.view.part = view.part;
  if (channels & kChannelAmodal) o.view.amodal = view.amodal;
  if (channels & kChannelNames) o.identity = identity;
  return o;
}

}  // namespace simip::planner
