#include "sim/assets/import.h"

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>

#include "core/errors.h"
#include "core/io.h"
#include "core/view.h"
#include "sim/spec/asset.h"

namespace simip::sim {
namespace {

namespace fs = std::filesystem;

// urdfdom reports through console_bridge; the message becomes part of our error.
class Capture : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR && first.empty()) first = text;
  }
  std::string first;
};

// The 1-based line of the first occurrence of `needle` in `text` (0 if absent).
int LineOf(const std::string& text, const std::string& needle) {
  const size_t at = text.find(needle);
  if (at == std::string::npos) return 0;
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
}

// A URDF mesh filename as a path: package://pkg/rel and file:///abs, relative to the URDF.
fs::path Resolve(const fs::path& urdf_dir, std::string name) {
  if (name.rfind("file://", 0) == 0) return name.substr(7);
  if (name.rfind("package://", 0) == 0) {
    name = name.substr(10);
    const size_t slash = name.find('/');
    const std::string rel = slash == std::string::npos ? name : name.substr(slash + 1);
    // Beside the URDF, or one package level up.
    if (fs::exists(urdf_dir / rel)) return urdf_dir / rel;
    if (fs::exists(urdf_dir.parent_path() / rel)) return urdf_dir.parent_path() / rel;
    return urdf_dir / rel;
  }
  fs::path p(name);
  return p.is_relative() ? urdf_dir / p : p;
}

bool IsIdentity(const urdf::Pose& p) {
  double r, pi, y;
  p.rotation.getRPY(r, pi, y);
  return std::abs(p.position.x) + std::abs(p.position.y) + std::abs(p.position.z) < 1e-12 &&
         std::abs(r) + std::abs(pi) + std::abs(y) < 1e-12;
}

Json OriginJson(const urdf::Pose& p) {
  double r, pi, y;
  p.rotation.getRPY(r, pi, y);
  Json o;
  o["xyz"] = {p.position.x, p.position.y, p.position.z};
  o["rpy"] = {r, pi, y};
  return o;
}

std::string Relative(const fs::path& file, const fs::path& dir) {
  return fs::relative(fs::absolute(file), fs::absolute(dir)).generic_string();
}

// A class from the options or, failing that, from a name that is one ("mug_1" → cup).
std::string ClassFor(const ImportOptions& o, const std::string& name, const std::string& file) {
  if (!o.cls.empty()) {
    if (o.cls == "box") throw InputError("--class", 0, "", "\"box\" is the compartment box's");
    try {
      RegisterClass(o.cls);  // any class of the user's own, if its name is one
    } catch (const InputError& e) {
      throw InputError("--class", 0, "", e.problems().front().what);
    }
    return o.cls;
  }
  for (const char* c : {"can", "cup", "plate", "bowl", "apple", "cuboid"}) {
    if (name.find(c) != std::string::npos) return c;
  }
  if (name.find("mug") != std::string::npos) return "cup";
  throw InputError(file, 0, "",
                   "give --class: can, cup, plate, bowl, apple, cuboid or a class of your own");
}

struct Draft {
  std::string name;
  Json shape;
  std::optional<std::array<double, 3>> color;
  double mass_kg = 0.1;
  std::vector<std::string> notes;
};

