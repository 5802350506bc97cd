#include "loop/bench.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <thread>

#include "core/errors.h"
#include "core/rng.h"
#include "core/sha256.h"
#include "loop/external_planner.h"
#include "loop/metrics.h"
#include "planner/pose_dictionary.h"
#include "sim/spec/packability.h"

namespace simip::loop {
namespace fs = std::filesystem;

namespace {

std::string RunFile(const std::string& out, int index, const std::string& method, int repeat) {
  char name[64];
  std::snprintf(name, sizeof name, "%05d_", index);
  std::string f = out + "/runs/" + name + method;
  if (repeat > 0) f += "_r" + std::to_string(repeat);
  return f + ".json";
}

struct WorkItem {
  int index = 0;   ///< global scene index (fold × scenes + i)
  int method = 0;  ///< into BenchOptions::methods
  int repeat = 0;
};

int Repeats(const BenchOptions& o, const Method& m) {
  return m.search == planner::SearchMethod::kRandom ? std::max(1, o.random_repeats) : 1;
}

/// Global scene indices of this shard: g ≡ shard_index (mod num_shards).
std::vector<int> ShardIndices(const BenchOptions& o) {
  std::vector<int> out;
  const int total = o.scenes * std::max(1, o.folds);
  for (int i = o.shard_index; i < total; i += o.num_shards) out.push_back(i);
  return out;
}

/// Objects the strict judge finds unpacked before planning, not counting those that rest in
/// another unpacked object (they ride along): the plan length a case asks for.
int CaseLength(const Json& run) {
  int n = 0;
  const Json& fs = run["initial_state"];
  for (const Json& o : fs) n += !o["packed"].get<bool>() && o["kind"] != "container";
  return n;
}

void RunWorker(const BenchOptions& o, const std::vector<WorkItem>& work, const std::string& hash) {
  const sim::AssetCatalogue catalogue = sim::AssetCatalogue::WithUserDirs(o.assets_dir);
  const planner::PoseDictionary dict = planner::PoseDictionary::Load(o.posedict_dir);
  sim::Renderer renderer(catalogue);
  const auto textures =
      std::make_shared<const sim::TextureSet>(sim::TextureSet::FromArg(o.look_textures));
  for (const WorkItem& w : work) {
    const Method& method = o.methods[w.method];
    const std::string file = RunFile(o.out, w.index, method.name, w.repeat);
    if (fs::exists(file)) continue;  // resume (checked against the hash before)
    const sim::SceneSpec scene = BenchScene(o.seed, w.index, catalogue, o.scene_set, o.objects);
    LoopOptions lo;
    lo.method = method;
    lo.seed = Rng::Derive(o.seed, static_cast<uint64_t>(w.index));
    if (w.repeat > 0) lo.seed = Rng::Derive(lo.seed, 1000 + static_cast<uint64_t>(w.repeat));
    lo.scale = o.scale;
    lo.timing = o.timing;
    lo.noise_pos_mm = o.noise_pos_mm;
    lo.perception = o.perception;
    lo.completion = o.completion;
    lo.view = o.view;
    lo.box_layout = o.box_layout;
    lo.unknown_objects = o.unknown_objects;
    lo.look = o.look;
    lo.look_shadows = o.look_shadows;
    lo.look_textures = textures;
    lo.look_seed = Rng::Derive(o.seed, static_cast<uint64_t>(w.index));  // (per scene)
    lo.models_dir = o.models_dir;
    lo.noise_yaw_deg = o.noise_yaw_deg;
    // An external planner's files live in a scratch folder for the run only.
    const std::string scratch = o.out + "/.planner/" + fs::path(file).stem().string();
    if (!o.planner_cmd.empty() && method.name == o.planner_name) {
      lo.external = CommandPlanner(o.planner_cmd, scratch, o.planner_timeout_s, method.name);
    }
    const bool sample = w.index < o.samples && w.repeat == 0;
    lo.keep_images = sample;
    const RunResult run = RunClosedLoop(scene, catalogue, &dict, renderer, lo);
    if (lo.external) fs::remove_all(scratch);
    if (sample) {
      char dir[64];
      std::snprintf(dir, sizeof dir, "/samples/%05d_", w.index);
      WriteRunOutputs(o.out + dir + method.name, run);
    }
    Json j = RunToJson(run);
    j["index"] = w.index;
    j["fold"] = w.index / std::max(1, o.scenes);
    j["repeat"] = w.repeat;
    j["options_hash"] = hash;
    j["case_length"] = CaseLength(j);
    WriteJsonAtomic(file, j);
  }
}

/// The options hash of an existing run file, or "" if unreadable.
std::string HashOfRunFile(const std::string& file) {
  try {
    const Json j = Json::parse(ReadFile(file));
    return j.value("options_hash", std::string());
  } catch (const std::exception&) {
    return "";
  }
}

int CountRunFiles(const std::string& dir) {
  int n = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir + "/runs", ec)) {
    n += e.path().extension() == ".json";
  }
  return n;
}

}  // namespace

