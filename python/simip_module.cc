// The Python module `simip`: a scene in the Bullet world rendered by OSMesa, observed as numpy
// arrays, stepped with the same executor and judged by the same judge as the command line.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstring>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>

#include "core/errors.h"
#include "core/labels.h"
#include "core/runtime.h"
#include "loop/bench.h"
#include "loop/closed_loop.h"
#include "loop/posedict_builder.h"
#include "planner/perception.h"
#include "planner/plan_input.h"
#include "planner/plan_output.h"
#include "planner/pose_dictionary.h"
#include "planner/search.h"
#include "sim/physics/executor.h"
#include "sim/physics/judge.h"
#include "sim/physics/world.h"
#include "sim/physics/world_gripper.h"
#include "sim/render/capture.h"

namespace py = pybind11;

namespace simip::python {
namespace {

py::object FromJson(const Json& j) { return py::module_::import("json").attr("loads")(j.dump()); }
Json ToJson(const py::handle& o) {
  return Json::parse(py::module_::import("json").attr("dumps")(o).cast<std::string>());
}

template <typename T>
py::array_t<T> Array(const cv::Mat& m, int channels) {
  std::vector<py::ssize_t> shape = {m.rows, m.cols};
  if (channels > 1) shape.push_back(channels);
  py::array_t<T> a(shape);
  const size_t row = static_cast<size_t>(m.cols) * channels * sizeof(T);
  for (int y = 0; y < m.rows; ++y) {
    std::memcpy(reinterpret_cast<char*>(a.mutable_data()) + y * row, m.ptr(y), row);
  }
  return a;
}

const std::string& SourceDir() {
  static const std::string dir = SIMIP_SOURCE_DIR;
  return dir;
}

std::string PosedictDir() {
  if (const char* env = std::getenv("SIMIP_POSEDICT"); env && *env) return env;
  return SourceDir() + "/models/posedict";
}

/// A scene file, a bench scene id ("paper:1:3", as simip run takes it), or "" for a random
/// scene from `seed`.
sim::SceneSpec SceneFrom(const std::string& scene, uint64_t seed, const sim::AssetCatalogue& cat) {
  if (scene.empty()) return sim::RandomScene(seed, cat);
  if (auto id = loop::ParseBenchSceneId(scene)) {
    return loop::BenchScene(id->seed, id->index, cat, id->set);
  }
  return sim::LoadScene(scene, cat);
}

Json VerdictJson(const sim::SceneVerdict& v) {
  Json objects = Json::array();
  for (const auto& o : v.objects) {
    objects.push_back({{"name", o.name},
                       {"kind", o.kind},
                       {"where", o.where},
                       {"tilt_deg", o.tilt_deg},
                       {"lying", !o.vertical},
                       {"at_rest", o.at_rest},
                       {"packed", o.packed},
                       {"why", o.why}});
  }
  return {{"all_packed", v.all_packed},
          {"objects_packed", v.packed},
          {"objects_total", v.objects.size()},
          {"in_box_lenient", v.in_box_lenient},
          {"nothing_off_table", v.nothing_off_table},
          {"objects", objects}};
}

/// One scene: reset, observe, step with the executor, plan with the built-in planners, judge.
class Env {
 public:
  Env(const std::string& scene, uint64_t seed, double scale, int max_steps,
      const std::vector<std::string>& assets)
      : cat_(Catalogue(assets)),
        scene_arg_(scene),
        spec_(SceneFrom(scene, seed, cat_)),
        rig_(CameraRig::Default(scale)),
        renderer_(cat_),
        dict_(planner::PoseDictionary::Load(PosedictDir())),
        seed_(seed),
        max_steps_(max_steps) {
    if (max_steps < 1) throw py::value_error("max_steps: at least 1");
    Restart();
  }

  /// Gymnasium's reset: rebuilds and settles the scene (a random scene, `Env("")`, is drawn
  /// again from `seed` when one is given); returns (observation, info). `options` may hold
  /// nothing yet: any key is an error.
  py::tuple Reset(std::optional<uint64_t> seed, const py::object& options) {
    if (!options.is_none()) {
      const Json o = ToJson(options);
      if (!o.is_object() || !o.empty())
        throw py::value_error("reset(options=...): no options are known; pass None");
    }
    if (seed) {
      seed_ = *seed;
      if (scene_arg_.empty()) spec_ = SceneFrom(scene_arg_, seed_, cat_);
    }
    Restart();
    return py::make_tuple(Observation(), FromJson(StateInfo()));
  }

