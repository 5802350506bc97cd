#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "core/image_codecs.h"
#include "loop/bench.h"

namespace simip::loop {
namespace {

std::string Percent(double fraction) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f%%", 100.0 * fraction);
  return b;
}

std::string Num(double v, const char* fmt = "%.3f") {
  char b[32];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}

const cv::Scalar kColors[] = {{180, 110, 30}, {40, 140, 230}, {60, 170, 60},
                              {50, 50, 210},  {150, 80, 160}, {120, 120, 120}};

std::string Base64(const std::vector<uchar>& data) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  size_t i = 0;
  for (; i + 2 < data.size(); i += 3) {
    const uint32_t v = (data[i] << 16) | (data[i + 1] << 8) | data[i + 2];
    out += t[v >> 18];
    out += t[(v >> 12) & 63];
    out += t[(v >> 6) & 63];
    out += t[v & 63];
  }
  if (i + 1 == data.size()) {
    const uint32_t v = data[i] << 16;
    out += t[v >> 18];
    out += t[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == data.size()) {
    const uint32_t v = (data[i] << 16) | (data[i + 1] << 8);
    out += t[v >> 18];
    out += t[(v >> 12) & 63];
    out += t[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

std::string ImgTag(const cv::Mat& img, int width_px) {
  std::vector<uchar> buf;
  EncodeImage(".jpg", img, buf, {cv::IMWRITE_JPEG_QUALITY, 85});
  return "<img style=\"width:" + std::to_string(width_px) + "px\" src=\"data:image/jpeg;base64," +
         Base64(buf) + "\">";
}

std::string Escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<')
      o += "&lt;";
    else if (c == '>')
      o += "&gt;";
    else if (c == '&')
      o += "&amp;";
    else
      o += c;
  }
  return o;
}

/// Axes with a y range [0, y_max], `n` x slots, title and labels; returns the plot rect.
cv::Rect Axes(cv::Mat& img, const std::string& title, const std::string& ylabel, int n,
              const std::vector<std::string>& xlabels, double y_max) {
  img = cv::Mat(480, 800, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Rect plot(70, 50, 560, 360);
  cv::putText(img, title, {70, 30}, cv::FONT_HERSHEY_SIMPLEX, 0.7, {0, 0, 0}, 1, cv::LINE_AA);
  for (int i = 0; i <= 5; ++i) {
    const int y = plot.y + plot.height - plot.height * i / 5;
    cv::line(img, {plot.x, y}, {plot.x + plot.width, y}, {225, 225, 225});
    cv::putText(img, Num(y_max * i / 5, "%.1f"), {20, y + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
                {0, 0, 0}, 1, cv::LINE_AA);
  }
  cv::rectangle(img, plot, {0, 0, 0});
  for (int i = 0; i < n; ++i) {
    const int x = plot.x + plot.width * (2 * i + 1) / (2 * n);
    cv::putText(img, xlabels[i], {x - 8, plot.y + plot.height + 20}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
                {0, 0, 0}, 1, cv::LINE_AA);
  }
  cv::putText(img, ylabel, {20, plot.y + plot.height + 45}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
              {0, 0, 0}, 1, cv::LINE_AA);
  return plot;
}

void Legend(cv::Mat& img, const std::vector<std::string>& names) {
  for (size_t i = 0; i < names.size(); ++i) {
    const int y = 70 + 24 * static_cast<int>(i);
    cv::rectangle(img, cv::Rect(645, y - 10, 14, 14), kColors[i % 6], cv::FILLED);
    cv::putText(img, names[i], {665, y + 2}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0}, 1,
                cv::LINE_AA);
  }
}

std::vector<std::string> MethodsOf(const Json& results) {
  std::vector<std::string> names;
  for (const auto& [name, m] : results["methods"].items()) names.push_back(name);
  return names;
}

/// `title` defaults to the folder name.
/// A captioned picture (caption as text, readable at any zoom); nothing if the file is missing.
std::string Figure(const std::string& file, int width_px, const std::string& caption) {
  if (!std::filesystem::exists(file)) return "";
  const cv::Mat img = ReadImageFile(file, cv::IMREAD_COLOR);
  if (img.empty()) return "";
  return "<figure>" + ImgTag(img, width_px) + "<figcaption>" + Escape(caption) +
         "</figcaption></figure>";
}

// A figure at its own size, as PNG (small text stays sharp), scrolling sideways when wider than
// the page: the planning tree.
std::string FullSizeFigure(const std::string& file, const std::string& caption) {
  if (!std::filesystem::exists(file)) return "";
  const cv::Mat img = ReadImageFile(file, cv::IMREAD_COLOR);
  if (img.empty()) return "";
  std::vector<uchar> buf;
  EncodeImage(".png", img, buf);
  return "<figure style=\"max-width:100%;overflow-x:auto\"><img style=\"width:" +
         std::to_string(img.cols) + "px;max-width:none\" src=\"data:image/png;base64," +
         Base64(buf) + "\"><figcaption>" + Escape(caption) + "</figcaption></figure>";
}

/// One run folder as a person reads it: the plan's text, the start, then one row per step
/// (heading with what happened; imagined after the step | imagined, actual and their
/// difference), the planning tree and the final state. Step headings come from run.json when
/// the folder has one (a run), else from the plan alone.
std::string SampleHtml(const std::string& dir, std::string title = "") {
  std::ostringstream h;
  if (title.empty()) title = std::filesystem::path(dir).filename().string();
  h << "<h2>" << Escape(title) << "</h2>";
  const std::string txt = dir + "/plan.txt";
  if (std::filesystem::exists(txt)) {
    std::ifstream f(txt);
    std::stringstream ss;
    ss << f.rdbuf();
    h << "<pre>" << Escape(ss.str()) << "</pre>";
  }
  Json run;
  if (std::filesystem::exists(dir + "/run.json")) {
    try {
      run = Json::parse(ReadFile(dir + "/run.json"));
    } catch (const std::exception&) {
    }
  }
  h << "<div class=\"row\">"
    << (std::filesystem::exists(dir + "/planner_view.png")
            ? Figure(dir + "/step_00.png", 384, "the start: the top camera's render") +
                  Figure(dir + "/planner_view.png", 384,
                         "what the planner saw: the top view made from the side cameras")
            : Figure(dir + "/step_00.png", 384, "the start: the render the planner saw"))
    << (std::filesystem::exists(dir + "/parse.png")
            ? Figure(dir + "/parse.png", 384,
                     "what perception made of it: compartments numbered, objects named")
            : std::string())
    << "</div>";
  for (int k = 1; k < 100; ++k) {
    char step[32], cmp[40], actual[40];
    std::snprintf(step, sizeof step, "/step_%02d.png", k);
    std::snprintf(cmp, sizeof cmp, "/compare_step_%02d.png", k);
    std::snprintf(actual, sizeof actual, "/actual_step_%02d.png", k);
    const bool has_step = std::filesystem::exists(dir + step);
    const bool has_cmp = std::filesystem::exists(dir + cmp);
    const bool has_actual = std::filesystem::exists(dir + actual);
    if (!has_step && !has_cmp && !has_actual) break;
    std::string heading = "Step " + std::to_string(k);
    if (run.contains("steps") && k <= static_cast<int>(run["steps"].size())) {
      const Json& st = run["steps"][k - 1];
      heading += ": " + st.value("object", std::string("?")) + " → " +
                 st.value("target", std::string("?")) + " — ";
      heading += st.value("executed_ok", false)
                     ? std::string("executed as planned")
                     : "failed: " + st.value("failure", std::string("?"));
      if (st.value("fidelity", false)) {
        char iou[48];
        std::snprintf(iou, sizeof iou, " (mask IoU %.3f)", st.value("mask_iou", 0.0));
        heading += iou;
      }
    }
    h << "<h3>" << Escape(heading) << "</h3><div class=\"row\">";
    if (has_actual) {
      h << Figure(dir + actual, 480,
                  "after the step (physics, re-rendered): green ring the grasp, red cross where "
                  "the plan sends that point");
    } else {
      h << Figure(dir + step, 320, "imagined after the step: moved object circled, target marked")
        << Figure(dir + cmp, 960,
                  "left: imagined · middle: actual (physics, re-rendered) · right: difference × "
                  "3; green ring the grasp, red cross where the plan sends that point");
    }
    h << "</div>";
  }
  h << "<div class=\"row\">" << Figure(dir + "/final.png", 384, "the final state (physics)")
    << "</div>"
    << FullSizeFigure(dir + "/tree.png",
                      "the planning tree at its own size (scroll sideways): one column per step, "
                      "tried branches, refused ones crossed with their conflict in pixels, the "
                      "chosen path dashed");
  return h.str();
}

const char* kStyle =
    "<style>body{font-family:sans-serif;margin:24px;max-width:1400px}table{border-collapse:"
    "collapse;margin:8px 0}td,th{border:1px solid #bbb;padding:3px 8px;font-size:13px}"
    "th{background:#eee;text-align:left}pre{white-space:pre-wrap}"
    ".row{display:flex;gap:12px;flex-wrap:wrap;align-items:flex-start}"
    "figure{margin:0}figcaption{font-size:14px;color:#333;max-width:960px;margin-top:4px}"
    "</style>";

}  // namespace

namespace {

/// "97.50% [95.1, 98.8]": a rate with its 95% Wilson interval.
std::string RateCi(const Json& m, const std::string& key) {
  std::string out = Percent(m[key].get<double>());
  if (m.contains(key + "_ci")) {
    char b[48];
    std::snprintf(b, sizeof b, " [%.1f, %.1f]", 100 * m[key + "_ci"][0].get<double>(),
                  100 * m[key + "_ci"][1].get<double>());
    out += b;
  }
  return out;
}

/// "97.50 (1.23)": mean (SD) over folds, in percent.
std::string MeanSd(const Json& v) {
  char b[48];
  std::snprintf(b, sizeof b, "%.2f (%.2f)", 100 * v[0].get<double>(), 100 * v[1].get<double>());
  return b;
}

}  // namespace

/// Appends " value |" (or " value |\n") to a table row. Not `row += " " + v + " |"`: GCC 12
/// warns -Wrestrict on that (a false positive in its inlined string copy).
void Cell(std::string& row, const std::string& v, const char* tail = "|") {
  row += ' ';
  row += v;
  row += ' ';
  row += tail;
}

std::string ResultsMarkdown(const Json& r) {
  std::ostringstream md;
  const int folds = r.value("folds", 1);
  const std::string set = r.value("scene_set", std::string("random"));
  md << "# simip bench results\n\n";
  md << "Seed " << r["seed"] << ", " << folds << (folds == 1 ? " fold" : " folds") << " of "
     << r["scenes"] << " `" << set << "` scenes, perception `" << r["perception"].get<std::string>()
     << "`"
     << (r.value("view", std::string("top")) != "top"
             ? " on the `" + r["view"].get<std::string>() + "` view"
             : std::string())
     << (r.value("box_layout", true) ? std::string() : " without the box's fitted layout")
     << (r.contains("options_hash")
             ? ", options hash `" + r["options_hash"].get<std::string>() + "`"
             : std::string())
     << ".\n\n"
        "**Executed success** is the strict judge, from the physics state after the plan ran: "
        "every object at rest in a compartment (whole footprint within its inner walls, bottom "
        "on the floor, not on a divider or rim) or inside a container that is itself packed; "
        "upright (tilt ≤ 10°) and lying/standing as planned; nothing off the table; and every "
        "executed step ended where the plan said (what physics had under the plan's place "
        "point). **In box (lenient)** is the old rule: every object's centre inside the box. "
        "**Imagined success**: nothing outside in the planner's final imagined scene and every "
        "step valid. Rates carry 95% Wilson intervals; with folds, the mean (SD) over folds is "
        "given as the paper's tables do. For `random`, 0-step cases are not applicable (the "
        "paper) and it is run "
        "several times per scene.\n\n";
  md << "## Summary\n\n| method | runs | plan success imagined | plan success executed | gap "
        "(points) | step success executed | in box (lenient) | objects packed (mean) |";
  if (folds > 1) md << " executed, mean (SD) over folds | imagined, mean (SD) | steps, mean (SD) |";
  md << " plan ms median (per step) |\n|---|---|---|---|---|---|---|---|";
  if (folds > 1) md << "---|---|---|";
  md << "---|\n";
  for (const auto& [name, m] : r["methods"].items()) {
    const double im = m["plan_success_imagined"].get<double>(),
                 ex = m["plan_success_executed"].get<double>();
    md << "| " << name << " | " << m["runs"] << " | " << RateCi(m, "plan_success_imagined") << " | "
       << RateCi(m, "plan_success_executed") << " | " << Num(100 * (im - ex), "%.2f") << " | "
       << RateCi(m, "step_success_executed") << " | " << Percent(m.value("in_box_executed", 0.0))
       << " | " << Percent(m.value("objects_packed_mean", 0.0)) << " |";
    if (folds > 1) {
      const Json& f = m["mean_sd_over_folds"];
      md << " " << MeanSd(f["plan_success_executed"]) << " | " << MeanSd(f["plan_success_imagined"])
         << " | " << MeanSd(f["step_success_executed"]) << " |";
    }
    md << " " << Num(m["plan_ms_median"].get<double>(), "%.1f") << " ("
       << Num(m["plan_ms_per_step_median"].get<double>(), "%.1f") << ") |\n";
  }
  md << "\n## Success by plan length (the paper's Table III)\n\n"
        "Plan length = objects the judge finds unpacked at the start, not counting those resting "
        "in another unpacked object.\n\n";
  md << "| method | | 0 step | 1 step | 2 steps | 3 steps | 4 steps | 5 steps | 6 steps | 7+ steps "
        "| total |\n";
  md << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [name, m] : r["methods"].items()) {
    std::string cases = "| " + name + " | total cases" + (folds > 1 ? " (all folds)" : "") + " |",
                imag = "| | success (imagined) |", exec = "| | success (executed) |",
                fold = "| | executed, mean (SD) over folds |";
    for (int len = 0; len <= 7; ++len) {
      const std::string key = std::to_string(len);
      const Json& b = m["by_length"][key];
      Cell(cases, std::to_string(b["cases"].get<int>()), "|");
      const bool any = b["cases"].get<int>() > 0;
      Cell(imag, (any ? Percent(b["success_imagined"].get<double>()) : std::string("–")), "|");
      Cell(exec, (any ? Percent(b["success"].get<double>()) : std::string("–")), "|");
      const Json& bl = m["mean_sd_over_folds"]["by_length_success"];
      Cell(fold, (bl.contains(key) ? MeanSd(bl[key]) : std::string("–")), "|");
    }
    Cell(cases, std::to_string(m.value("applicable_runs", m["runs"].get<int>())), "|\n");
    Cell(imag, Percent(m["plan_success_imagined"].get<double>()), "|\n");
    Cell(exec, Percent(m["plan_success_executed"].get<double>()), "|\n");
    Cell(fold, MeanSd(m["mean_sd_over_folds"]["plan_success_executed"]), "|\n");
    md << cases << imag << exec;
    if (folds > 1) md << fold;
  }
  md << "\n## Success by step index (the paper's Table IV)\n\n";
  md << "| method | | step 1 | step 2 | step 3 | step 4 | step 5 | step 6 | step 7+ | total |\n";
  md << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [name, m] : r["methods"].items()) {
    std::string cases = "| " + name + " | steps |", imag = "| | valid in imagination |",
                exec = "| | executed as planned |";
    for (int k = 1; k <= 7; ++k) {
      const std::string key = std::to_string(k);
      const bool any = m["by_step"].contains(key);
      Cell(cases, (any ? std::to_string(m["by_step"][key]["cases"].get<int>()) : std::string("0")),
           "|");
      Cell(imag,
           (any ? Percent(m["by_step"][key]["valid_imagined"].get<double>()) : std::string("–")),
           "|");
      Cell(exec, (any ? Percent(m["by_step"][key]["success"].get<double>()) : std::string("–")),
           "|");
    }
    md << cases << " " << m["steps"] << " |\n"
       << imag << " |\n"
       << exec << " " << Percent(m["step_success_executed"].get<double>()) << " |\n";
  }
  md << "\n## Imagination against physics\n\n"
        "Over executed steps whose moved object has a mask in imagination or in the render "
        "(an empty-vs-empty mask is not counted). PSNR (moved) is inside the union box of the "
        "moved objects' imagined and rendered masks. Agreement: how often `valid_in_imagination` "
        "equals `executed_ok`; correlation: Pearson r of step mask IoU with step success.\n\n"
        "| method | steps | mask IoU median | mask IoU p10 | centroid err median / p90 (mm) | "
        "PSNR frame median (dB) | PSNR moved median / p10 (dB) | agreement | IoU–success r |\n"
        "|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [name, m] : r["methods"].items()) {
    // A method that imagines nothing (random, a planner from elsewhere) has no figure here.
    const bool measured = m.value("fidelity_steps", 0) > 0;
    const auto fig = [&](const char* key, const char* fmt = "%.3f") {
      return measured ? Num(m.value(key, 0.0), fmt) : std::string("n/a");
    };
    md << "| " << name << " | " << m.value("fidelity_steps", 0) << " | " << fig("mask_iou_median")
       << " | " << fig("mask_iou_p10") << " | " << fig("centroid_err_mm_median", "%.1f") << " / "
       << fig("centroid_err_mm_p90", "%.1f") << " | " << fig("psnr_db_median", "%.1f") << " | "
       << fig("psnr_moved_db_median", "%.1f") << " / " << fig("psnr_moved_db_p10", "%.1f") << " | "
       << (measured ? Percent(m.value("imagination_physics_agreement", 0.0)) : std::string("n/a"))
       << " | " << fig("iou_step_success_correlation", "%.2f") << " |\n";
  }
  md << "\n## Why executed plans failed\n\n";
  md << "Classes: `planning` — the planner found no complete plan (its imagined result was not "
        "packed or a step invalid); `physics:<reason>` — an executed step did not end as "
        "planned: `grasp_missed` (nothing movable under the grasp point), `tipped` (more than "
        "10° from upright), `pose` (lying/standing other than planned), `moving` (not at rest "
        "after the settle limit), `missed_target` (not in the compartment or container that was "
        "under the plan's place point), `disturbed` (another object moved more than 15 mm), "
        "`dropped` (the grip gave way during the carry), `not_released`, `fell_off`; `judge:<why>` "
        "— every step went as planned but the final "
        "state breaks a rule of the strict judge for some object (e.g. `outside`: an object the "
        "planner took for packed is not, `on_divider`, `on_rim`, `straddling`, `on_object`); "
        "`perception` — a learned parse of the start that differs from the truth (a missed "
        "or ghost object, a wrong class or pose, a mask IoU below 0.8; `perception_audit` in "
        "the run file); `planner_error` — an external planner timed out, crashed or answered "
        "nonsense.\n\n";
  md << "| method | failed runs | classes |\n|---|---|---|\n";
  for (const auto& [name, m] : r["methods"].items()) {
    int total = 0;
    std::string classes;
    for (const auto& [k, v] : m["failure_classes"].items()) {
      total += v.get<int>();
      classes += (classes.empty() ? "" : ", ") + k + " " + std::to_string(v.get<int>());
    }
    md << "| " << name << " | " << total << " | " << (classes.empty() ? "–" : classes) << " |\n";
  }
  bool any_audit = false;
  for (const auto& [name, m] : r["methods"].items())
    any_audit |= m.contains("perception_by_outcome");
  if (any_audit) {
    md << "\n## Perception on successful and failed plans (the paper's Table V)\n\n"
          "The parse of each run's start scene against the renderer's labels: detection "
          "AP@[.50:.95] "
          "of the layers' boxes, mean mask IoU of the objects (each matched to at most one layer; "
          "0 if missed), mean IoU of the four affordance bits. Mean (SD) over runs.\n\n"
          "| method | | successful plans | failed plans |\n|---|---|---|---|\n";
    for (const auto& [name, m] : r["methods"].items()) {
      if (!m.contains("perception_by_outcome")) continue;
      const Json& t = m["perception_by_outcome"];
      const auto cell = [&](const char* key, const char* side) {
        char b[64];
        std::snprintf(b, sizeof b, "%.2f%% (%.2f%%)",
                      100 * t[key][std::string(side) + "_mean"].get<double>(),
                      100 * t[key][std::string(side) + "_sd"].get<double>());
        return std::string(b);
      };
      md << "| " << name << " | runs | " << t["successful_runs"] << " | " << t["failed_runs"]
         << " |\n";
      md << "| | detection mAP | " << cell("detection_map", "successful") << " | "
         << cell("detection_map", "failed") << " |\n";
      md << "| | instance mIoU | " << cell("instance_miou", "successful") << " | "
         << cell("instance_miou", "failed") << " |\n";
      md << "| | affordance mIoU | " << cell("affordance_miou", "successful") << " | "
         << cell("affordance_miou", "failed") << " |\n";
    }
  }
  return md.str();
}