sim::SceneSpec BenchScene(uint64_t seed, int g, const sim::AssetCatalogue& catalogue,
                          const std::string& scene_set, const std::vector<std::string>& objects) {
  sim::SceneSpec s;
  if (scene_set == "paper") {
    // PaperScene's plan lengths follow Table III over consecutive seeds.
    s = sim::PaperScene(seed * 1000003ull + static_cast<uint64_t>(g), catalogue);
  } else {
    s = sim::RandomPackableScene(Rng::Derive(seed, static_cast<uint64_t>(g)), catalogue, objects);
  }
  s.file = scene_set + ":" + std::to_string(seed) + ":" + std::to_string(g);
  return s;
}

std::optional<BenchSceneId> ParseBenchSceneId(const std::string& s) {
  // A file of that name wins: "paper:1:3" is only an id when no such file exists.
  std::error_code ec;
  if (fs::exists(s, ec)) return std::nullopt;
  const auto a = s.find(':');
  const auto b = a == std::string::npos ? a : s.find(':', a + 1);
  if (b == std::string::npos) return std::nullopt;
  BenchSceneId id;
  id.set = s.substr(0, a);
  if (id.set != "paper" && id.set != "random") return std::nullopt;
  const std::string seed = s.substr(a + 1, b - a - 1), index = s.substr(b + 1);
  const auto digits = [](const std::string& t) {
    return !t.empty() && t.size() <= 18 &&
           std::all_of(t.begin(), t.end(), [](char c) { return c >= '0' && c <= '9'; });
  };
  if (!digits(seed) || !digits(index) || index.size() > 9) {
    throw InputError("SCENE", 0, "",
                     "'" + s + "' is neither a file nor a bench scene id SET:SEED:INDEX");
  }
  id.seed = std::stoull(seed);
  id.index = std::stoi(index);
  return id;
}

namespace {

/// Every file under `dir` (relative name and SHA-256, in name order) into `h`.
void HashFiles(Sha256& h, const std::string& dir) {
  std::vector<fs::path> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    h.Update(fs::relative(f, dir).string() + "=" + Sha256File(f.string()) + ";");
  }
}

}  // namespace

std::string BenchOptionsHash(const BenchOptions& o) {
  Sha256 h;
  char line[256];
  std::snprintf(line, sizeof line,
                "simip-bench/2;set=%s;seed=%llu;scenes=%d;scale=%.6g;"
                "noise=%.6g,%.6g;version=%s;perception=%s;%s%s%s",
                o.scene_set.c_str(), static_cast<unsigned long long>(o.seed), o.scenes, o.scale,
                o.noise_pos_mm, o.noise_yaw_deg, SIMIP_VERSION, o.perception.c_str(),
                o.view == "top" ? "" : ("view=" + o.view + ";").c_str(),
                o.completion == "on" ? "" : ("completion=" + o.completion + ";").c_str(),
                o.box_layout ? "" : "box_layout=off;");
  h.Update(line);
  if (!o.objects.empty()) {
    std::string objects = "objects=";
    for (const auto& n : o.objects) objects += n + ",";
    h.Update(objects + ";");
  }
  // Every asset folder's files (JSON, meshes, textures) are part of the configuration.
  for (const std::string& assets : sim::AssetCatalogue::Dirs(o.assets_dir)) HashFiles(h, assets);
  if (!o.planner_cmd.empty()) h.Update("planner=" + o.planner_name + ":" + o.planner_cmd + ";");
  {
    std::string look;
    for (const std::string& k : o.look.Names()) look += k + ",";
    if (o.look_shadows) look += "shadows=on,";
    if (!look.empty() || !o.look_textures.empty()) {
      h.Update("look=" + look + "textures=" + o.look_textures + ";");
    }
    // A texture folder's images, like the asset folders' files, are part of it.
    std::error_code ec;
    if (fs::is_directory(o.look_textures, ec)) HashFiles(h, o.look_textures);
  }
  const std::string dict = o.posedict_dir + "/posedict.json";
  if (fs::exists(dict)) h.Update("posedict=" + Sha256File(dict) + ";");
  return h.HexDigest().substr(0, 16);
}