  /// The top view: rgb (H, W, 3 uint8, RGB order), depth (H, W float32, metres along the optical
  /// axis), instance (uint16), class, affordance, part (uint8), names {id: name} (objects and the
  /// box; names only, no poses), camera.
  py::dict Observation() const {
    world();  // closed: an error
    const View& v = cap_.views[0];
    cv::Mat rgb;
    cv::cvtColor(v.rgb, rgb, cv::COLOR_BGR2RGB);
    py::dict d;
    d["rgb"] = Array<uint8_t>(rgb, 3);
    d["depth"] = Array<float>(v.depth, 1);
    d["instance"] = Array<uint16_t>(v.instance, 1);
    d["class"] = Array<uint8_t>(v.class_id, 1);
    d["affordance"] = Array<uint8_t>(v.affordance, 1);
    d["part"] = Array<uint8_t>(v.part, 1);
    py::dict names;
    for (const ObjectLabel& o : cap_.labels.objects) names[py::int_(o.id)] = o.name;  // and the box
    d["names"] = names;
    d["camera"] = Camera();
    return d;
  }

  py::object Camera() const { return FromJson(CameraToJson(cap_.views[0].camera)); }

  /// Executes one action (a plan step as docs/protocol.md states it: grasp_world and
  /// place_gripper_world, or object_world with place_world; rotate_deg, flip, flip_axis,
  /// release_height_m) and returns (observation, info) with what the gripper did and the judge's
  /// verdict on the new state. A step `simip execute` would refuse raises ValueError.
  py::tuple Step(const py::dict& action) {
    const Json a = ToJson(action);
    planner::Plan plan;
    try {
      plan = planner::PlanFromJson(ParseJson(Json{{"steps", Json::array({a})}}.dump(), "step()"),
                                   "step()");
    } catch (const InputError& e) {
      throw py::value_error(e.what());
    }
    const planner::PlanStep& ps = plan.steps.at(0);
    const sim::GripperCommand cmd = loop::GripperCommandOf(ps);
    const std::vector<sim::BodyState> before = world().State();
    sim::WorldGripper gripper(world());
    const sim::ExecutionResult r = sim::ExecuteAction(gripper, cmd);
    const int body = gripper.held_body();
    if (r.grasped)
      expected_vertical_[body] = before.at(static_cast<size_t>(body)).vertical != ps.flip;
    ++steps_;
    Capture();
    const sim::SceneVerdict v = Verdict();
    Json info = StateInfo(v);
    info["grasped"] = r.grasped ? Json(before.at(static_cast<size_t>(body)).name) : Json(nullptr);
    info["released"] = r.released;
    info["touched_down"] = r.touched_down;
    info["lost_grip"] = r.lost_grip;
    info["physics_steps"] = r.steps;
    const int reward = v.packed - packed_;
    packed_ = v.packed;
    const bool terminated = v.all_packed || !v.nothing_off_table;
    const bool truncated = !terminated && steps_ >= max_steps_;
    return py::make_tuple(Observation(), reward, terminated, truncated, FromJson(info));
  }

  /// The top view's RGB (H, W, 3 uint8), as Gymnasium's render_mode "rgb_array".
  py::array_t<uint8_t> Render() const {
    world();
    cv::Mat rgb;
    cv::cvtColor(cap_.views[0].rgb, rgb, cv::COLOR_BGR2RGB);
    return Array<uint8_t>(rgb, 3);
  }

  void Close() { world_.reset(); }

