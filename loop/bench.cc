#include "loop/bench.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <thread>

#include "core/errors.h"
#include "core/rng.h"
#include "loop/metrics.h"
#include "planner/pose_dictionary.h"

namespace simip::loop {
namespace fs = std::filesystem;

namespace {

std::string RunFile(const std::string& out, int index, const std::string& method) {
  char name[64];
  std::snprintf(name, sizeof name, "%05d_", index);
  return out + "/runs/" + name + method + ".json";
}

/// Indices of this shard: i ≡ shard_index (mod num_shards).
std::vector<int> ShardIndices(const BenchOptions& o) {
  std::vector<int> out;
  for (int i = o.shard_index; i < o.scenes; i += o.num_shards) out.push_back(i);
  return out;
}

void RunWorker(const BenchOptions& o, const std::vector<std::pair<int, int>>& work) {
  const sim::AssetCatalogue catalogue = o.assets_dir.empty()
                                            ? sim::AssetCatalogue::Default()
                                            : sim::AssetCatalogue::LoadDir(o.assets_dir);
  const planner::PoseDictionary dict = planner::PoseDictionary::Load(o.posedict_dir);
  sim::Renderer renderer(catalogue);
  for (const auto& [index, m] : work) {
    const Method& method = o.methods[m];
    const std::string file = RunFile(o.out, index, method.name);
    if (fs::exists(file)) continue;  // resume
    const sim::SceneSpec scene = BenchScene(o.seed, index, catalogue);
    LoopOptions lo;
    lo.method = method;
    lo.seed = Rng::Derive(o.seed, static_cast<uint64_t>(index));
    lo.scale = o.scale;
    lo.timing = o.timing;
    const bool sample = index < o.samples;
    lo.keep_images = sample;
    const RunResult run = RunClosedLoop(scene, catalogue, &dict, renderer, lo);
    if (sample) {
      char dir[64];
      std::snprintf(dir, sizeof dir, "/samples/%05d_", index);
      WriteRunOutputs(o.out + dir + method.name, run);
    }
    Json j = RunToJson(run);
    j["index"] = index;
    WriteJsonAtomic(file, j);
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

double Pct(int num, int den) { return den == 0 ? 0.0 : 100.0 * num / den; }

}  // namespace

sim::SceneSpec BenchScene(uint64_t seed, int index, const sim::AssetCatalogue& catalogue) {
  // Like the paper's test cases, bench scenes have a packing: draw until the generator's
  // estimate says the scene can be packed (a bounded, seeded sequence of tries).
  const uint64_t base = Rng::Derive(seed, static_cast<uint64_t>(index));
  sim::SceneSpec s = sim::RandomScene(base, catalogue);
  for (uint64_t attempt = 1; attempt < 64 && !sim::EstimatePackable(s, catalogue); ++attempt) {
    s = sim::RandomScene(Rng::Derive(base, attempt), catalogue);
  }
  s.file = "random:" + std::to_string(seed) + ":" + std::to_string(index);
  return s;
}

int RunBench(const BenchOptions& o) {
  MakeDirs(o.out + "/runs");
  std::vector<std::pair<int, int>> work;
  for (int i : ShardIndices(o)) {
    for (size_t m = 0; m < o.methods.size(); ++m) {
      if (!fs::exists(RunFile(o.out, i, o.methods[m].name)))
        work.emplace_back(i, static_cast<int>(m));
    }
  }
  const int jobs = std::max(1, std::min<int>(o.jobs, static_cast<int>(work.size())));
  const int total = static_cast<int>(work.size());
  const int already = CountRunFiles(o.out);
  if (jobs <= 1) {
    RunWorker(o, work);
  } else {
    // Worker processes, not threads: each has its own GL context, Bullet world and heap, and a
    // crash in one cannot corrupt another. Work is dealt round-robin.
    std::vector<pid_t> pids;
    for (int w = 0; w < jobs; ++w) {
      std::vector<std::pair<int, int>> mine;
      for (size_t i = w; i < work.size(); i += jobs) mine.push_back(work[i]);
      const pid_t pid = fork();
      if (pid < 0) throw std::runtime_error("fork failed");
      if (pid == 0) {
        int rc = 0;
        try {
          RunWorker(o, mine);
        } catch (const std::exception& e) {
          std::fprintf(stderr, "error: worker %d: %s\n", w, e.what());
          rc = 1;
        }
        std::fflush(nullptr);
        _exit(rc);
      }
      pids.push_back(pid);
    }
    const bool show = !o.quiet && isatty(STDERR_FILENO);
    int failed = 0;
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
      if (show) {
        const int done = CountRunFiles(o.out) - already;
        std::fprintf(stderr, "\rbench [%-30.*s] %d/%d runs", 30 * done / std::max(1, total),
                     "##############################", done, total);
      }
      if (alive > 0) std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    if (show) std::fprintf(stderr, "\n");
    if (failed) throw std::runtime_error(std::to_string(failed) + " bench worker(s) failed");
  }
  if (o.num_shards == 1) MergeBench({o.out}, o.out);
  return total;
}

Json AggregateRuns(const std::vector<Json>& runs_in, uint64_t seed, int scenes,
                   const std::vector<std::string>& method_order) {
  std::vector<Json> runs = runs_in;
  std::sort(runs.begin(), runs.end(), [&](const Json& a, const Json& b) {
    if (a["index"] != b["index"]) return a["index"].get<int>() < b["index"].get<int>();
    auto pos = [&](const Json& r) {
      return std::find(method_order.begin(), method_order.end(), r["method"].get<std::string>()) -
             method_order.begin();
    };
    return pos(a) < pos(b);
  });
  Json results;
  results["format"] = "simip-results/1";
  results["seed"] = seed;
  results["scenes"] = scenes;
  results["perception"] = "oracle";
  Json methods = Json::object();
  for (const std::string& name : method_order) {
    int n = 0, ok_exec = 0, ok_imag = 0, steps = 0, steps_ok = 0;
    std::map<int, std::array<int, 3>> by_length;  // cases, executed, imagined
    std::map<int, std::array<int, 3>> by_step;    // cases, executed ok, valid in imagination
    std::map<std::string, int> failures;
    std::map<int, std::vector<double>> iou_by_step;
    std::vector<double> iou, centroid, psnr, plan_ms, plan_ms_step, total_ms;
    for (const Json& r : runs) {
      if (r["method"] != name) continue;
      ++n;
      const bool e = r["executed_success"].get<bool>(), im = r["imagined_success"].get<bool>();
      ok_exec += e;
      ok_imag += im;
      const int len = static_cast<int>(r["steps"].size());
      auto& bl = by_length[std::min(len, 7)];
      bl[0]++;
      bl[1] += e;
      bl[2] += im;
      if (!e) failures[r["failure_class"].get<std::string>()]++;
      int k = 0;
      for (const Json& s : r["steps"]) {
        ++k;
        auto& bs = by_step[std::min(k, 7)];
        bs[0]++;
        bs[1] += s["executed_ok"].get<bool>();
        bs[2] += s["valid_in_imagination"].get<bool>();
        ++steps;
        steps_ok += s["executed_ok"].get<bool>();
        iou.push_back(s["mask_iou"].get<double>());
        iou_by_step[std::min(k, 7)].push_back(s["mask_iou"].get<double>());
        if (s["centroid_err_mm"].get<double>() >= 0)
          centroid.push_back(s["centroid_err_mm"].get<double>());
        psnr.push_back(s["psnr_db"].get<double>());
      }
      const double pm = r["timing_ms"]["plan"].get<double>();
      plan_ms.push_back(pm);
      plan_ms_step.push_back(pm / std::max(1, len));
      total_ms.push_back(r["timing_ms"]["total"].get<double>());
    }
    Json m;
    m["runs"] = n;
    m["plan_success_executed"] = Pct(ok_exec, n) / 100.0;
    m["plan_success_imagined"] = Pct(ok_imag, n) / 100.0;
    m["step_success_executed"] = Pct(steps_ok, steps) / 100.0;
    m["steps"] = steps;
    Json bl = Json::object();
    for (int len = 0; len <= 7; ++len) {
      const auto it = by_length.find(len);
      const std::array<int, 3> c = it == by_length.end() ? std::array<int, 3>{0, 0, 0} : it->second;
      bl[std::to_string(len)] = {{"cases", c[0]},
                                 {"success", Pct(c[1], c[0]) / 100.0},
                                 {"success_imagined", Pct(c[2], c[0]) / 100.0}};
    }
    m["by_length"] = bl;
    Json bs = Json::object();
    for (const auto& [k, c] : by_step) {
      bs[std::to_string(k)] = {{"cases", c[0]},
                               {"success", Pct(c[1], c[0]) / 100.0},
                               {"valid_imagined", Pct(c[2], c[0]) / 100.0},
                               {"mask_iou_median", Median(iou_by_step[k])}};
    }
    m["by_step"] = bs;
    Json fc = Json::object();
    for (const auto& [k, v] : failures) fc[k] = v;
    m["failure_classes"] = fc;
    m["mask_iou_median"] = Median(iou);
    m["centroid_err_mm_median"] = Median(centroid);
    m["psnr_db_median"] = Median(psnr);
    m["plan_ms_median"] = Median(plan_ms);
    m["plan_ms_per_step_median"] = Median(plan_ms_step);
    m["closed_loop_ms_median"] = Median(total_ms);
    methods[name] = m;
  }
  results["methods"] = methods;
  Json brief = Json::array();
  for (const Json& r : runs) {
    brief.push_back({{"index", r["index"]},
                     {"scene", r["scene"]},
                     {"method", r["method"]},
                     {"status", r["plan"]["status"]},
                     {"steps", r["steps"].size()},
                     {"objects_outside_before", r["objects_outside_before"].size()},
                     {"imagined_success", r["imagined_success"]},
                     {"executed_success", r["executed_success"]},
                     {"failure_class", r["failure_class"]}});
  }
  results["runs"] = brief;
  return results;
}

void MergeBench(const std::vector<std::string>& dirs, const std::string& out) {
  std::vector<Json> runs;
  std::vector<std::string> method_order;
  std::map<int, bool> seen_index;
  std::vector<std::string> samples;
  uint64_t seed = 0;
  bool have_seed = false;
  for (const std::string& dir : dirs) {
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
      const std::string m = j["method"].get<std::string>();
      if (std::find(method_order.begin(), method_order.end(), m) == method_order.end()) {
        method_order.push_back(m);
      }
      seen_index[j["index"].get<int>()] = true;
      // The bench seed is in the scene name "random:<seed>:<index>".
      const std::string scene = j["scene"].get<std::string>();
      if (!have_seed && scene.rfind("random:", 0) == 0) {
        seed = std::stoull(scene.substr(7, scene.find(':', 7) - 7));
        have_seed = true;
      }
      runs.push_back(std::move(j));
    }
    for (const auto& e : fs::directory_iterator(dir + "/samples", ec))
      samples.push_back(e.path().string());
  }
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
  const Json results = AggregateRuns(runs, seed, static_cast<int>(seen_index.size()), order);
  MakeDirs(out);
  WriteJsonAtomic(out + "/results.json", results);
  const std::string md = ResultsMarkdown(results);
  WriteFileAtomic(out + "/results.md", md);
  WritePngAtomic(out + "/success_by_length.png", PlotSuccessByLength(results));
  WritePngAtomic(out + "/fidelity_by_step.png", PlotFidelityByStep(results));
  WriteFileAtomic(out + "/report.html", ReportHtml(results, md, samples));
}

}  // namespace simip::loop