std::pair<double, double> WilsonInterval(int k, int n) {
  if (n <= 0) return {0.0, 1.0};
  const double z = 1.959963984540054, p = static_cast<double>(k) / n, z2 = z * z;
  const double den = 1 + z2 / n;
  const double centre = (p + z2 / (2.0 * n)) / den;
  const double half = z * std::sqrt(p * (1 - p) / n + z2 / (4.0 * n * n)) / den;
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

int RunBench(const BenchOptions& o) {
  MakeDirs(o.out + "/runs");
  const std::string hash = BenchOptionsHash(o);
  {
    Json meta = {{"format", "simip-bench/2"},
                 {"options_hash", hash},
                 {"seed", o.seed},
                 {"scenes", o.scenes},
                 {"folds", std::max(1, o.folds)},
                 {"scene_set", o.scene_set},
                 {"random_repeats", o.random_repeats},
                 {"exec_noise", Json::array({o.noise_pos_mm, o.noise_yaw_deg})}};
    const std::string meta_file = o.out + "/bench.json";
    if (fs::exists(meta_file)) {
      Json old;
      try {
        old = Json::parse(ReadFile(meta_file));
      } catch (const Json::exception&) {
      }
      if (old.value("options_hash", "") != hash || old.value("folds", 1) != std::max(1, o.folds)) {
        throw InputError(meta_file, 0, "options_hash",
                         "this folder holds a bench with other options (seed " +
                             std::to_string(old.value("seed", uint64_t{0})) + ", hash " +
                             old.value("options_hash", std::string("?")) + "; now seed " +
                             std::to_string(o.seed) + ", hash " + hash + "): use another --out");
      }
    }
    WriteJsonAtomic(meta_file, meta);
  }
  // A folder holds one bench: refuse to resume into runs made with other options.
  {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(o.out + "/runs", ec)) {
      if (e.path().extension() != ".json") continue;
      const std::string other = HashOfRunFile(e.path().string());
      if (other != hash) {
        throw InputError(e.path().string(), 0, "options_hash",
                         "this folder holds a bench with other options (hash " +
                             (other.empty() ? std::string("none") : other) + ", now " + hash +
                             "): use another --out");
      }
      break;
    }
  }
  std::vector<WorkItem> work;
  for (int i : ShardIndices(o)) {
    for (size_t m = 0; m < o.methods.size(); ++m) {
      for (int r = 0; r < Repeats(o, o.methods[m]); ++r) {
        if (!fs::exists(RunFile(o.out, i, o.methods[m].name, r)))
          work.push_back({i, static_cast<int>(m), r});
      }
    }
  }
  const int jobs = std::max(1, std::min<int>(o.jobs, static_cast<int>(work.size())));
  const int total = static_cast<int>(work.size());
  const int already = CountRunFiles(o.out);
  if (jobs <= 1) {
    RunWorker(o, work, hash);
  } else {
    // Worker processes, not threads: each has its own GL context, Bullet world and heap, and a
    // crash in one cannot corrupt another. Work is dealt round-robin.
    std::vector<pid_t> pids;
    for (int w = 0; w < jobs; ++w) {
      std::vector<WorkItem> mine;
      for (size_t i = w; i < work.size(); i += jobs) mine.push_back(work[i]);
      const pid_t pid = fork();
      if (pid < 0) throw std::runtime_error("fork failed");
      if (pid == 0) {
        int rc = 0;
        try {
          RunWorker(o, mine, hash);
        } catch (const std::exception& e) {
          std::fprintf(stderr, "error: worker %d: %s\n", w, e.what());
          rc = 1;
        }
        std::fflush(nullptr);
        _exit(rc);
      }
      pids.push_back(pid);
    }
    const bool tty = isatty(STDERR_FILENO);
    const auto t_start = std::chrono::steady_clock::now();
    int failed = 0, last_decile = -1;
    auto last_line = t_start;
    size_t alive = pids.size();
    while (alive > 0) {
      for (auto& pid : pids) {
        if (pid <= 0) continue;
        int status = 0;
        if (waitpid(pid, &status, WNOHANG) == pid) {
          if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) ++failed;
          pid = 0;
          --alive;
        }
      }
      if (!o.quiet) {
        // Rate and ETA; a bar on a terminal, a line every 10% (or 30 s) in a log.
        const int done = CountRunFiles(o.out) - already;
        const double s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
        const double rate = s > 0 ? done / s : 0.0;
        const double eta = rate > 0 ? (total - done) / rate : 0.0;
        const int decile = 10 * done / std::max(1, total);
        if (tty) {
          std::fprintf(stderr, "\rbench [%-30.*s] %d/%d runs, %.1f runs/s, ETA %.0f s   ",
                       30 * done / std::max(1, total), "##############################", done,
                       total, rate, eta);
        } else if (decile != last_decile ||
                   std::chrono::steady_clock::now() - last_line > std::chrono::seconds(30)) {
          std::fprintf(stderr, "bench: %d/%d runs (%d%%), %.1f runs/s, ETA %.0f s\n", done, total,
                       100 * done / std::max(1, total), rate, eta);
          last_decile = decile;
          last_line = std::chrono::steady_clock::now();
        }
      }
      if (alive > 0) std::this_thread::sleep_for(std::chrono::milliseconds(500));
    }
    const bool show = !o.quiet && tty;
    if (show) std::fprintf(stderr, "\n");
    if (failed) throw std::runtime_error(std::to_string(failed) + " bench worker(s) failed");
  }
  if (o.num_shards == 1) MergeBench({o.out}, o.out);
  return total;
}