/// A small text label centred at x.
void Label(cv::Mat& img, const std::string& t, int x, int y, double size, cv::Scalar c) {
  int base = 0;
  const cv::Size sz = cv::getTextSize(t, cv::FONT_HERSHEY_SIMPLEX, size, 1, &base);
  cv::putText(img, t, cv::Point(x - sz.width / 2, y), cv::FONT_HERSHEY_SIMPLEX, size, c, 1,
              cv::LINE_AA);
}

constexpr int kFewCases = 10;

cv::Mat PlotSuccessByLength(const Json& r) {
  const std::vector<std::string> names = MethodsOf(r);
  std::vector<std::string> x;
  for (int i = 0; i <= 7; ++i) x.push_back(i == 7 ? "7+" : std::to_string(i));
  cv::Mat img;
  const cv::Rect p = Axes(img, "Executed plan success by plan length",
                          "plan length (steps); bars: success rate, n = cases; hatched: fewer "
                          "than 10 cases; 'no cases': an empty bin",
                          8, x, 1.0);
  const int slot = p.width / 8, bw = std::max(3, (slot - 10) / std::max<int>(1, names.size()));
  for (size_t m = 0; m < names.size(); ++m) {
    for (int len = 0; len <= 7; ++len) {
      const Json& b = r["methods"][names[m]]["by_length"][std::to_string(len)];
      const int n = b["cases"].get<int>();
      const int x0 = p.x + slot * len + 5 + bw * static_cast<int>(m);
      if (n == 0) {
        // Visibly empty: an outline at the axis and a note, not a missing bar that reads as 0%.
        cv::rectangle(img, cv::Rect(x0, p.y + p.height - 3, bw - 1, 3), kColors[m % 6], 1);
        Label(img, "-", x0 + bw / 2, p.y + p.height - 8, 0.4, cv::Scalar(90, 90, 90));
        continue;
      }
      const int h = static_cast<int>(p.height * b["success"].get<double>());
      const cv::Rect bar(x0, p.y + p.height - h, bw - 1, std::max(h, 1));
      if (n < kFewCases) {
        // Few cases: hatched outline, the rate is not to be trusted.
        cv::rectangle(img, bar, kColors[m % 6], 1);
        for (int yy = bar.y + bar.height; yy > bar.y; yy -= 6) {
          cv::line(img, cv::Point(bar.x, yy),
                   cv::Point(bar.x + bar.width, std::max(bar.y, yy - bar.width)), kColors[m % 6], 1,
                   cv::LINE_AA);
        }
      } else {
        cv::rectangle(img, bar, kColors[m % 6], cv::FILLED);
      }
      Label(img, std::to_string(n), x0 + bw / 2, bar.y - 4, 0.32, cv::Scalar(40, 40, 40));
    }
  }
  for (int len = 0; len <= 7; ++len) {
    bool any = false;
    for (const auto& nm : names)
      any |= r["methods"][nm]["by_length"][std::to_string(len)]["cases"].get<int>() > 0;
    if (!any) {
      Label(img, "no cases", p.x + slot * len + slot / 2, p.y + p.height / 2, 0.4,
            cv::Scalar(90, 90, 90));
    }
  }
  Legend(img, names);
  return img;
}

