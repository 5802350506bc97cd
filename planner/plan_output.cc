#include "planner/plan_output.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <opencv2/imgproc.hpp>
#include <sstream>

namespace simip::planner {
namespace {

Json Box(const cv::Rect& r) { return Json::array({r.x, r.y, r.width, r.height}); }

double Round(double v, double unit) { return std::round(v / unit) * unit; }

Json Point(const Eigen::Vector3d& p) {
  return Json::array({Round(p.x(), 1e-4), Round(p.y(), 1e-4), Round(p.z(), 1e-4)});
}

/// Degrees as a whole number when they are one, else to a tenth.
Json Degrees(double d) {
  const double r = Round(d, 0.1);
  if (std::abs(r - std::round(r)) < 1e-9) return Json(static_cast<int>(std::lround(r)));
  return Json(r);
}

/// Degrees as text: whole when they are, else to a tenth.
std::string DegText(double d) {
  const Json j = Degrees(d);
  return j.dump();
}

std::string ShortTarget(const PlanStep& s) {
  if (s.target_class == "compartment") {
    const size_t slash = s.target.rfind('/');
    return slash == std::string::npos ? s.target : s.target.substr(slash + 1);
  }
  return s.target;
}

std::string Mm(double metres) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.0f", metres * 1000.0);
  return std::string(buf) == "-0" ? "0" : buf;
}

void DrawDashedRect(cv::Mat& img, cv::Rect r, cv::Scalar color, int thickness) {
  const int dash = 8;
  auto line = [&](cv::Point a, cv::Point b) {
    const double len = cv::norm(b - a);
    const int n = std::max(1, static_cast<int>(len / dash));
    for (int i = 0; i < n; i += 2) {
      const cv::Point p = a + (b - a) * (static_cast<double>(i) / n);
      const cv::Point q = a + (b - a) * (std::min(1.0, static_cast<double>(i + 1) / n));
      cv::line(img, p, q, color, thickness, cv::LINE_AA);
    }
  };
  const cv::Point tl = r.tl(), br = r.br() - cv::Point(1, 1);
  line(tl, {br.x, tl.y});
  line({br.x, tl.y}, br);
  line(br, {tl.x, br.y});
  line({tl.x, br.y}, tl);
}

void Annotate(cv::Mat& img, const cv::Rect& placed, cv::Point target, double scale) {
  const cv::Point c(placed.x + placed.width / 2, placed.y + placed.height / 2);
  const int radius = static_cast<int>(0.5 * std::hypot(placed.width, placed.height) * scale) + 4;
  const int th = std::max(1, static_cast<int>(std::lround(3 * scale)));
  const cv::Point cs(static_cast<int>(c.x * scale), static_cast<int>(c.y * scale));
  cv::circle(img, cs, radius, cv::Scalar(0, 0, 255), th, cv::LINE_AA);
  const cv::Point t(static_cast<int>(target.x * scale), static_cast<int>(target.y * scale));
  const int len = std::max(12, static_cast<int>(60 * scale));
  cv::arrowedLine(img, t + cv::Point(len, -len), t, cv::Scalar(0, 200, 0), th + 1, cv::LINE_AA, 0,
                  0.3);
}

}  // namespace

cv::Mat RenderParse(const ParsedScene& scene) {
  cv::Mat img = scene.ComposeRgb();
  if (img.empty()) return img;
  img = img * 0.55 + cv::Scalar::all(0.45 * 255);
  // Compartments: each part number its own hue, numbered at its centroid.
  const cv::Mat& part = scene.part.empty() ? scene.background_part : scene.part;
  double max_part = 0;
  if (!part.empty()) cv::minMaxLoc(part, nullptr, &max_part);
  for (int k = 1; k <= static_cast<int>(max_part); ++k) {
    const cv::Mat m = part == k;
    const cv::Moments mo = cv::moments(m, true);
    if (mo.m00 <= 0) continue;
    cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar((k * 47) % 180, 160, 230)), bgr;
    cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
    const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
    cv::Mat tint(img.size(), CV_8UC3, cv::Scalar(c[0], c[1], c[2]));
    cv::Mat blend;
    cv::addWeighted(img, 0.5, tint, 0.5, 0, blend);
    blend.copyTo(img, m);
    const cv::Point at(static_cast<int>(mo.m10 / mo.m00) - 6,
                       static_cast<int>(mo.m01 / mo.m00) + 6);
    cv::putText(img, std::to_string(k), at, cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 2,
                cv::LINE_AA);
  }
  // Objects: outline and name (and "v" when standing).
  for (int id : scene.DrawOrder()) {
    const Layer* l = scene.Find(id);
    if (!l || l->rendered.mask.empty()) continue;
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(l->rendered.mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE,
                     l->bbox.tl());
    cv::drawContours(img, contours, -1, cv::Scalar(0, 0, 200), 2, cv::LINE_AA);
    const std::string label = l->name + (l->vertical ? " (v)" : "");
    cv::putText(img, label, cv::Point(l->bbox.x, std::max(12, l->bbox.y - 4)),
                cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 120), 1, cv::LINE_AA);
  }
  return img;
}

