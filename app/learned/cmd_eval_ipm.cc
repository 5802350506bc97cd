// simip eval ipm: plain and corrected inverse-perspective top views against the true top view.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "app/commands.h"
#include "app/learned/plugin.h"
#include "core/errors.h"
#include "core/io.h"
#include "loop/metrics.h"
#include "planner/learned/dataset.h"
#include "planner/learned/ipm_correction.h"

namespace simip::app::learned {
namespace {

struct Stat {
  std::vector<double> v;
  Json ToJson() const {
    double m = 0, s = 0;
    for (double x : v) m += x / static_cast<double>(v.size());
    for (double x : v) s += (x - m) * (x - m);
    return {{"mean", m},
            {"sd", v.size() > 1 ? std::sqrt(s / static_cast<double>(v.size() - 1)) : 0.0}};
  }
  double Mean() const { return ToJson()["mean"].get<double>(); }
};

}  // namespace

int EvalIpm(const EvalArgs& args) {
  namespace L = planner::learned;
  const std::string models_dir = args.models.empty() ? DefaultModelsDir() : args.models;
  const auto images = L::LoadDataset(args.data, args.split);
  const L::IpmCorrector corrector(models_dir + "/ipm_correction.pt", args.threads);
  // Whole image, and the objects' pixels (the true top view's instances grown by 4 px): where
  // IPM is wrong; the bare table is right in both.
  Stat psnr[2], ssim[2], psnr_obj[2], ssim_obj[2];
  Json per_image = Json::array();
  const std::string ex_dir = args.common.out + "/examples";
  std::filesystem::create_directories(ex_dir);
  int done = 0;
  for (const auto& im : images) {
    if (im.ipm_sides.size() != 4 || im.ipm_rgb.empty()) {
      throw InputError(args.data + "/annotations.json", 0, "",
                       "image " + std::to_string(im.image_id) +
                           " has no IPM pair (simip generate --cameras all)");
    }
    const cv::Mat truth = L::ReadImage(im.rgb, CV_8UC3);
    const cv::Mat plain = L::ReadImage(im.ipm_rgb, CV_8UC3);
    std::vector<cv::Mat> warped;
    for (const auto& f : im.ipm_sides) warped.push_back(L::ReadImage(f, CV_8UC3));
    const cv::Mat corrected = corrector.Correct(warped, plain);
    cv::Mat objects = L::ReadImage(im.instance, CV_16UC1) != 0;
    cv::dilate(objects, objects, cv::getStructuringElement(cv::MORPH_ELLIPSE, {9, 9}));
    const cv::Mat* views[2] = {&plain, &corrected};
    Json j;
    j["image_id"] = im.image_id;
    for (int k = 0; k < 2; ++k) {
      const double p = loop::PsnrDb(*views[k], truth), s = loop::Ssim(*views[k], truth);
      const double po = loop::PsnrDbMasked(*views[k], truth, objects);
      const double so = loop::Ssim(*views[k], truth, objects);
      psnr[k].v.push_back(p);
      ssim[k].v.push_back(s);
      psnr_obj[k].v.push_back(po);
      ssim_obj[k].v.push_back(so);
      j[k ? "corrected" : "plain"] = {
          {"psnr_db", p}, {"ssim", s}, {"psnr_db_objects", po}, {"ssim_objects", so}};
    }
    per_image.push_back(j);
    if (done < 8) {
      // plain | corrected | true, side by side.
      cv::Mat row;
      cv::hconcat(std::vector<cv::Mat>{plain, corrected, truth}, row);
      WritePngAtomic(ex_dir + "/" + std::to_string(im.image_id) + ".png", row);
    }
    ++done;
  }
  Json m;
  m["data"] = args.data;
  m["split"] = args.split;
  m["models"] = models_dir;
  m["images"] = images.size();
  m["objects_region"] = "true top view's instance pixels grown by 4 px";
  for (int k = 0; k < 2; ++k) {
    m[k ? "corrected" : "plain"] = {{"psnr_db", psnr[k].ToJson()},
                                    {"ssim", ssim[k].ToJson()},
                                    {"psnr_db_objects", psnr_obj[k].ToJson()},
                                    {"ssim_objects", ssim_obj[k].ToJson()}};
  }
  m["per_image"] = per_image;
  WriteJsonAtomic(args.common.out + "/ipm_metrics.json", m);
  if (!args.common.quiet) {
    std::printf(
        "IPM on %s (%zu images): PSNR %.2f -> %.2f dB, SSIM %.4f -> %.4f (plain -> corrected); "
        "objects PSNR %.2f -> %.2f dB, SSIM %.4f -> %.4f; %s/ipm_metrics.json, examples/\n",
        args.split.c_str(), images.size(), psnr[0].Mean(), psnr[1].Mean(), ssim[0].Mean(),
        ssim[1].Mean(), psnr_obj[0].Mean(), psnr_obj[1].Mean(), ssim_obj[0].Mean(),
        ssim_obj[1].Mean(), args.common.out.c_str());
  }
  return 0;
}

}  // namespace simip::app::learned