  /// Gymnasium-style space descriptions (plain dicts; Gymnasium itself is optional).
  py::object ObservationSpace() const {
    const int h = rig_.top.height, w = rig_.top.width;
    auto box = [](std::vector<int> shape, const char* dtype, double lo, double hi) {
      return Json{{"type", "Box"}, {"shape", shape}, {"dtype", dtype}, {"low", lo}, {"high", hi}};
    };
    return FromJson({{"type", "Dict"},
                     {"spaces",
                      {{"rgb", box({h, w, 3}, "uint8", 0, 255)},
                       {"depth", box({h, w}, "float32", 0.0, 10.0)},
                       {"instance", box({h, w}, "uint16", 0, 65535)},
                       {"class", box({h, w}, "uint8", 0, 255)},
                       {"affordance", box({h, w}, "uint8", 0, 15)},
                       {"part", box({h, w}, "uint8", 0, 255)}}},
                     {"also", "names {id: name} and camera {K, X_WC, width, height}"}});
  }

  py::object ActionSpace() const {
    auto point = [](const char* what) {
      return Json{{"type", "Box"}, {"shape", {3}}, {"dtype", "float64"},
                  {"low", -10.0},  {"high", 10.0}, {"meaning", what}};
    };
    return FromJson(
        {{"type", "Dict"},
         {"spaces",
          {{"grasp_world", point("the gripper's contact point, world m (required)")},
           {"place_gripper_world", point("where the contact point goes, world m")},
           {"object_world", point("the footprint centre believed at the grasp (with place_world)")},
           {"place_world", point("where that footprint centre should end")},
           {"rotate_deg",
            {{"type", "Box"}, {"shape", Json::array()}, {"low", -3600}, {"high", 3600}}},
           {"flip", {{"type", "Discrete"}, {"n", 2}}},
           {"flip_axis", point("with flip: the roll's horizontal axis [x, y, 0]")},
           {"release_height_m",
            {{"type", "Box"}, {"shape", Json::array()}, {"low", 0.0}, {"high", 0.1}}}}},
         {"rules", "docs/protocol.md: place_gripper_world, or object_world with place_world"}});
  }

  /// The strict judge on the current physics state (docs/judge.md).
  py::object Judge() const { return FromJson(VerdictJson(Verdict())); }

  /// A plan by a built-in search on the current render: plan.json as a dict; its steps can be
  /// passed to step() one by one. `perception` is "oracle" (the renderer's labels) here; the
  /// learned perceptions run in `simip run`/`bench`. `seed` defaults to the Env's.
  py::object Plan(const std::string& method, const std::string& perception,
                  std::optional<uint64_t> seed) const {
    world();
    const auto m = loop::MethodFromName(method);
    if (!m || m->replan) throw py::value_error("unknown method '" + method + "'");
    if (perception != "oracle")
      throw py::value_error("perception '" + perception +
                            "': Env.plan has the oracle; learned perception is in simip.run()");
    planner::PerceptionOptions po;
    po.dictionary = &dict_;
    po.completion = m->completion;
    planner::OraclePerception oracle(po);
    planner::PlannerOptions opt;
    opt.method = m->search;
    opt.seed = seed ? *seed : seed_;
    if (!m->restarts) opt.restart_unit = 0;
    const planner::Plan plan = planner::PlanView(
        planner::Observe(cap_.views[0], oracle.channels(), loop::IdentityFromLabels(cap_.labels)),
        oracle, &dict_, opt);
    return FromJson(planner::PlanToJson(plan, true));
  }

  int steps() const { return steps_; }
  std::string scene() const { return spec_.file; }

 private:
  void Restart() {
    std::vector<std::string> assets;
    for (const sim::ObjectSpec& o : spec_.objects) assets.push_back(o.asset);
    dict_ = loop::WithUserAssetEntries(dict_, cat_, assets, renderer_);
    world_ = std::make_unique<sim::World>(spec_, cat_);
    world_->Settle();
    expected_vertical_.clear();
    const sim::SceneVerdict v = sim::JudgeScene(world_->State(), cat_);
    for (const auto& o : v.objects) expected_vertical_[o.body] = o.vertical;
    packed_ = v.packed;
    steps_ = 0;
    Capture();
  }
  void Capture() { cap_ = sim::CaptureState(world_->State(), cat_, renderer_, rig_, false); }
  sim::World& world() const {
    if (!world_) throw py::value_error("the Env is closed; call reset()");
    return *world_;
  }
  sim::SceneVerdict Verdict() const {
    return sim::JudgeScene(world().State(), cat_, expected_vertical_);
  }
  Json StateInfo() const { return StateInfo(Verdict()); }
  Json StateInfo(const sim::SceneVerdict& v) const {
    return {{"judge", VerdictJson(v)}, {"steps", steps_}};
  }

