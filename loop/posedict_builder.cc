#include "loop/posedict_builder.h"

#include <filesystem>
#include <stdexcept>

#include "core/io.h"
#include "core/sha256.h"
#include "sim/physics/world.h"
#include "sim/render/capture.h"

namespace simip::loop {
namespace {

/// What a user asset's entries depend on: its file, its mesh's bytes, the materials and
/// textures read from it, and simip's version (the renderer draws them).
std::string EntryKey(const sim::AssetDef& a) {
  Sha256 h;
  h.Update(std::string("simip-posedict-entry/1;") + SIMIP_VERSION + ";");
  h.Update(Sha256File(a.file) + ";");
  if (a.mesh) {
    h.Update(a.mesh->visual.sha256 + ";");
    for (const sim::MeshMaterial& m : a.mesh->visual.materials) {
      char c[96];
      std::snprintf(c, sizeof c, "%.6g,%.6g,%.6g;", m.color.x(), m.color.y(), m.color.z());
      h.Update(c);
      if (m.texture) {
        h.Update(Sha256Hex(std::string_view(reinterpret_cast<const char*>(m.texture->rgb.data()),
                                            m.texture->rgb.size())) +
                 ";");
      }
    }
  }
  return h.HexDigest();
}

}  // namespace

planner::PoseDictionary BuildPoseDictionary(const sim::AssetCatalogue& catalogue,
                                            sim::Renderer& renderer, double scale,
                                            const std::vector<std::string>& names) {
  planner::PoseDictionary dict;
  const CameraRig rig = CameraRig::Default(scale);
  for (const std::string& name : names.empty() ? catalogue.ObjectNames() : names) {
    const sim::AssetDef& a = catalogue.Get(name);
    for (bool vertical : {false, true}) {
      if (vertical && !a.has_vertical) continue;
      // The box sits at the far +y edge; the object alone near the image centre.
      sim::SceneSpec scene;
      scene.box.asset = catalogue.BoxNames().front();
      scene.box.y = 0.2;
      sim::ObjectSpec o;
      o.name = o.asset = name;
      o.x = 0.0;
      o.y = -0.16;
      o.vertical = vertical;
      scene.objects.push_back(o);
      sim::World world(scene, catalogue);
      world.Settle();
      const sim::Capture c = sim::CaptureState(world.State(), catalogue, renderer, rig, false);
      const ObjectLabel* label = c.labels.FindByName(name);
      if (!label ||
          !dict.AddObservation(c.views[0], label->id, label->name, label->cls, label->vertical)) {
        throw std::runtime_error("pose dictionary: " + name + " not seen unoccluded");
      }
    }
  }
  return dict;
}

std::string PosedictCacheDir() { return CacheDir("posedict"); }

planner::PoseDictionary UserAssetEntries(const sim::AssetCatalogue& catalogue,
                                         const std::string& asset, sim::Renderer& renderer,
                                         bool* built) {
  const sim::AssetDef& a = catalogue.Get(asset);
  const std::string dir = PosedictCacheDir() + "/" + asset + "-" + EntryKey(a).substr(0, 16);
  if (built) *built = false;
  if (std::filesystem::exists(dir + "/posedict.json")) {
    try {
      planner::PoseDictionary cached = planner::PoseDictionary::Load(dir);
      if (cached.Find(asset, false) && (!a.has_vertical || cached.Find(asset, true))) {
        return cached;
      }
    } catch (const std::exception&) {
      // A damaged cache entry is rebuilt below.
    }
  }
  planner::PoseDictionary entries = BuildPoseDictionary(catalogue, renderer, 1.0, {asset});
  MakeDirs(dir);
  entries.Save(dir);
  if (built) *built = true;
  return entries;
}

planner::PoseDictionary WithUserAssetEntries(const planner::PoseDictionary& dict,
                                             const sim::AssetCatalogue& catalogue,
                                             const std::vector<std::string>& assets,
                                             sim::Renderer& renderer) {
  planner::PoseDictionary out = dict;
  for (const std::string& name : assets) {
    const sim::AssetDef* a = catalogue.Find(name);
    if (!a || !a->user || a->is_box() || out.Find(name, false)) continue;
    // (The dictionary is named: a temporary's entries would dangle in the loop.)
    const planner::PoseDictionary entries = UserAssetEntries(catalogue, name, renderer);
    for (const planner::PoseEntry* e : entries.Entries()) out.Put(*e);
  }
  return out;
}

}  // namespace simip::loop