cv::Mat PlotFidelityByStep(const Json& r) {
  // Median mask IoU of the moved object, imagined vs rendered after execution (thick), and the
  // executed step success rate (thin), by step index; n = steps; hollow points rest on fewer
  // than 10 steps.
  const std::vector<std::string> names = MethodsOf(r);
  std::vector<std::string> x;
  for (int i = 1; i <= 7; ++i) x.push_back(i == 7 ? "7+" : std::to_string(i));
  cv::Mat img;
  const cv::Rect p = Axes(img, "Fidelity by step: median mask IoU (thick), step success (thin)",
                          "step index; n = steps; hollow points: fewer than 10 steps", 7, x, 1.0);
  for (size_t m = 0; m < names.size(); ++m) {
    std::vector<cv::Point> iou, ok;
    std::vector<int> counts;
    const Json& bs = r["methods"][names[m]]["by_step"];
    for (int k = 1; k <= 7; ++k) {
      const std::string key = std::to_string(k);
      if (!bs.contains(key)) continue;
      const int xx = p.x + p.width * (2 * (k - 1) + 1) / 14;
      iou.emplace_back(
          xx,
          p.y + p.height - static_cast<int>(p.height * bs[key]["mask_iou_median"].get<double>()));
      ok.emplace_back(
          xx, p.y + p.height - static_cast<int>(p.height * bs[key]["success"].get<double>()));
      counts.push_back(bs[key]["cases"].get<int>());
    }
    cv::polylines(img, iou, false, kColors[m % 6], 3, cv::LINE_AA);
    cv::polylines(img, ok, false, kColors[m % 6], 1, cv::LINE_AA);
    for (size_t i = 0; i < iou.size(); ++i) {
      const bool few = counts[i] < kFewCases;
      cv::circle(img, iou[i], 4, kColors[m % 6], few ? 1 : cv::FILLED, cv::LINE_AA);
      if (m == 0) {
        Label(img, "n=" + std::to_string(counts[i]), iou[i].x, p.y + p.height - 6, 0.32,
              cv::Scalar(40, 40, 40));
      }
    }
  }
  Legend(img, names);
  return img;
}