namespace {

/// Counts of one method over a set of runs (one fold or all).
struct Tally {
  int runs = 0, ok_exec = 0, ok_imag = 0, ok_inbox = 0, steps = 0, steps_ok = 0;
  int applicable = 0, ok_exec_app = 0, ok_imag_app = 0;  ///< runs that count for plan success
  double packed_sum = 0;
  std::map<int, std::array<int, 3>> by_length;  // cases, executed, imagined
  std::map<int, std::array<int, 3>> by_step;    // cases, executed ok, valid in imagination
  std::map<std::string, int> failures;
  std::map<int, std::vector<double>> iou_by_step;
  std::vector<double> iou, centroid, psnr, psnr_moved, plan_ms, plan_ms_step, total_ms;
  int agree = 0, agree_n = 0;
  std::vector<double> step_iou, step_ok;  // for the correlation
  // The paper's Table V: perception on the start scene of successful / failed plans.
  std::array<std::vector<double>, 3> audit_ok, audit_failed;  // detection mAP, instance, affordance

  void Add(const Json& r, bool zero_step_not_applicable) {
    ++runs;
    const bool e = r["executed_success"].get<bool>(), im = r["imagined_success"].get<bool>();
    ok_exec += e;
    ok_imag += im;
    ok_inbox += r.value("in_box_executed", false);
    packed_sum += r.value("objects_packed", 0.0);
    const int len = std::min(r.value("case_length", static_cast<int>(r["steps"].size())), 7);
    const bool applicable_run = !(zero_step_not_applicable && len == 0);
    if (applicable_run) {
      ++applicable;
      ok_exec_app += e;
      ok_imag_app += im;
      auto& bl = by_length[len];
      bl[0]++;
      bl[1] += e;
      bl[2] += im;
    }
    if (!e) failures[r["failure_class"].get<std::string>()]++;
    if (r.contains("perception_audit") && applicable_run) {
      const Json& a = r["perception_audit"];
      auto& dst = e ? audit_ok : audit_failed;
      dst[0].push_back(a["detection_map"].get<double>());
      dst[1].push_back(a["instance_miou"].get<double>());
      dst[2].push_back(a["affordance_miou"].get<double>());
    }
    int k = 0;
    for (const Json& st : r["steps"]) {
      ++k;
      const bool ok = st["executed_ok"].get<bool>(), valid = st["valid_in_imagination"].get<bool>();
      auto& bs = by_step[std::min(k, 7)];
      bs[0]++;
      bs[1] += ok;
      bs[2] += valid;
      ++steps;
      steps_ok += ok;
      ++agree_n;
      agree += ok == valid;
      if (!st.value("fidelity", true)) continue;  // no mask in imagination nor in physics
      const double iou_v = st["mask_iou"].get<double>();
      iou.push_back(iou_v);
      iou_by_step[std::min(k, 7)].push_back(iou_v);
      step_iou.push_back(iou_v);
      step_ok.push_back(ok ? 1.0 : 0.0);
      if (st["centroid_err_mm"].get<double>() >= 0)
        centroid.push_back(st["centroid_err_mm"].get<double>());
      psnr.push_back(st["psnr_db"].get<double>());
      if (st.contains("psnr_moved_db")) psnr_moved.push_back(st["psnr_moved_db"].get<double>());
    }
    const double pm = r["timing_ms"]["plan"].get<double>();
    plan_ms.push_back(pm);
    plan_ms_step.push_back(pm / std::max<int>(1, static_cast<int>(r["steps"].size())));
    total_ms.push_back(r["timing_ms"]["total"].get<double>());
  }
};

double Frac(int num, int den) { return den == 0 ? 0.0 : static_cast<double>(num) / den; }

Json Ci(int k, int n) {
  const auto [lo, hi] = WilsonInterval(k, n);
  return Json::array({lo, hi});
}

Json LengthTable(const Tally& t) {
  Json bl = Json::object();
  for (int len = 0; len <= 7; ++len) {
    const auto it = t.by_length.find(len);
    const std::array<int, 3> c = it == t.by_length.end() ? std::array<int, 3>{0, 0, 0} : it->second;
    bl[std::to_string(len)] = {{"cases", c[0]},
                               {"success", Frac(c[1], c[0])},
                               {"success_imagined", Frac(c[2], c[0])},
                               {"success_ci", Ci(c[1], c[0])}};
  }
  return bl;
}

}  // namespace