Json PlanToJson(const Plan& plan, bool extras) {
  Json j;
  j["format"] = kPlanFormat;
  j["status"] = PlanStatusName(plan.status);
  j["method"] = plan.method;
  j["perception"] = plan.perception;
  j["completion"] = plan.completion;
  j["seed"] = plan.seed;
  j["objects_outside"] = plan.objects_outside;
  Json steps = Json::array();
  for (const PlanStep& s : plan.steps) {
    Json st;
    st["action"] = s.action;
    st["object"] = s.object;
    st["class"] = ClassName(s.cls);
    st["rotate_deg"] = Degrees(s.rotate_deg);
    st["flip"] = s.flip;
    if (s.flip)
      st["flip_axis"] =
          Json::array({Round(s.flip_axis.x(), 1e-4), Round(s.flip_axis.y(), 1e-4), 0.0});
    st["target"] = s.target;
    st["grasp_bbox"] = Box(s.grasp_bbox);
    st["place_bbox"] = Box(s.place_bbox);
    st["place_px"] = Json::array({s.place_px.x, s.place_px.y});
    st["place_world"] = Point(s.place_world);
    st["grasp_world"] = Point(s.grasp_world);
    st["place_gripper_world"] = Point(s.place_gripper_world);
    st["object_world"] = Point(s.object_world);
    st["release_height_m"] = Round(s.release_height_m, 1e-4);
    st["conflict_px"] = s.conflict_px;
    st["conflict_rule"] = s.conflict_rule;
    st["threshold_px"] = plan.threshold_px;
    st["verdict"] = s.verdict;
    st["image"] = s.image;
    if (extras) {
      st["target_class"] = s.target_class;
      st["placed_bbox"] = Box(s.placed_bbox);
      st["valid"] = s.valid;
    }
    steps.push_back(st);
  }
  j["steps"] = steps;
  j["timing_ms"] = {{"perception", Round(plan.timing_ms.perception, 0.01)},
                    {"search", Round(plan.timing_ms.search, 0.01)},
                    {"total", Round(plan.timing_ms.total, 0.01)}};
  if (extras) {
    j["objects_remaining"] = plan.remaining;
    j["imagined_success"] = plan.imagined_success();
    j["checks"] = plan.checks;
    j["nodes"] = plan.nodes;
    j["restarts"] = plan.restarts;
    j["conflict_threshold_px"] = plan.threshold_px;
  }
  return j;
}

std::string PlanToText(const Plan& plan) {
  std::ostringstream out;
  // A plan from elsewhere (simip execute, --planner-cmd) has only points: no Algorithm 1 lines
  // (they name image boxes) and short sentences.
  const bool external = plan.scenes.empty();
  for (size_t k = 0; k < plan.steps.size() && !external; ++k) {
    const PlanStep& s = plan.steps[k];
    const std::string image = "image_" + std::to_string(k + 1);
    out << "Grasp(\"" << ClassName(s.cls) << "\", Bbox(\"" << s.object << "\", \"" << image
        << "\"))\n";
    if (s.flip) out << "Flip(\"" << s.object << "\")\n";
    if (s.rotate_deg != 0)
      out << "Rotate(\"" << s.object << "\", " << DegText(s.rotate_deg) << ")\n";
    out << "Place_at(\"" << s.target_class << "\", Bbox(\"" << ShortTarget(s) << "\", \"" << image
        << "\"))\n";
  }
  if (!plan.steps.empty() && !external) out << "\n";
  for (size_t k = 0; k < plan.steps.size(); ++k) {
    const PlanStep& s = plan.steps[k];
    if (external) {
      out << "Step " << (k + 1) << ": pick up " << (s.object.empty() ? "what is" : s.object)
          << " at (" << Mm(s.grasp_world.x()) << ", " << Mm(s.grasp_world.y()) << ") mm";
      if (s.flip) out << ", flip it onto its other side";
      if (s.rotate_deg != 0) out << ", rotate it by " << DegText(s.rotate_deg) << " degrees";
      out << " and put it down at (" << Mm(s.place_world.x()) << ", " << Mm(s.place_world.y())
          << ") mm" << (s.target.empty() ? "" : " (" + s.target + ")") << ".\n";
      continue;
    }
    out << "Step " << (k + 1) << ": pick up " << s.object << " (" << ClassName(s.cls) << ", "
        << Mm(s.size_mm.x() / 1000.0) << " x " << Mm(s.size_mm.y() / 1000.0) << " mm) at ("
        << Mm(s.grasp_world.x()) << ", " << Mm(s.grasp_world.y()) << ") mm";
    if (s.flip) out << ", flip it onto its other side";
    if (s.rotate_deg != 0)
      out << ", rotate it by " << DegText(s.rotate_deg) << " degrees counter-clockwise";
    const bool into =
        s.target_class != "compartment" && s.target_class != "table" && s.target_class != "plate";
    out << " and place it " << (into ? "into " : "in ") << s.target << " at ("
        << Mm(s.place_world.x()) << ", " << Mm(s.place_world.y()) << ") mm";
    if (!s.valid) out << " (invalid: " << s.verdict << ", conflict " << s.conflict_px << " px)";
    out << ".\n";
  }
  switch (plan.status) {
    case PlanStatus::kSolved:
      out << "Status: solved, no object is left outside the box.\n";
      break;
    case PlanStatus::kAlreadyPacked:
      out << "Status: already packed, no object is outside the box; nothing to do.\n";
      break;
    case PlanStatus::kNoValidAction:
    case PlanStatus::kTimeout: {
      out << "Status: " << PlanStatusName(plan.status);
      if (!plan.remaining.empty()) {
        out << "; objects remaining outside the box:";
        for (size_t i = 0; i < plan.remaining.size(); ++i) {
          out << (i ? ", " : " ") << plan.remaining[i];
        }
      }
      out << ".\n";
      break;
    }
  }
  return out.str();
}