std::string ReportHtml(const Json& results, const std::string& markdown,
                       const std::vector<std::string>& sample_dirs) {
  std::ostringstream h;
  h << "<!doctype html><html><head><meta charset=\"utf-8\"><title>simip bench report</title>"
    << kStyle << "</head><body>";
  h << "<h1>simip bench report</h1>";
  // Render the markdown tables as HTML tables, other lines as paragraphs/headings.
  std::istringstream in(markdown);
  std::string line;
  bool in_table = false;
  while (std::getline(in, line)) {
    if (line.rfind("|", 0) == 0) {
      if (line.find("---") != std::string::npos) continue;
      if (!in_table) h << "<table>";
      in_table = true;
      h << "<tr>";
      std::string cell;
      std::istringstream cells(line.substr(1));
      while (std::getline(cells, cell, '|')) h << "<td>" << Escape(cell) << "</td>";
      h << "</tr>";
      continue;
    }
    if (in_table) h << "</table>";
    in_table = false;
    if (line.rfind("# ", 0) == 0) continue;
    if (line.rfind("## ", 0) == 0) {
      h << "<h2>" << Escape(line.substr(3)) << "</h2>";
    } else if (!line.empty()) {
      h << "<p>" << Escape(line) << "</p>";
    }
  }
  if (in_table) h << "</table>";
  h << "<h2>Plots</h2><div class=\"row\">" << ImgTag(PlotSuccessByLength(results), 640)
    << ImgTag(PlotFidelityByStep(results), 640) << "</div>";
  h << "<h2>Sample scenes: imagined plan beside execution</h2>";
  for (const std::string& dir : sample_dirs) h << SampleHtml(dir);
  h << "</body></html>\n";
  return h.str();
}