Json AggregateRuns(const std::vector<Json>& runs_in, uint64_t seed, int scenes,
                   const std::vector<std::string>& method_order, int folds) {
  std::vector<Json> runs = runs_in;
  std::sort(runs.begin(), runs.end(), [&](const Json& a, const Json& b) {
    if (a["index"] != b["index"]) return a["index"].get<int>() < b["index"].get<int>();
    auto pos = [&](const Json& r) {
      return std::find(method_order.begin(), method_order.end(), r["method"].get<std::string>()) -
             method_order.begin();
    };
    if (pos(a) != pos(b)) return pos(a) < pos(b);
    return a.value("repeat", 0) < b.value("repeat", 0);
  });
  Json results;
  results["format"] = "simip-results/2";
  results["seed"] = seed;
  results["scenes"] = scenes;
  results["folds"] = folds;
  results["perception"] = runs.empty() ? "oracle" : runs.front().value("perception", "oracle");
  results["view"] = runs.empty() ? "top" : runs.front().value("view", "top");
  if (!runs.empty() && !runs.front().value("box_layout", true)) results["box_layout"] = false;
  results["scene_set"] = "random";
  if (!runs.empty()) {
    const std::string sc = runs.front()["scene"].get<std::string>();
    results["scene_set"] = sc.substr(0, sc.find(':'));
    results["options_hash"] = runs.front().value("options_hash", "");
  }
  Json methods = Json::object();
  for (const std::string& name : method_order) {
    // The paper: 0-step cases are "not applicable" for the random baseline.
    const bool na0 = name == "random";
    Tally all;
    std::map<int, Tally> per_fold;
    for (const Json& r : runs) {
      if (r["method"] != name) continue;
      all.Add(r, na0);
      per_fold[r.value("fold", 0)].Add(r, na0);
    }
    Json m;
    m["runs"] = all.runs;
    m["applicable_runs"] = all.applicable;
    m["plan_success_executed"] = Frac(all.ok_exec_app, all.applicable);
    m["plan_success_executed_ci"] = Ci(all.ok_exec_app, all.applicable);
    m["plan_success_imagined"] = Frac(all.ok_imag_app, all.applicable);
    m["plan_success_imagined_ci"] = Ci(all.ok_imag_app, all.applicable);
    m["step_success_executed"] = Frac(all.steps_ok, all.steps);
    m["step_success_executed_ci"] = Ci(all.steps_ok, all.steps);
    m["in_box_executed"] = Frac(all.ok_inbox, all.runs);
    m["objects_packed_mean"] = all.runs ? all.packed_sum / all.runs : 0.0;
    m["steps"] = all.steps;
    m["by_length"] = LengthTable(all);
    Json bs = Json::object();
    for (const auto& [k, c] : all.by_step) {
      bs[std::to_string(k)] = {{"cases", c[0]},
                               {"success", Frac(c[1], c[0])},
                               {"valid_imagined", Frac(c[2], c[0])},
                               {"mask_iou_median", Median(all.iou_by_step[k])},
                               {"mask_iou_p10", Quantile(all.iou_by_step[k], 0.1)}};
    }
    m["by_step"] = bs;
    Json fc = Json::object();
    for (const auto& [k, v] : all.failures) fc[k] = v;
    m["failure_classes"] = fc;
    m["fidelity_steps"] = all.iou.size();
    m["mask_iou_median"] = Median(all.iou);
    m["mask_iou_p10"] = Quantile(all.iou, 0.1);
    m["centroid_err_mm_median"] = Median(all.centroid);
    m["centroid_err_mm_p90"] = Quantile(all.centroid, 0.9);
    m["psnr_db_median"] = Median(all.psnr);
    m["psnr_moved_db_median"] = Median(all.psnr_moved);
    m["psnr_moved_db_p10"] = Quantile(all.psnr_moved, 0.1);
    m["imagination_physics_agreement"] = Frac(all.agree, all.agree_n);
    m["iou_step_success_correlation"] = Correlation(all.step_iou, all.step_ok);
    if (!all.audit_ok[0].empty() || !all.audit_failed[0].empty()) {
      Json t5 = Json::object();
      const char* keys[] = {"detection_map", "instance_miou", "affordance_miou"};
      for (int q = 0; q < 3; ++q) {
        const auto [om, osd] = MeanSd(all.audit_ok[q]);
        const auto [fm, fsd] = MeanSd(all.audit_failed[q]);
        t5[keys[q]] = {{"successful_mean", om},
                       {"successful_sd", osd},
                       {"failed_mean", fm},
                       {"failed_sd", fsd}};
      }
      t5["successful_runs"] = all.audit_ok[0].size();
      t5["failed_runs"] = all.audit_failed[0].size();
      m["perception_by_outcome"] = t5;
    }
    m["plan_ms_median"] = Median(all.plan_ms);
    m["plan_ms_per_step_median"] = Median(all.plan_ms_step);
    m["closed_loop_ms_median"] = Median(all.total_ms);
    // Per fold, and mean (SD) over folds, as the paper's tables.
    Json fj = Json::array();
    std::vector<double> fe, fi, fs, fp;
    std::map<int, std::vector<double>> fl;
    for (const auto& [f, t] : per_fold) {
      fj.push_back({{"fold", f},
                    {"runs", t.runs},
                    {"plan_success_executed", Frac(t.ok_exec_app, t.applicable)},
                    {"plan_success_imagined", Frac(t.ok_imag_app, t.applicable)},
                    {"step_success_executed", Frac(t.steps_ok, t.steps)},
                    {"objects_packed_mean", t.runs ? t.packed_sum / t.runs : 0.0},
                    {"by_length", LengthTable(t)}});
      fe.push_back(Frac(t.ok_exec_app, t.applicable));
      fi.push_back(Frac(t.ok_imag_app, t.applicable));
      fs.push_back(Frac(t.steps_ok, t.steps));
      fp.push_back(t.runs ? t.packed_sum / t.runs : 0.0);
      for (int len = 0; len <= 7; ++len) {
        const auto it = t.by_length.find(len);
        if (it != t.by_length.end() && it->second[0] > 0)
          fl[len].push_back(Frac(it->second[1], it->second[0]));
      }
    }
    m["folds"] = fj;
    auto ms = [](const std::vector<double>& v) {
      const auto [mean, sd] = MeanSd(v);
      return Json::array({mean, sd});
    };
    Json msj = {{"plan_success_executed", ms(fe)},
                {"plan_success_imagined", ms(fi)},
                {"step_success_executed", ms(fs)},
                {"objects_packed_mean", ms(fp)}};
    Json bl_ms = Json::object();
    for (const auto& [len, v] : fl) bl_ms[std::to_string(len)] = ms(v);
    msj["by_length_success"] = bl_ms;
    m["mean_sd_over_folds"] = msj;
    methods[name] = m;
  }
  results["methods"] = methods;
  Json brief = Json::array();
  for (const Json& r : runs) {
    brief.push_back({{"index", r["index"]},
                     {"fold", r.value("fold", 0)},
                     {"repeat", r.value("repeat", 0)},
                     {"scene", r["scene"]},
                     {"method", r["method"]},
                     {"status", r["plan"]["status"]},
                     {"steps", r["steps"].size()},
                     {"case_length", r.value("case_length", -1)},
                     {"imagined_success", r["imagined_success"]},
                     {"executed_success", r["executed_success"]},
                     {"in_box_executed", r.value("in_box_executed", false)},
                     {"objects_packed", r.value("objects_packed", 0.0)},
                     {"failure_class", r["failure_class"]}});
  }
  results["runs"] = brief;
  return results;
}