Draft FromUrdf(const std::string& file, const ImportOptions& o) {
  const std::string text = ReadFile(file);
  TiXmlDocument xml;
  xml.Parse(text.c_str());
  if (xml.Error()) {
    throw InputError(file, xml.ErrorRow(), "urdf",
                     std::string("not well-formed XML: ") + xml.ErrorDesc());
  }
  Capture capture;
  console_bridge::useOutputHandler(&capture);
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(text);
  console_bridge::restorePreviousOutputHandler();
  if (!model) {
    throw InputError(
        file, LineOf(text, "<robot"), "urdf",
        "urdfdom cannot read it" + (capture.first.empty() ? std::string() : ": " + capture.first));
  }
  if (model->links_.size() != 1) {
    throw InputError(file, LineOf(text, "<link"), "urdf",
                     std::to_string(model->links_.size()) +
                         " links; simip imports single-link objects (no joints)");
  }
  const urdf::LinkConstSharedPtr link = model->getRoot();
  Draft d;
  d.name = model->getName();
  const fs::path dir = fs::path(file).parent_path();
  if (!link->visual || !link->visual->geometry ||
      link->visual->geometry->type != urdf::Geometry::MESH) {
    throw InputError(file, LineOf(text, "<visual"), "urdf",
                     "the link's visual must be a <mesh> (primitives are simip's own assets)");
  }
  if (link->visual_array.size() > 1) {
    throw InputError(file, LineOf(text, "<visual"), "urdf", "one <visual> per link");
  }
  const auto& vm = static_cast<const urdf::Mesh&>(*link->visual->geometry);
  const fs::path visual = Resolve(dir, vm.filename);
  if (!fs::is_regular_file(visual)) {
    throw InputError(file, LineOf(text, vm.filename), "visual",
                     "mesh " + vm.filename + " not found (looked for " + visual.string() + ")");
  }
  if (std::abs(vm.scale.x - vm.scale.y) > 1e-12 || std::abs(vm.scale.x - vm.scale.z) > 1e-12) {
    throw InputError(file, LineOf(text, "scale="), "visual",
                     "non-uniform mesh scale; simip scales meshes uniformly");
  }
  d.shape["type"] = "mesh";
  d.shape["visual"] = Relative(visual, o.out_dir);
  d.shape["scale"] = vm.scale.x;  // URDF meshes are in metres
  d.notes.push_back("visual " + visual.string() + ", scale " + std::to_string(vm.scale.x));
  if (!IsIdentity(link->visual->origin)) d.shape["origin"] = OriginJson(link->visual->origin);
  d.shape["collision"] = "hull";
  if (link->collision && link->collision->geometry) {
    if (link->collision->geometry->type == urdf::Geometry::MESH) {
      const auto& cm = static_cast<const urdf::Mesh&>(*link->collision->geometry);
      const fs::path coll = Resolve(dir, cm.filename);
      if (!fs::is_regular_file(coll)) {
        throw InputError(file, LineOf(text, cm.filename), "collision",
                         "mesh " + cm.filename + " not found (looked for " + coll.string() + ")");
      }
      const urdf::Pose &a = link->collision->origin, &b = link->visual->origin;
      if (std::abs(cm.scale.x - vm.scale.x) > 1e-12 ||
          (a.position.x - b.position.x) * (a.position.x - b.position.x) +
                  (a.position.y - b.position.y) * (a.position.y - b.position.y) +
                  (a.position.z - b.position.z) * (a.position.z - b.position.z) >
              1e-18) {
        throw InputError(file, LineOf(text, "<collision"), "collision",
                         "the collision mesh's scale and origin must equal the visual's");
      }
      d.shape["collision"] = fs::equivalent(coll, visual) ? "hull" : Relative(coll, o.out_dir);
      d.notes.push_back("collision " + coll.string() + " (one convex part per group)");
    } else {
      d.notes.push_back("collision: a primitive; simip uses the visual mesh's hull");
    }
  }
  if (link->inertial && link->inertial->mass > 0) {
    d.mass_kg = link->inertial->mass;
    d.notes.push_back("mass " + std::to_string(d.mass_kg) + " kg");
  }
  if (link->visual->material) {
    const auto& c = link->visual->material->color;
    if (c.r + c.g + c.b > 0) d.color = std::array<double, 3>{c.r, c.g, c.b};
  }
  return d;
}

Draft FromMesh(const std::string& file, const ImportOptions& o) {
  Draft d;
  d.name = fs::path(file).stem().string();
  d.shape["type"] = "mesh";
  d.shape["visual"] = Relative(file, o.out_dir);
  if (o.unit.empty()) throw InputError("--unit", 0, "", "give the mesh's unit: m, cm or mm");
  d.shape["unit"] = o.unit;
  // Closed surfaces are decomposed (cavities kept); open ones get their hull.
  const MeshModel probe = *LoadMeshModel({file,
                                          o.unit == "mm"   ? 0.001
                                          : o.unit == "cm" ? 0.01
                                                           : 1.0,
                                          false,
                                          "hull",
                                          {}});
  d.shape["collision"] = probe.closed ? "decompose" : "hull";
  d.notes.push_back(std::string("surface ") + (probe.closed ? "closed: decompose" : "open: hull"));
  return d;
}

}  // namespace

ImportResult ImportAsset(const std::string& file, const ImportOptions& o) {
  if (o.out_dir.empty()) throw InputError("--out", 0, "", "give the folder to write the asset to");
  if (!fs::is_regular_file(file)) throw InputError(file, 0, "", "no such file");
  std::string ext = fs::path(file).extension().string();
  for (auto& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  MakeDirs(o.out_dir);
  Draft d = ext == ".urdf" ? FromUrdf(file, o) : FromMesh(file, o);
  if (!o.name.empty()) d.name = o.name;
  if (d.name.empty()) d.name = fs::path(file).stem().string();
  if (o.mass_kg > 0) d.mass_kg = o.mass_kg;
  Json a;
  a["format"] = "simip-asset/1";
  a["name"] = d.name;
  a["class"] = ClassFor(o, d.name, file);
  a["shape"] = d.shape;
  if (d.color) a["color"] = *d.color;
  a["mass_kg"] = d.mass_kg;
  a["friction"] = 0.7;
  a["rolling_friction"] = 0.002;
  a["restitution"] = 0.05;
  const std::string path = (fs::path(o.out_dir) / (d.name + ".json")).string();
  // Checked as simip will read it, before anything is written.
  const std::string text = a.dump(2) + "\n";
  ParseAsset(text, path);
  WriteFileAtomic(path, text);
  ImportResult r;
  r.asset_file = path;
  r.notes = d.notes;
  return r;
}

}  // namespace simip::sim