std::string RunReportHtml(const Json& run, const std::string& dir) {
  std::ostringstream h;
  h << "<!doctype html><html><head><meta charset=\"utf-8\"><title>simip run</title>" << kStyle
    << "</head><body><h1>simip run: " << Escape(run["scene"].get<std::string>()) << "</h1>";
  const auto row = [&](const char* k, const std::string& v) {
    h << "<tr><th>" << k << "</th><td>" << Escape(v) << "</td></tr>";
  };
  h << "<table>";
  row("method", run["method"].get<std::string>());
  row("perception", run.value("perception", std::string()));
  row("plan status", run["plan"]["status"].get<std::string>());
  row("imagined success", run["imagined_success"].dump());
  row("executed success (strict judge)", run["executed_success"].dump());
  row("in box (lenient)", run.value("in_box_executed", false) ? "true" : "false");
  row("failure class", run["failure_class"].get<std::string>());
  if (run.contains("planner_error")) row("planner error", run["planner_error"].get<std::string>());
  h << "</table>";
  h << "<table><tr><th>step</th><th>object</th><th>target</th><th>executed ok</th>"
       "<th>failure</th><th>ended in</th><th>mask IoU</th><th>centroid err (mm)</th>"
       "<th>PSNR (dB)</th></tr>";
  for (const Json& s : run["steps"]) {
    const bool fid = s.value("fidelity", false);
    h << "<tr><td>" << s["index"] << "</td><td>" << Escape(s["object"].get<std::string>())
      << "</td><td>" << Escape(s["target"].get<std::string>()) << "</td><td>" << s["executed_ok"]
      << "</td><td>" << Escape(s["failure"].get<std::string>()) << "</td><td>"
      << Escape(s.value("ended_in", std::string())) << "</td><td>"
      << (fid ? Num(s["mask_iou"].get<double>()) : "–") << "</td><td>"
      << (fid ? Num(s["centroid_err_mm"].get<double>(), "%.1f") : "–") << "</td><td>"
      << (fid ? Num(s["psnr_db"].get<double>(), "%.1f") : "–") << "</td></tr>";
  }
  h << "</table>";
  // The judge's verdict on every object at the end (what `simip judge` prints).
  if (run.contains("final_state")) {
    h << "<h2>Objects at the end (strict judge)</h2><table><tr><th>object</th><th>asset</th>"
         "<th>verdict</th><th>where</th><th>pose</th><th>tilt (°)</th></tr>";
    for (const Json& o : run["final_state"]) {
      const bool packed = o.value("packed", false);
      const std::string kind = o.value("kind", std::string());
      const std::string where = o.value("container", std::string());
      h << "<tr><td>" << Escape(o.value("name", std::string())) << "</td><td>"
        << Escape(o.value("asset", std::string())) << "</td><td>"
        << (packed ? std::string("packed")
                   : std::string("not packed: ").append(Escape(o.value("why", std::string()))))
        << "</td><td>" << Escape(where.empty() ? kind : kind + " " + where) << "</td><td>"
        << Escape(o.value("lying", std::string())) << " (planned "
        << Escape(o.value("expected_lying", std::string())) << ")</td><td>"
        << Num(o.value("tilt_deg", 0.0), "%.1f") << "</td></tr>";
    }
    h << "</table>";
  }
  h << SampleHtml(dir, "Plan (imagined) and execution (physics)") << "</body></html>\n";
  return h.str();
}

}  // namespace simip::loop