void MergeBench(const std::vector<std::string>& dirs, const std::string& out) {
  std::vector<Json> runs;
  std::vector<std::string> method_order;
  std::map<int, bool> seen_index;
  std::map<std::string, std::string> seen_key;  // "index/method/repeat" → file
  std::vector<std::string> samples;
  uint64_t seed = 0;
  int scenes = 0, folds = 1;
  std::string hash;
  for (const std::string& dir : dirs) {
    // bench.json: the options every shard was started with.
    const std::string meta_file = dir + "/bench.json";
    if (fs::exists(meta_file)) {
      Json meta;
      try {
        meta = Json::parse(ReadFile(meta_file));
      } catch (const Json::exception& e) {
        throw InputError(meta_file, 0, "", std::string("malformed bench.json: ") + e.what());
      }
      const std::string h = meta.value("options_hash", "");
      if (!hash.empty() && h != hash) {
        throw InputError(meta_file, 0, "options_hash",
                         "shards of different benches (hash " + h + " vs " + hash + ")");
      }
      hash = h;
      seed = meta.value("seed", uint64_t{0});
      scenes = meta.value("scenes", 0);
      folds = meta.value("folds", 1);
    }
    std::vector<fs::path> files;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir + "/runs", ec)) {
      if (e.path().extension() == ".json") files.push_back(e.path());
    }
    if (ec) throw InputError(dir, 0, "", "not a bench directory (no runs/)");
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      Json j;
      try {
        j = Json::parse(ReadFile(f.string()));
      } catch (const Json::exception& e) {
        throw InputError(f.string(), 0, "", std::string("malformed run file: ") + e.what());
      }
      const std::string h = j.value("options_hash", "");
      if (hash.empty()) hash = h;
      if (h != hash) {
        throw InputError(f.string(), 0, "options_hash",
                         "run of another bench (hash " + h + ", expected " + hash + ")");
      }
      const std::string m = j["method"].get<std::string>();
      if (std::find(method_order.begin(), method_order.end(), m) == method_order.end()) {
        method_order.push_back(m);
      }
      const std::string key = std::to_string(j["index"].get<int>()) + "/" + m + "/" +
                              std::to_string(j.value("repeat", 0));
      if (auto it = seen_key.find(key); it != seen_key.end()) {
        throw InputError(f.string(), 0, "index",
                         "scene " + key + " is also in " + it->second + " (overlapping shards)");
      }
      seen_key[key] = f.string();
      seen_index[j["index"].get<int>()] = true;
      runs.push_back(std::move(j));
    }
    for (const auto& e : fs::directory_iterator(dir + "/samples", ec))
      samples.push_back(e.path().string());
  }
  if (scenes == 0) scenes = static_cast<int>(seen_index.size()) / std::max(1, folds);
  // Method order: the canonical order of MethodNames(), then any others.
  std::vector<std::string> order;
  for (const auto& m : MethodNames()) {
    if (std::find(method_order.begin(), method_order.end(), m) != method_order.end())
      order.push_back(m);
  }
  for (const auto& m : method_order) {
    if (std::find(order.begin(), order.end(), m) == order.end()) order.push_back(m);
  }
  std::sort(samples.begin(), samples.end());
  const Json results = AggregateRuns(runs, seed, scenes, order, folds);
  MakeDirs(out);
  WriteJsonAtomic(out + "/results.json", results);
  const std::string md = ResultsMarkdown(results);
  WriteFileAtomic(out + "/results.md", md);
  WritePngAtomic(out + "/success_by_length.png", PlotSuccessByLength(results));
  WritePngAtomic(out + "/fidelity_by_step.png", PlotFidelityByStep(results));
  WriteFileAtomic(out + "/report.html", ReportHtml(results, md, samples));
}

}  // namespace simip::loop
