// `simip check`: a folder of scenario files planned, executed and judged against their
// `expect` blocks, one line each, JUnit XML for CI.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <tuple>

#include "app/commands.h"
#include "core/errors.h"
#include "core/io.h"
#include "loop/expect.h"
#include "loop/external_planner.h"
#include "loop/planner_view.h"
#include "planner/perception_factory.h"
#include "planner/pose_dictionary.h"
#include "sim/render/renderer.h"

namespace simip::app {
namespace fs = std::filesystem;
namespace {

struct Scenario {
  std::string file;
  std::string name;  ///< file stem
  sim::SceneSpec scene;
  std::string error;  ///< malformed: the loader's lines
};

std::string XmlEscape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '&':
        o += "&amp;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

/// The method the scenarios are judged as: --method, or "external" with --planner-cmd.
std::string MethodName(const CheckArgs& args) {
  return args.planner_cmd.empty() ? args.method : "external";
}

/// One scenario's outcome, as the worker writes it.
Json RunOne(const Scenario& s, const CheckArgs& args, const sim::AssetCatalogue& catalogue,
            const planner::PoseDictionary& dict, sim::Renderer& renderer) {
  const auto t0 = std::chrono::steady_clock::now();
  auto method = loop::MethodFromName(args.method);
  loop::LoopOptions lo;
  lo.method = *method;
  lo.seed = args.common.seed;
  lo.timing = !args.no_timing;
  lo.keep_images = !args.common.out.empty();
  lo.perception = args.perception;
  lo.completion = args.completion;
  lo.view = args.view;
  lo.box_layout = args.box_layout == "on";
  lo.unknown_objects = args.unknown_objects == "on";
  lo.models_dir = args.models.empty() ? DefaultModelsDir() : args.models;
  lo.scale = args.scale;
  std::tie(lo.noise_pos_mm, lo.noise_yaw_deg) = ParseNoise("--exec-noise", args.exec_noise);
  const std::string method_name = MethodName(args);
  // An external planner's files: kept beside the run with --out, else in a scratch folder.
  const std::string scratch =
      !args.common.out.empty()
          ? args.common.out + "/" + s.name + "/planner"
          : (fs::temp_directory_path() / ("simip-check-" + std::to_string(getpid()) + "-" + s.name))
                .string();
  if (!args.planner_cmd.empty()) {
    lo.external = loop::CommandPlanner(args.planner_cmd, scratch, args.planner_timeout);
  }
  const loop::RunResult run = loop::RunClosedLoop(s.scene, catalogue, &dict, renderer, lo);
  if (lo.external && args.common.out.empty()) fs::remove_all(scratch);
  const loop::ExpectVerdict v =
      loop::CheckExpect(s.scene.expect.For(method_name), run, args.enforce_time);
  if (!args.common.out.empty()) loop::WriteRunOutputs(args.common.out + "/" + s.name, run);
  const double secs =
      args.no_timing ? 0.0
                     : std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return {{"file", s.file},
          {"name", s.name},
          {"method", method_name},
          {"ok", v.ok},
          {"known_failure", s.scene.expect.For(method_name).known_failure.value_or("")},
          {"why", v.why},
          {"over_time", v.over_time},
          {"failure_class", run.failure_class},
          {"plan_status", planner::PlanStatusName(run.plan.status)},
          {"steps", run.steps.size()},
          {"executed_success", run.executed_success},
          {"plan_ms", run.plan_ms},
          {"seconds", secs}};
}

}  // namespace

int RunCheck(const CheckArgs& args) {
  if (!loop::MethodFromName(args.method)) {
    throw InputError("--method", 0, "", "unknown method '" + args.method + "'");
  }
  if (args.perception != "oracle" && args.perception != "learned" &&
      args.perception != "learned-rgbd" && args.perception != "learned-flat") {
    throw InputError("--perception", 0, "",
                     "unknown perception '" + args.perception +
                         "' (oracle, learned, learned-rgbd, learned-flat)");
  }
  // The loop's options are checked here, once, as `run` checks them (not in every worker).
  planner::CheckCompletion(args.completion);
  ParseNoise("--exec-noise", args.exec_noise);
  loop::PlannerView(args.view, args.planner_cmd.empty() ? args.perception : "external",
                    args.models.empty() ? DefaultModelsDir() : args.models, args.scale);
  const auto& catalogue = Catalogue(args.common);
  std::vector<Scenario> all;
  for (const std::string& f : ScenarioFiles(args.paths)) {
    Scenario s;
    s.file = f;
    s.name = fs::path(f).stem().string();
    try {
      s.scene = sim::LoadScene(f, catalogue);
      if (!s.scene.has_expect) continue;  // a scene, not a scenario
    } catch (const InputError& e) {
      for (const auto& p : e.problems()) s.error += (s.error.empty() ? "" : "\n") + p.ToString();
    }
    all.push_back(std::move(s));
  }
  if (all.empty()) throw InputError(args.paths.front(), 0, "", "no scenario (scene with expect)");

  const std::string posedict = args.posedict.empty() ? DefaultPosedictDir() : args.posedict;
  planner::PoseDictionary::Load(posedict);  // fail early with a clear message
  const std::string tmp =
      (args.common.out.empty() ? fs::temp_directory_path().string() : args.common.out) +
      "/.check-" + std::to_string(getpid());
  MakeDirs(tmp);
  std::vector<size_t> todo;
  for (size_t i = 0; i < all.size(); ++i) {
    if (all[i].error.empty()) todo.push_back(i);
  }
  // Worker processes (each its own GL context), scenarios dealt round-robin.
  const int jobs = std::max(1, std::min<int>(args.jobs, static_cast<int>(todo.size())));
  std::vector<pid_t> pids;
  for (int w = 0; w < jobs; ++w) {
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("fork failed");
    if (pid == 0) {
      int rc = 0;
      try {
        const planner::PoseDictionary dict = planner::PoseDictionary::Load(posedict);
        sim::Renderer renderer(catalogue);
        for (size_t k = static_cast<size_t>(w); k < todo.size(); k += static_cast<size_t>(jobs)) {
          const size_t i = todo[k];
          WriteJsonAtomic(tmp + "/" + std::to_string(i) + ".json",
                          RunOne(all[i], args, catalogue, dict, renderer));
        }
      } catch (const std::exception& e) {
        std::fprintf(stderr, "error: check worker %d: %s\n", w, e.what());
        rc = 1;
      }
      std::fflush(nullptr);
      _exit(rc);
    }
    pids.push_back(pid);
  }
  int worker_failed = 0;
  for (pid_t pid : pids) {
    int status = 0;
    waitpid(pid, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) ++worker_failed;
  }

  // Report in file order.
  int passed = 0, failed = 0, errors = 0;
  double total_s = 0;
  std::ostringstream cases, html_rows;
  for (size_t i = 0; i < all.size(); ++i) {
    const Scenario& s = all[i];
    const std::string rel = s.file;
    if (!s.error.empty()) {
      ++errors;
      std::printf("ERROR %s\n", s.error.c_str());
      cases << "    <testcase classname=\"simip." << XmlEscape(MethodName(args)) << "\" name=\""
            << XmlEscape(s.name) << "\" file=\"" << XmlEscape(rel) << "\" time=\"0\">\n"
            << "      <error message=\"malformed scenario\" type=\"input\">" << XmlEscape(s.error)
            << "</error>\n    </testcase>\n";
      html_rows << "<tr><td>" << XmlEscape(s.name) << "</td><td>error</td><td>"
                << XmlEscape(s.error) << "</td></tr>\n";
      continue;
    }
    const std::string rf = tmp + "/" + std::to_string(i) + ".json";
    Json r;
    try {
      r = Json::parse(ReadFile(rf));
    } catch (const std::exception&) {
      ++errors;
      std::printf("ERROR %s: the run did not finish\n", s.file.c_str());
      cases << "    <testcase classname=\"simip." << XmlEscape(MethodName(args)) << "\" name=\""
            << XmlEscape(s.name) << "\" file=\"" << XmlEscape(rel) << "\" time=\"0\">\n"
            << "      <error message=\"the run did not finish\" type=\"crash\"/>\n"
            << "    </testcase>\n";
      continue;
    }
    const bool ok = r["ok"].get<bool>();
    const double secs = r["seconds"].get<double>();
    total_s += secs;
    char time[32];
    std::snprintf(time, sizeof time, "%.3f", secs);
    const std::string fc = r["failure_class"].get<std::string>();
    const std::string why = r["why"].get<std::string>();
    if (ok) {
      ++passed;
      const std::string how = r["executed_success"].get<bool>() ? "executed"
                              : !r["known_failure"].get<std::string>().empty()
                                  ? "known failure " + fc
                                  : "not executed, as expected (" + fc + ")";
      std::printf("PASS  %-28s %s, %d steps, %s (%s s)\n", s.name.c_str(),
                  r["plan_status"].get<std::string>().c_str(), r["steps"].get<int>(), how.c_str(),
                  time);
    } else {
      ++failed;
      std::printf("FAIL  %-28s %s%s%s (%s s)\n", s.name.c_str(), why.c_str(),
                  fc.empty() ? "" : " [", fc.empty() ? "" : (fc + "]").c_str(), time);
    }
    if (r["over_time"].get<bool>() && !args.enforce_time) {
      std::printf("      %s: plan took %.0f ms, over its max_plan_ms (not enforced)\n",
                  s.name.c_str(), r["plan_ms"].get<double>());
    }
    cases << "    <testcase classname=\"simip." << XmlEscape(MethodName(args)) << "\" name=\""
          << XmlEscape(s.name) << "\" file=\"" << XmlEscape(rel) << "\" time=\"" << time << "\">\n";
    if (!ok) {
      cases << "      <failure message=\"" << XmlEscape(why) << "\" type=\""
            << XmlEscape(fc.empty() ? "expectation" : fc) << "\">" << XmlEscape(why)
            << "</failure>\n";
    }
    cases << "    </testcase>\n";
    html_rows << "<tr><td><a href=\"" << XmlEscape(s.name) << "/report.html\">" << XmlEscape(s.name)
              << "</a></td><td>" << (ok ? "pass" : "FAIL") << "</td><td>"
              << XmlEscape(why.empty() ? fc : why) << "</td></tr>\n";
  }
  std::error_code ec;
  fs::remove_all(tmp, ec);
  const int total = passed + failed + errors;
  std::printf("%d scenarios: %d passed, %d failed, %d errors (method %s)\n", total, passed, failed,
              errors, MethodName(args).c_str());
  if (!args.junit.empty()) {
    char t[32];
    std::snprintf(t, sizeof t, "%.3f", total_s);
    std::ostringstream x;
    x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<testsuites name=\"simip check\" tests=\"" << total << "\" failures=\"" << failed
      << "\" errors=\"" << errors << "\" time=\"" << t << "\">\n"
      << "  <testsuite name=\"simip check (" << XmlEscape(MethodName(args)) << ")\" tests=\""
      << total << "\" failures=\"" << failed << "\" errors=\"" << errors
      << "\" skipped=\"0\" time=\"" << t << "\">\n"
      << cases.str() << "  </testsuite>\n</testsuites>\n";
    WriteFileAtomic(args.junit, x.str());
  }
  if (!args.common.out.empty()) {
    WriteFileAtomic(args.common.out + "/report.html",
                    "<!doctype html><meta charset=\"utf-8\"><title>simip check</title>"
                    "<style>body{font-family:sans-serif}td,th{border:1px solid #bbb;padding:3px "
                    "8px}table{border-collapse:collapse}</style><h1>simip check</h1><p>" +
                        std::to_string(passed) + " passed, " + std::to_string(failed) +
                        " failed, " + std::to_string(errors) +
                        " errors</p><table><tr><th>scenario</th><th>verdict</th><th>why</th></tr>" +
                        html_rows.str() + "</table>");
  }
  if (worker_failed) std::fprintf(stderr, "error: %d check worker(s) failed\n", worker_failed);
  if (errors) return 2;
  return failed || worker_failed ? 1 : 0;
}

}  // namespace simip::app