  // The bundled assets and the user's folders (docs/assets.md).
  static sim::AssetCatalogue Catalogue(const std::vector<std::string>& assets) {
    if (assets.empty()) return sim::AssetCatalogue::Default();
    std::string dirs;
    for (const auto& d : assets) {
      if (!dirs.empty()) dirs += ':';
      dirs += d;
    }
    return sim::AssetCatalogue::WithUserDirs(dirs);
  }

  const sim::AssetCatalogue cat_;
  std::string scene_arg_;
  sim::SceneSpec spec_;
  CameraRig rig_;
  mutable sim::Renderer renderer_;
  planner::PoseDictionary dict_;
  uint64_t seed_;
  std::unique_ptr<sim::World> world_;
  std::map<int, bool> expected_vertical_;
  sim::Capture cap_;
  int steps_ = 0;
  int max_steps_ = 16;
  int packed_ = 0;
};

/// The whole closed loop, as `simip run`: run.json as a dict.
py::object Run(const std::string& scene, const std::string& method, uint64_t seed) {
  const auto& cat = sim::AssetCatalogue::Default();
  const auto m = loop::MethodFromName(method);
  if (!m) throw py::value_error("unknown method '" + method + "'");
  const planner::PoseDictionary dict = planner::PoseDictionary::Load(PosedictDir());
  sim::Renderer renderer(cat);
  loop::LoopOptions lo;
  lo.method = *m;
  lo.seed = seed;
  lo.keep_images = false;
  return FromJson(
      loop::RunToJson(loop::RunClosedLoop(SceneFrom(scene, seed, cat), cat, &dict, renderer, lo)));
}

}  // namespace
}  // namespace simip::python

PYBIND11_MODULE(simip, m) {
  using simip::python::Env;
  simip::ConfigureRuntime();
  m.doc() = "simip: a physics-backed testbed for image-based task planning (docs/python.md)";
  py::register_exception<simip::InputError>(m, "InputError", PyExc_ValueError);
  py::class_<Env>(m, "Env")
      .def(py::init<const std::string&, uint64_t, double, int, const std::vector<std::string>&>(),
           py::arg("scene") = "", py::arg("seed") = 0, py::arg("scale") = 1.0,
           py::arg("max_steps") = 16, py::arg("assets") = std::vector<std::string>{},
           "A scene file, a bench scene id ('paper:1:3'), or '' for a random scene from `seed`; "
           "an episode is truncated after `max_steps` steps. `assets`: folders of your own "
           "assets beside the bundled ones.")
      .def("reset", &Env::Reset, py::kw_only(), py::arg("seed") = py::none(),
           py::arg("options") = py::none(),
           "Rebuild and settle the scene; returns (observation, info).")
      .def("observation", &Env::Observation, "The current top view as numpy arrays.")
      .def("step", &Env::Step, py::arg("action"),
           "Execute one plan step {grasp_world, place_gripper_world | object_world + place_world, "
           "rotate_deg, flip, flip_axis, release_height_m}; returns (observation, reward, "
           "terminated, truncated, info).")
      .def("render", &Env::Render, "The top view's RGB image (H, W, 3 uint8).")
      .def("close", &Env::Close, "Frees the world; reset() starts it again.")
      .def("plan", &Env::Plan, py::arg("method") = "simip", py::arg("perception") = "oracle",
           py::arg("seed") = py::none(), "plan.json of a built-in search on the current render.")
      .def("judge", &Env::Judge, "The strict judge's verdict on the current state.")
      .def_property_readonly("observation_space", &Env::ObservationSpace)
      .def_property_readonly("action_space", &Env::ActionSpace)
      .def_property_readonly("camera", &Env::Camera)
      .def_property_readonly("steps", &Env::steps)
      .def_property_readonly("scene", &Env::scene);
  m.def("run", &simip::python::Run, py::arg("scene"), py::arg("method") = "simip",
        py::arg("seed") = 0, "The closed loop of `simip run`: run.json as a dict.");
  m.attr("__version__") = SIMIP_VERSION;
}