cv::Mat RenderStepImage(const Plan& plan, size_t k) {
  if (k == 0 || k >= plan.scenes.size() || k > plan.steps.size()) return {};
  cv::Mat img = plan.scenes[k]->ComposeRgb();
  const PlanStep& s = plan.steps[k - 1];
  Annotate(img, s.placed_bbox, s.place_px, 1.0);
  return img;
}

cv::Mat RenderTree(const Plan& plan, int thumb_width, int max_branches_per_step) {
  if (plan.scenes.empty()) return {};
  const ParsedScene& s0 = *plan.scenes.front();
  const double scale = static_cast<double>(thumb_width) / s0.width();
  const int tw = thumb_width, th = static_cast<int>(std::lround(s0.height() * scale));
  const int gap = 14, header = 24, label = 16;
  int columns = 1;
  for (const TreeBranch& b : plan.tree) columns = std::max(columns, b.step + 2);
  std::vector<std::vector<const TreeBranch*>> cols(static_cast<size_t>(columns));
  for (const TreeBranch& b : plan.tree) {
    auto& c = cols[static_cast<size_t>(b.step + 1)];
    if (b.chosen || static_cast<int>(c.size()) < max_branches_per_step - 1) c.push_back(&b);
  }
  size_t rows = 1;
  for (const auto& c : cols) rows = std::max(rows, c.size());
  const int legend = 44, col_gap = gap + 22;  // room for the edges between columns
  cv::Mat canvas(header + static_cast<int>(rows) * (th + label + gap) + gap + legend,
                 std::max(960, gap + columns * (tw + col_gap)), CV_8UC3, cv::Scalar(255, 255, 255));
  auto put = [&](const cv::Mat& img, int col, int row, const std::string& text) {
    cv::Mat t;
    cv::resize(img, t, cv::Size(tw, th), 0, 0, cv::INTER_AREA);
    const cv::Rect r(gap + col * (tw + col_gap), header + row * (th + label + gap), tw, th);
    t.copyTo(canvas(r));
    cv::putText(canvas, text, cv::Point(r.x, r.y + th + 12), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    return r;
  };
  for (int c = 0; c < columns; ++c) {
    cv::putText(canvas, c == 0 ? "initial" : "step " + std::to_string(c),
                cv::Point(gap + c * (tw + col_gap), 16), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  const cv::Rect r0 = put(s0.ComposeRgb(), 0, 0, "image_1");
  DrawDashedRect(canvas, cv::Rect(r0.x - 3, r0.y - 3, r0.width + 6, r0.height + 6),
                 cv::Scalar(0, 0, 255), 2);
  // Where each drawn scene is, to draw an edge from the scene a branch was tried on.
  std::map<const ParsedScene*, cv::Rect> drawn = {{plan.scenes.front().get(), r0}};
  const cv::Scalar edge(150, 150, 150);
  for (int c = 1; c < columns; ++c) {
    int row = 0;
    for (const TreeBranch* b : cols[static_cast<size_t>(c)]) {
      Imagination im(*b->before, plan.dictionary, ValidityOptions{}, 0, 0);
      cv::Mat img = im.Apply(b->action).ComposeRgb();
      const ActionCheck chk = im.Check(b->action);
      cv::Mat small;
      cv::resize(img, small, cv::Size(tw, th), 0, 0, cv::INTER_AREA);
      Annotate(small, chk.placed_bbox, b->action.target_px, scale);
      std::string text = b->object;
      if (b->action.rotate_deg) text += " r" + std::to_string(b->action.rotate_deg);
      if (b->action.flip) text += " flip";
      if (!b->valid) {
        text += " conflict ";  // (not `" …" + std::to_string`: GCC 12 -Wrestrict)
        text += std::to_string(b->conflict_px);
        text += " px";
      }
      const cv::Rect r = put(small, c, row++, text);
      if (const auto from = drawn.find(b->before.get()); from != drawn.end()) {
        const cv::Rect& f = from->second;
        cv::line(canvas, cv::Point(f.br().x + 2, f.y + f.height / 2),
                 cv::Point(r.x - 4, r.y + r.height / 2), b->chosen ? cv::Scalar(0, 0, 255) : edge,
                 b->chosen ? 2 : 1, cv::LINE_AA);
      }
      if (b->after) drawn[b->after.get()] = r;
      if (!b->valid) {
        cv::line(canvas, r.tl(), r.br(), cv::Scalar(0, 0, 255), 3, cv::LINE_AA);
        cv::line(canvas, cv::Point(r.x + r.width, r.y), cv::Point(r.x, r.y + r.height),
                 cv::Scalar(0, 0, 255), 3, cv::LINE_AA);
      }
      if (b->chosen && b->valid) {
        DrawDashedRect(canvas, cv::Rect(r.x - 3, r.y - 3, r.width + 6, r.height + 6),
                       cv::Scalar(0, 0, 255), 2);
      }
    }
  }
  // Legend.
  const int ly = canvas.rows - legend + 12;
  cv::Mat& cv_ = canvas;
  auto text = [&](const std::string& t, int x, int y) {
    cv::putText(cv_, t, cv::Point(x, y), cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(0, 0, 0), 1,
                cv::LINE_AA);
  };
  int x = gap;
  DrawDashedRect(canvas, cv::Rect(x, ly - 8, 22, 14), cv::Scalar(0, 0, 255), 2);
  text("chosen path", x + 28, ly + 3);
  x += 130;
  cv::line(canvas, cv::Point(x, ly - 8), cv::Point(x + 22, ly + 6), cv::Scalar(0, 0, 255), 2);
  cv::line(canvas, cv::Point(x + 22, ly - 8), cv::Point(x, ly + 6), cv::Scalar(0, 0, 255), 2);
  text("refused (conflict >= threshold px)", x + 28, ly + 3);
  x += 300;
  cv::line(canvas, cv::Point(x, ly), cv::Point(x + 22, ly), edge, 1, cv::LINE_AA);
  text("tried from that scene", x + 28, ly + 3);
  x += 190;
  cv::circle(canvas, cv::Point(x + 8, ly - 1), 7, cv::Scalar(0, 0, 255), 2, cv::LINE_AA);
  text("moved object", x + 22, ly + 3);
  x += 120;
  cv::arrowedLine(canvas, cv::Point(x + 20, ly - 8), cv::Point(x + 4, ly + 4),
                  cv::Scalar(0, 200, 0), 2, cv::LINE_AA, 0, 0.4);
  text("target", x + 28, ly + 3);
  text(
      "rN: turned N degrees; flip: turned over. Columns: the scene before the plan, then step 1, "
      "2, ...",
      gap, ly + 22);
  return canvas;
}

void WritePlanOutputs(const std::string& dir, const Plan& plan, const cv::Mat& initial_rgb,
                      bool json_extras) {
  MakeDirs(dir);
  RemoveOwnedFiles(dir, "step_", ".png");  // a reused --out keeps no step of an earlier plan
  RemoveOwnedFiles(dir, "tree", ".png");
  RemoveOwnedFiles(dir, "parse", ".png");
  WriteJsonAtomic(dir + "/plan.json", PlanToJson(plan, json_extras));  // (extras: nodes, checks)
  WriteFileAtomic(dir + "/plan.txt", PlanToText(plan));
  if (!initial_rgb.empty()) {
    WritePngAtomic(dir + "/step_00.png", initial_rgb);
  } else if (!plan.scenes.empty()) {
    WritePngAtomic(dir + "/step_00.png", plan.scenes.front()->ComposeRgb());
  }
  for (size_t k = 1; k <= plan.steps.size() && k < plan.scenes.size(); ++k) {
    WritePngAtomic(dir + "/" + plan.steps[k - 1].image, RenderStepImage(plan, k));
  }
  const cv::Mat tree = RenderTree(plan);
  if (!tree.empty()) WritePngAtomic(dir + "/tree.png", tree);
  if (!plan.scenes.empty()) WritePngAtomic(dir + "/parse.png", RenderParse(*plan.scenes.front()));
}

}  // namespace simip::planner
