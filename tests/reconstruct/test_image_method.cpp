// The image method end to end on rendered frames it was not tuned on (new seeds, another laser decay and
// noise), against the accuracy targets, and every kind of bad input (one error naming the field).
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>

#include <unistd.h>

#include "rheobed/reconstruct/analysis.hpp"
#include "rheobed/reconstruct/frames.hpp"
#include "rheobed/reconstruct/render.hpp"
#include "rheobed/reconstruct/truth.hpp"
#include "rheobed/rheology/two_phase.hpp"

namespace rc = rheobed::reconstruct;
namespace fs = std::filesystem;

namespace {

std::vector<cv::Mat> as_float(const std::vector<cv::Mat>& frames) {
  std::vector<cv::Mat> out;
  for (const auto& f : frames) {
    cv::Mat g;
    f.convertTo(g, CV_32F);
    out.push_back(g);
  }
  return out;
}

struct Accuracy {
  rc::TruthComparison estimated, given;
};

Accuracy run_and_compare(rc::RenderPreset p, const char* name) {
  const rc::RenderedRun run = rc::render(p.experiment, p.options, p.model);
  rc::FrameSet set;
  set.frames_per_burst = p.options.frames_per_burst;
  const auto frames = as_float(run.frames);
  Accuracy acc;
  for (int given = 0; given < 2; ++given) {
    rc::Experiment e = p.experiment;
    e.processing.frames_per_average = p.options.frames_per_burst;
    if (given) e.processing.bed_height_m = run.truth.h_p_m;
    const rc::ImageAnalysis a = rc::analyse_frames(e, frames, set, name);
    const auto profile = rc::build_profile(e, a);
    (given ? acc.given : acc.estimated) = rc::compare_with_truth(e, a, profile, run.truth);
    // The static bed: found, at most 1 d_p from the bed flow's h_c (the model's top of the bed at rest; the
    // PIV noise floor sees creep of 4e-3 px per frame 0.5 d_p above it), and flagged below h_s only.
    EXPECT_TRUE(a.h_s_found) << name;
    EXPECT_NEAR(a.h_s, p.model.exact_profile->scalars.at("h_c_m"), e.particle_diameter_m) << name;
    const auto still = profile.column("static_bed"), y = profile.column("y_m");
    for (std::size_t k = 0; k < y.size(); ++k)
      EXPECT_EQ(still[k], y[k] <= a.h_s ? 1.0 : 0.0) << name << " " << y[k];
    // A_c's rows span the window below h_s, a_c_depth_d_p (2) diameters, to within a grey-level row
    // (mutation tried: the span left at its defaults, 0: fails).
    const double row = e.pixel_m() * 1.01;
    EXPECT_NEAR(a.a_c_top, a.h_s, row) << name;
    EXPECT_NEAR(a.a_c_bottom, a.h_s - e.processing.a_c_depth_d_p * e.particle_diameter_m, row) << name;
  }
  const auto& c = acc.estimated;
  std::printf(
      "%s: h_p error %+.3f d_p, phi RMS %.4f (%d bins), u_p RMS %.2f %% of u_p,in (%d bins), G error %+.2f "
      "%% "
      "(reported stderr %.2f %%), with the true h_p: G %+.2f %%, u_p %.2f %%; u_p,in %+.2f %%, with the true "
      "h_p %+.2f %%; against the bed flow: u_p,in %+.1f %%, G %+.1f %%\n",
      name, c.h_p_error_d_p, c.phi_rms, c.phi_bins, 100 * c.u_p_rms_rel, c.u_p_bins, 100 * c.G_rel_error,
      100 * c.G_stderr_rel, 100 * acc.given.G_rel_error, 100 * acc.given.u_p_rms_rel,
      100 * c.u_p_in_rel_error, 100 * acc.given.u_p_in_rel_error, 100 * c.u_p_in_model_rel_error,
      100 * c.G_model_rel_error);
  return acc;
}

void expect_targets(const Accuracy& acc) {
  const auto& c = acc.estimated;
  EXPECT_LT(std::abs(c.h_p_error_d_p), 0.3);
  // The target is 0.04; 0.02 guards A_c from the static bed. Mutation (tried): A_c from [h_c - 2 d_p,
  // h_c] (a bed still creeping and dilated): run 1 (seed 101) phi RMS 0.025, run 12 (seed 102) 0.026, against
  // 0.0105 and 0.0076.
  EXPECT_LT(c.phi_rms, 0.02);
  EXPECT_GE(c.phi_bins, 4);
  EXPECT_LT(c.u_p_rms_rel, 0.05);
  EXPECT_GE(c.u_p_bins, 3);
  EXPECT_LT(std::abs(c.G_rel_error), 0.15);
  EXPECT_LT(std::abs(acc.given.G_rel_error), 0.02);
  EXPECT_LT(acc.given.u_p_rms_rel, 0.05);
  // u_p,in against the truth profile's top bin: measured -1.09 % (seed 101) and -7.92 % (seed 102; over 8
  // seeds the median is within 2 % and one rendering in four to eight reads 10-36 % slow, docs/reconstruct.md
  // "u_p,in against the truth profile"), so held to 10 %, not the 5 %.
  // Mutation (tried): the error divided by the estimate instead of the truth fails the first.
  EXPECT_DOUBLE_EQ(c.u_p_in_rel_error, (c.u_p_in - c.u_p_in_truth) / c.u_p_in_truth);
  EXPECT_LT(std::abs(c.u_p_in_rel_error), 0.10);
}

// The image method on a rendered run's frames (bursts of its frames_per_burst; bit_depth for the camera
// keys), against its truth.
rc::TruthComparison analyse_rendered(const rc::Experiment& e, const rc::RenderedRun& run,
                                     const std::vector<cv::Mat>& frames, const char* name,
                                     int bit_depth = 0) {
  rc::FrameSet set;
  set.frames_per_burst = run.options.frames_per_burst;
  set.bit_depth = bit_depth;
  const rc::ImageAnalysis a = rc::analyse_frames(e, frames, set, name);
  return rc::compare_with_truth(e, a, rc::build_profile(e, a), run.truth);
}

// The targets the optics tests share (h_p, phi, u_p, G with the estimated h_p), printed under `name`;
// u_p_bound: the u_p RMS allowed (issue 15's 5 % unless a test states why not).
void expect_core_targets(const rc::TruthComparison& c, const char* name, double u_p_bound = 0.05) {
  std::printf("%s: h_p error %+.3f d_p, phi RMS %.4f, u_p RMS %.2f %%, G %+.2f %%\n", name, c.h_p_error_d_p,
              c.phi_rms, 100 * c.u_p_rms_rel, 100 * c.G_rel_error);
  EXPECT_LT(std::abs(c.h_p_error_d_p), 0.3) << name;
  EXPECT_LT(c.phi_rms, 0.04) << name;
  EXPECT_LT(c.u_p_rms_rel, u_p_bound) << name;
  EXPECT_LT(std::abs(c.G_rel_error), 0.15) << name;
}

}  // namespace

// Run 1 (borosilicate, 16-bit): seed, laser decay, read noise and burst count all differ from the bundled
// dataset and from everything the method was developed on.
TEST(ImageMethod, Run1LikeFramesMeetTheAccuracyTargets) {
  rc::RenderPreset p = rc::render_preset("run1");
  p.options.seed = 101;
  p.options.y0_m *= 0.8;
  p.options.read_noise *= 1.5;
  p.options.bursts = 4;
  expect_targets(run_and_compare(p, "run1-like, seed 101"));
}

// Run 12 (PMMA, 8-bit): wider frames (the area-fraction statistics of 2 d_p below h_c need ~10 beads per
// row to hold phi within 0.04), more shot noise.
TEST(ImageMethod, Run12LikeFramesMeetTheAccuracyTargets) {
  rc::RenderPreset p = rc::render_preset("run12");
  p.options.seed = 102;
  p.options.width_px = 640;
  p.options.gain *= 0.5;
  p.options.bursts = 4;
  expect_targets(run_and_compare(p, "run12-like, seed 102"));
}

// Optics the analysis does not assume (issue 15 §2): a camera response gamma 0.7, a dark offset of 300
// levels and a sheet 30 % brighter on one side of the frame. Told the response and the offset
// (processing.camera_gamma, dark_level), the method meets the targets; the uneven sheet needs no correction
// (row means average it, and A = P_I / laser line is a ratio of row means).
TEST(ImageMethod, CameraResponseAndDarkOffsetAreUndoneWhenStated) {
  rc::RenderPreset p = rc::render_preset("run1");
  p.options.seed = 105;
  p.options.bursts = 4;
  p.options.gamma = 0.7;
  p.options.dark_level = 300;
  p.options.illumination_x = 0.3;
  const rc::RenderedRun run = rc::render(p.experiment, p.options, p.model);
  rc::FrameSet set;
  set.frames_per_burst = p.options.frames_per_burst;
  set.bit_depth = p.options.bit_depth;
  const auto frames = as_float(run.frames);
  rc::Experiment e = p.experiment;
  // The linear levels are the frames of the same bed without the response and the offset, to within
  // the rounding (1 level, stretched by at most 1/gamma). Mutation (tried): dropping the response's
  // inverse in linearise_frames leaves them 4101 levels apart.
  {
    rc::RenderPreset q = p;
    q.options.gamma = 1, q.options.dark_level = 0;
    const rc::RenderedRun plain = rc::render(q.experiment, q.options, q.model);
    rc::Processing told = e.processing;
    told.camera_gamma = 0.7, told.dark_level = 300;
    const auto lin = rc::linearise_frames(told, p.options.bit_depth, frames);
    double worst = 0;
    for (std::size_t f = 0; f < lin.size(); f += 7) {
      cv::Mat ref;
      plain.frames[f].convertTo(ref, CV_32F);
      worst = std::max(worst, cv::norm(lin[f], ref, cv::NORM_INF));
    }
    std::printf("linear levels against the plain frames: at most %.2f levels apart\n", worst);
    EXPECT_LT(worst, 1.0 / 0.7 + 0.5);
  }
  const auto c_naive = analyse_rendered(e, run, frames, "naive", p.options.bit_depth);
  e.processing.camera_gamma = 0.7;
  e.processing.dark_level = 300;
  const auto c = analyse_rendered(e, run, frames, "told", p.options.bit_depth);
  std::printf("gamma 0.7, dark 300, sheet +-15 %%, not told: phi RMS %.4f, h_p %+.3f d_p, G %+.2f %%\n",
              c_naive.phi_rms, c_naive.h_p_error_d_p, 100 * c_naive.G_rel_error);
  expect_core_targets(c, "gamma 0.7, dark 300, sheet +-15 %, told");
  // Not told, the method is nearly as good: phi = phi_c (A - 1)/(A_c - 1) is a ratio of row means against
  // the clear-fluid line, in which a monotonic response and an offset cancel to first order for pixels
  // that are fluid or bead (only blurred edges see the curvature). Measured: phi RMS 0.020 not told, 0.026
  // told, 0.024 for the same bed rendered without these optics.
  EXPECT_LT(c_naive.phi_rms, 0.04);
  EXPECT_LT(std::abs(c_naive.h_p_error_d_p), 0.3);
  // Without a bit depth the response cannot be undone: a clear error.
  rc::FrameSet no_depth = set;
  no_depth.bit_depth = 0;
  EXPECT_THROW(rc::analyse_frames(e, frames, no_depth, "x"), rc::ExperimentError);
}

// A static reflection over part of the mobile layer (a bright rectangle in every frame, columns 96-191,
// from h_p - 2 d_p to h_p - 0.3 d_p), excluded by processing.mask_image: the grey levels and the PIV
// ensemble both leave its pixels out. Mutation (tried): PIV windows that ignore the mask (the row means
// still honour it) correlate the still reflection and read the layer slower: 53 % RMS against the clean
// frames (below), 69 % against the truth.
TEST(ImageMethod, MaskImageKeepsAStaticReflectionOutOfPiv) {
  rc::RenderPreset p = rc::render_preset("run1");
  p.options.seed = 108;
  p.options.bursts = 4;
  const rc::RenderedRun run = rc::render(p.experiment, p.options, p.model);
  rc::Experiment e = p.experiment;
  const double d = e.particle_diameter_m;
  const int r0 = static_cast<int>(std::lround(e.row_of_y(p.model.h_p_m - 0.3 * d)));
  const int r1 = static_cast<int>(std::lround(e.row_of_y(p.model.h_p_m - 2.0 * d)));
  const cv::Rect spot(96, r0, 96, r1 - r0);
  auto frames = as_float(run.frames);
  for (auto& f : frames) {
    cv::Mat roi = f(spot);
    roi.setTo(2500);
    cv::randu(roi(cv::Rect(0, 0, roi.cols, roi.rows)), 1500, 3500);  // a textured, still reflection
  }
  // The same texture in every frame: it does not move.
  for (std::size_t k = 1; k < frames.size(); ++k) frames[0](spot).copyTo(frames[k](spot));
  const fs::path dir = fs::temp_directory_path() / ("rheobed_mask_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  cv::Mat mask(p.options.height_px, p.options.width_px, CV_8U, cv::Scalar(255));
  mask(spot).setTo(0);
  ASSERT_TRUE(cv::imwrite((dir / "mask.png").string(), mask));
  e.processing.mask_image = dir / "mask.png";
  rc::FrameSet set;
  set.frames_per_burst = p.options.frames_per_burst;
  const auto a = rc::analyse_frames(e, frames, set, "masked");
  const auto c = rc::compare_with_truth(e, a, rc::build_profile(e, a), run.truth);
  std::printf("static reflection masked: u_p RMS %.2f %%, phi RMS %.4f, h_p %+.3f d_p\n", 100 * c.u_p_rms_rel,
              c.phi_rms, c.h_p_error_d_p);
  // Against the same frames without the reflection, bin by bin below the top bin (the window count
  // on the sparse top layer drops from 9 to 5 per pair, and the top bin then passes its tests in 1 burst of
  // 4; the profile's u_p RMS against the truth is 12.9 %, against 68.9 % with the mutation).
  // The u_p RMS of a masked analysis against a clean one over [h_c, h_p), in units of u_p,in; n: the bins.
  auto against_clean = [](const rc::ImageAnalysis& masked, const rc::ImageAnalysis& clean, int& n) {
    double s2 = 0;
    n = 0;
    for (std::size_t k = 0; k < masked.bins.interface; ++k)
      if (masked.bins.y[k] >= clean.h_c && std::isfinite(masked.u_p[k]) && std::isfinite(clean.u_p[k]))
        s2 += std::pow((masked.u_p[k] - clean.u_p[k]) / clean.u_p_in, 2), ++n;
    return std::sqrt(s2 / std::max(n, 1));
  };
  const auto clean = rc::analyse_frames(p.experiment, as_float(run.frames), set, "clean");
  int n = 0;
  const double vs_clean = against_clean(a, clean, n);
  std::printf("masked against the clean frames: u_p RMS %.2f %% of u_p,in over %d bins\n", 100 * vs_clean, n);
  ASSERT_GE(n, 3);
  EXPECT_LT(vs_clean, 0.10);
  EXPECT_LT(c.phi_rms, 0.04);
  EXPECT_LT(std::abs(c.h_p_error_d_p), 0.3);
  // Instantaneous PIV honours the mask too: vectors whose windows touch the reflection are left out
  // (measured 5.6 % of u_p,in against the clean frames; mutation tried: the mask ignored there, 29.8 %).
  rc::Experiment ei = e, ci = p.experiment;
  ei.processing.piv_mode = ci.processing.piv_mode = rc::PivMode::kInstantaneous;
  const auto ai = rc::analyse_frames(ei, frames, set, "masked, instantaneous");
  const auto cleani = rc::analyse_frames(ci, as_float(run.frames), set, "clean, instantaneous");
  int ni = 0;
  const double vs_clean_i = against_clean(ai, cleani, ni);
  std::printf("instantaneous, masked against the clean frames: u_p RMS %.2f %% of u_p,in over %d bins\n",
              100 * vs_clean_i, ni);
  ASSERT_GE(ni, 3);
  EXPECT_LT(vs_clean_i, 0.15);
  fs::remove_all(dir);
}

// Faint beads (at 0.85 of the fluid's level instead of 0.2: a contrast of 0.15). The interface's onset is a
// fixed 1 % darkening, which for these beads means ~7 % coverage instead of 1.25 %; measured: it does not
// move h_p (the kink search within [-0.25, +0.1] d_p of the onset finds the same kink: an onset scaled
// to the measured contrast, tried, gave h_p identical to 1e-6 d_p), and the targets hold. Mutation (tried):
// a 15 % darkening onset finds no interface in these frames (the run-1 and run-12 tests still pass).
TEST(ImageMethod, FaintBeadsMeetTheTargets) {
  rc::RenderPreset p = rc::render_preset("run1");
  p.options.seed = 107;
  p.options.bursts = 4;
  p.options.bead_level = 0.85;
  const rc::RenderedRun run = rc::render(p.experiment, p.options, p.model);
  expect_core_targets(analyse_rendered(p.experiment, run, as_float(run.frames), "faint"),
                      "beads at 0.85 of the fluid");
}

// Bead-to-bead contrast (render-frames --bead-contrast-spread 0.3: each bead's level 0.2 (1 + 0.3 N(0, 1))):
// phi comes from the mean bead level over a row, which the spread leaves unbiased; the targets hold. The
// frames differ from the uniform ones (mutation (tried): a renderer ignoring the drawn levels gives
// identical frames, and the first assertion fails).
TEST(ImageMethod, BeadToBeadContrastLeavesTheTargets) {
  rc::RenderPreset p = rc::render_preset("run1");
  p.options.seed = 106;
  p.options.bursts = 4;
  rc::RenderPreset q = p;
  q.options.bead_contrast_spread = 0.3;
  const rc::RenderedRun uniform = rc::render(p.experiment, p.options, p.model);
  const rc::RenderedRun varied = rc::render(q.experiment, q.options, q.model);
  EXPECT_GT(cv::norm(uniform.frames[0], varied.frames[0], cv::NORM_INF), 50.0);
  expect_core_targets(analyse_rendered(q.experiment, varied, as_float(varied.frames), "varied"),
                      "bead contrast spread 0.3");
}

// A 12-bit sensor in 16-bit files (render-frames --sensor-bits 12): levels clip at 4095, which the file's
// depth cannot tell. With processing.sensor_full_scale = 4095 a frame whose clear fluid saturates is refused;
// judged against 65535 it passes silently. Mutation (tried): check_frame ignoring full_scale accepts it.
TEST(ImageMethod, TwelveBitSensorSaturationIsJudgedAtItsFullScale) {
  rc::RenderPreset p = rc::render_preset("run1");
  p.options.bursts = 1;
  p.options.frames_per_burst = 2;
  p.options.sensor_bits = 12;
  p.options.P0l = 10000;  // the dyed fluid (~5000 at these heights) above the sensor's 4095
  const rc::RenderedRun bright = rc::render(p.experiment, p.options, p.model);
  double hi = 0;
  cv::minMaxLoc(bright.frames[0], nullptr, &hi);
  EXPECT_EQ(hi, 4095.0);
  EXPECT_NO_THROW(rc::check_frame(bright.frames[0], "frame"));
  try {
    rc::check_frame(bright.frames[0], "frame", 4095);
    ADD_FAILURE() << "expected a saturation error";
  } catch (const rc::ExperimentError& e) {
    EXPECT_EQ(e.field(), "pixels");
    EXPECT_NE(std::string(e.what()).find("saturated"), std::string::npos) << e.what();
  }
  p.options.P0l = 3000;  // the preset's level: inside the 12-bit range
  const rc::RenderedRun fine = rc::render(p.experiment, p.options, p.model);
  EXPECT_NO_THROW(rc::check_frame(fine.frames[0], "frame", 4095));
}

// The instantaneous-vector mode (per-pair vectors, normalised median test on the 2-D field, bin means of
// the valid vectors) runs on the same frames, but a single pair of 64x20 windows on ~40-px beads holds too
// little texture: many vectors fail the median test and the survivors are biased (measured: 33 % RMS
// error, 27 % rejected, against 2.5 % for the ensemble). That is why the ensemble is the default; the
// instantaneous mode is for seeded (tracer) images, where the PIV tests above measure it.
// The standard-error columns of build_profile (first-order propagation of phi_std, u_p_std_m_s and
// u_p,in's errors) against a Monte Carlo of the same reconstruction: 400 profiles rebuilt from the bins
// perturbed by Gaussian noise of those standard errors (a different method: no derivative, the whole
// nonlinear chain), their per-bin standard deviations. Bins below h_p whose u_p and its neighbours were
// measured (a filled bin's noise is its neighbours' in the Monte Carlo, an independent worst case in
// the propagation). Measured medians of column/MC over 16 bins: gamma_dot 0.987, p_p 0.996, tau 0.957 (tau
// is not linear in u_p,in), J 1.007 (6 bins: away from gamma_dot = 0), mu 0.989.
// Mutation tried: the u_p errors left out of gamma_dot's propagation (the ratio falls to 0).
TEST(ImageMethod, StandardErrorColumnsMatchAMonteCarloOfTheBins) {
  rc::RenderPreset p = rc::render_preset("run1");
  p.options.seed = 110;
  p.options.bursts = 4;
  const rc::RenderedRun run = rc::render(p.experiment, p.options, p.model);
  rc::FrameSet set;
  set.frames_per_burst = p.options.frames_per_burst;
  const rc::Experiment& e = p.experiment;
  // h_p's error is left out of both (its share, the same symmetric difference as dpdx_stderr_pa_m, would
  // move h_p past the bins the Monte Carlo keeps fixed).
  rc::ImageAnalysis a = rc::analyse_frames(e, as_float(run.frames), set, "mc");
  a.h_p_stderr = 0;
  const auto prof = rc::build_profile(e, a);
  const std::size_t top = a.bins.interface;
  double u_in_sd = 0;
  {
    // Over the bursts with an estimate on h_p, as the analysis takes them (a burst whose top bin has no
    // valid vector has none).
    std::vector<double> finite;
    for (double v : a.u_p_in_bursts)
      if (std::isfinite(v)) finite.push_back(v);
    double m = 0, s2 = 0;
    for (double v : finite) m += v;
    m /= static_cast<double>(finite.size());
    for (double v : finite) s2 += (v - m) * (v - m);
    const double nb = static_cast<double>(finite.size());
    u_in_sd = std::sqrt(s2 / (nb - 1) / nb);
  }
  const char* names[] = {"gamma_dot_1_s", "p_p_pa", "tau_pa", "J", "mu"};
  const char* sd_names[] = {"gamma_dot_std_1_s", "p_p_std_pa", "tau_std_pa", "J_std", "mu_std"};
  constexpr int kSamples = 400;
  std::vector<std::vector<double>> sum(5, std::vector<double>(top + 1, 0.0)), sum2 = sum;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> z(0.0, 1.0);
  for (int s = 0; s < kSamples; ++s) {
    rc::ImageAnalysis b = a;
    for (std::size_t k = 0; k <= top; ++k) {
      if (std::isfinite(a.u_p[k]) && std::isfinite(a.u_p_stderr[k])) b.u_p[k] += a.u_p_stderr[k] * z(rng);
      if (std::isfinite(a.phi_stderr[k])) b.phi[k] += a.phi_stderr[k] * z(rng);
    }
    b.u_p_in += u_in_sd * z(rng);
    const auto q = rc::build_profile(e, b);
    for (int c = 0; c < 5; ++c) {
      const auto col = q.column(names[c]);
      for (std::size_t k = 0; k <= top; ++k) sum[c][k] += col[k], sum2[c][k] += col[k] * col[k];
    }
  }
  for (int c = 0; c < 5; ++c) {
    const auto sd = prof.column(sd_names[c]);
    std::vector<double> ratios;
    for (std::size_t k = 1; k + 1 < top; ++k) {
      if (!std::isfinite(a.u_p[k - 1]) || !std::isfinite(a.u_p[k]) || !std::isfinite(a.u_p[k + 1])) continue;
      const double mean = sum[c][k] / kSamples;
      const double mc = std::sqrt(std::max(0.0, sum2[c][k] / kSamples - mean * mean));
      // J takes |gamma_dot|: where gamma_dot is within 3 standard errors of 0 (the static bed) its
      // distribution is folded and a first-order error does not apply.
      if (c == 3 && std::abs(prof.column("gamma_dot_1_s")[k]) < 3 * prof.column("gamma_dot_std_1_s")[k])
        continue;
      if (mc > 0 && std::isfinite(sd[k])) ratios.push_back(sd[k] / mc);
    }
    ASSERT_GE(ratios.size(), 3U) << names[c];
    std::sort(ratios.begin(), ratios.end());
    const double med = ratios[ratios.size() / 2];
    std::printf(
        "%s: propagated / Monte Carlo standard error over %zu bins: median %.3f, range [%.3f, %.3f]\n",
        names[c], ratios.size(), med, ratios.front(), ratios.back());
    EXPECT_NEAR(med, 1.0, 0.1) << names[c];
    EXPECT_GT(ratios.front(), 0.7) << names[c];
    EXPECT_LT(ratios.back(), 1.4) << names[c];
  }
}

TEST(ImageMethod, EnsembleBeatsInstantaneousVectorsOnBeadImages) {
  rc::RenderPreset p = rc::render_preset("run1");
  p.options.seed = 103;
  const rc::RenderedRun run = rc::render(p.experiment, p.options, p.model);
  rc::FrameSet set;
  set.frames_per_burst = p.options.frames_per_burst;
  const auto frames = as_float(run.frames);
  rc::Experiment e = p.experiment;
  const auto ens = rc::analyse_frames(e, frames, set, "ensemble");
  const auto c_ens = rc::compare_with_truth(e, ens, rc::build_profile(e, ens), run.truth);
  e.processing.piv_mode = rc::PivMode::kInstantaneous;
  const auto inst = rc::analyse_frames(e, frames, set, "instantaneous");
  const auto c_inst = rc::compare_with_truth(e, inst, rc::build_profile(e, inst), run.truth);
  std::printf("u_p RMS error, seed 103: ensemble %.2f %%, instantaneous %.2f %% of u_p,in\n",
              100 * c_ens.u_p_rms_rel, 100 * c_inst.u_p_rms_rel);
  EXPECT_LT(c_ens.u_p_rms_rel, 0.05);
  EXPECT_LT(3 * c_ens.u_p_rms_rel, c_inst.u_p_rms_rel);
  int valid = 0, rejected = 0;
  for (std::size_t k = 0; k <= inst.bins.interface; ++k)
    valid += inst.u_p_valid[k], rejected += inst.u_p_rejected[k];
  EXPECT_GT(valid, 0);
  EXPECT_GT(10 * rejected, valid);  // the median test throws out a quarter of the single-pair vectors
}

// ---- bad input -------------------------------------------------------------------------------------

namespace {

struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& name) : path(fs::temp_directory_path() / ("rheobed_test_" + name)) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

cv::Mat textured(int rows, int cols, int type, int seed) {
  cv::Mat m(rows, cols, type);
  cv::RNG rng(static_cast<std::uint64_t>(seed));
  rng.fill(m, cv::RNG::UNIFORM, 100, 200);
  return m;
}

void write(const fs::path& p, const cv::Mat& m) {
  ASSERT_TRUE(cv::imwrite(p.string(), m)) << p;
}

std::string read_error(const fs::path& dir, int per_burst, std::string* field = nullptr) {
  try {
    rc::FrameSet set = rc::list_frames(dir, per_burst);
    rc::read_frames(set);
  } catch (const rc::ExperimentError& e) {
    if (field) *field = e.field();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    return e.file();
  }
  return "";
}

}  // namespace

TEST(Frames, BadFrameSetsAreRefusedNamingTheFileAndField) {
  std::string field;
  {
    TempDir d("empty");
    EXPECT_EQ(read_error(d.path, 2, &field), d.path.string());
    EXPECT_EQ(field, "frames");
  }
  EXPECT_EQ(read_error("/nonexistent/rheobed/frames", 2, &field), "/nonexistent/rheobed/frames");
  {
    TempDir d("few");
    for (int i = 0; i < 3; ++i)
      write(d.path / ("f" + std::to_string(i) + ".png"), textured(40, 50, CV_8U, i));
    EXPECT_EQ(read_error(d.path, 4, &field), d.path.string());
    EXPECT_EQ(field, "frames");
    EXPECT_EQ(read_error(d.path, 2, &field), "");  // 3 frames = one burst of 2 and one unused
    rc::FrameSet set = rc::list_frames(d.path, 2);
    EXPECT_EQ(set.bursts, 1);
    EXPECT_EQ(set.unused, 1);
  }
  {
    TempDir d("sizes");
    write(d.path / "a.png", textured(40, 50, CV_8U, 1));
    write(d.path / "b.png", textured(41, 50, CV_8U, 2));
    EXPECT_EQ(read_error(d.path, 2, &field), (d.path / "b.png").string());
    EXPECT_EQ(field, "size");
  }
  {
    TempDir d("depths");
    write(d.path / "a.tif", textured(40, 50, CV_16U, 1));
    write(d.path / "b.tif", textured(40, 50, CV_8U, 2));
    EXPECT_EQ(read_error(d.path, 2, &field), (d.path / "b.tif").string());
    EXPECT_EQ(field, "bit depth");
  }
  {
    TempDir d("blank");
    write(d.path / "a.png", textured(40, 50, CV_8U, 1));
    write(d.path / "b.png", cv::Mat(40, 50, CV_8U, cv::Scalar(0)));
    EXPECT_EQ(read_error(d.path, 2, &field), (d.path / "b.png").string());
    EXPECT_EQ(field, "pixels");
  }
  {
    TempDir d("saturated");
    cv::Mat s = textured(40, 50, CV_16U, 1);
    s.rowRange(0, 10).setTo(65535);
    write(d.path / "a.tif", textured(40, 50, CV_16U, 2));
    write(d.path / "b.tif", s);
    EXPECT_EQ(read_error(d.path, 2, &field), (d.path / "b.tif").string());
    EXPECT_EQ(field, "pixels");
  }
  {
    TempDir d("unreadable");
    write(d.path / "a.png", textured(40, 50, CV_8U, 1));
    std::ofstream(d.path / "b.png") << "not a png";
    EXPECT_EQ(read_error(d.path, 2, &field), (d.path / "b.png").string());
    EXPECT_EQ(field, "image");
  }
  {
    TempDir d("colour");
    write(d.path / "a.png", textured(40, 50, CV_8UC3, 1));
    write(d.path / "b.png", textured(40, 50, CV_8UC3, 2));
    EXPECT_EQ(read_error(d.path, 2, &field), (d.path / "a.png").string());
    EXPECT_EQ(field, "channels");
  }
}

namespace {

std::string analysis_error_field(rc::RenderPreset p) {
  p.options.bursts = 1;
  p.options.frames_per_burst = 3;
  const rc::RenderedRun run = rc::render(p.experiment, p.options, p.model);
  rc::FrameSet set;
  set.frames_per_burst = 3;
  try {
    rc::analyse_frames(p.experiment, as_float(run.frames), set, "frames");
  } catch (const rc::ExperimentError& e) {
    EXPECT_EQ(e.file(), "frames");
    return e.field();
  }
  return "";
}

}  // namespace

// A preset whose bed surface is moved to h_p: the prescribed (exponential) bed instead of the preset's
// frictional one, whose tables belong to its own h_p (and which has no solution for a bed that reaches the
// wall). These tests are about the interface, not the bed's rheology.
rc::RenderPreset with_bed_at(double h_p) {
  rc::RenderPreset p = rc::render_preset("run1");
  p.model = rc::BedModel{};
  p.model.h_p_m = h_p;
  p.model.u_p_in_m_s = 2e-3;
  return p;
}

TEST(ImageMethod, NoDetectableInterfaceIsAnErrorNamingTheInterface) {
  rc::RenderPreset no_bed = with_bed_at(0.03);  // far below the frame: only clear fluid in view
  EXPECT_EQ(analysis_error_field(no_bed), "interface");
  rc::RenderPreset full = with_bed_at(0.065 - 0.1e-3);  // the bed reaches the top wall
  EXPECT_EQ(analysis_error_field(full), "interface");
}

// The interface's kink on exact profiles (no renderer: P = L (1 - D) with the clear line L and a darkening D
// whose second derivative, the kink, is prescribed; no smoothing, so the kink the detector sees is the
// prescribed one up to the laser slope's 2 L' D'). The detector takes the largest *local* maximum of the
// change of slope within [onset - 0.25 d_p, onset + 0.1 d_p], and the onset itself where there is none.
namespace {

struct KinkProfile {
  rc::Experiment e;
  rc::GreyLevels g;
  std::vector<double> profile, darkening;
};

// kappa(z): D'' per row squared, z = rows below row r0; the slope D' is taken off below 0.8 d_p (a bed
// whose darkening levels off), so that D stays below 1.
KinkProfile kink_profile(const rc::Experiment& e, const std::function<double(double)>& kappa, int r0) {
  KinkProfile k;
  k.e = e;
  k.e.processing.interface_smoothing_d_p = 0;
  const double d = k.e.d_p_px();
  const int rows = r0 + static_cast<int>(3 * d);
  std::vector<double> kap(static_cast<std::size_t>(rows));
  double total = 0, cap = 0;
  for (int r = 0; r < rows; ++r) total += kap[static_cast<std::size_t>(r)] = kappa(r - r0);
  auto cap_at = [&](int r) { return std::exp(-0.5 * std::pow((r - r0 - 0.8 * d) / (0.08 * d), 2)); };
  for (int r = 0; r < rows; ++r) cap += cap_at(r);
  double slope = 0, D = 0;
  for (int r = 0; r < rows; ++r) {
    slope += kap[static_cast<std::size_t>(r)] - total * cap_at(r) / cap;
    D += slope;
    const double line = 140 * (1 - 3e-4 * r);
    k.darkening.push_back(D);
    k.profile.push_back(line * (1 - D));
  }
  k.g.first_row = 0, k.g.last_row = rows - 1;
  for (int r = 0; r < rows; ++r) k.g.y.push_back(k.e.y_of_row(r)), k.g.usable.push_back(1);
  return k;
}

}  // namespace

TEST(ImageMethod, InterfaceKinkIsALocalMaximumNotTheWindowsEdge) {
  const int r0 = 150;
  const rc::Experiment e = rc::render_preset("run12").experiment;
  const double d = e.d_p_px();
  // Two humps: a narrow one at r0, where the darkening starts, and a 2x stronger, broader one 0.25 d_p
  // below, whose flank is larger than the first's peak at the window's lower edge (run 12's seed 1004 at 4
  // bursts has this shape: kinks 0.082 at the onset and 0.155 0.2 d_p below it).
  {
    auto hump = [](double z, double c, double w) { return std::exp(-0.5 * std::pow((z - c) / w, 2)); };
    const KinkProfile k = kink_profile(
        e, [&](double z) { return 1e-3 * (hump(z, 0, 0.05 * d) + 2 * hump(z, 0.25 * d, 0.1 * d)); }, r0);
    const rc::InterfaceEstimate est = rc::detect_interface(k.profile, k.g, k.e, "kink");
    // Mutation: the window's maximum (the rule before) reads row 156, 0.14 d_p low, at the window's edge.
    EXPECT_NEAR(est.row, r0, 0.03 * d) << "h_p at the first hump's peak";
  }
  // A change of slope that rises through the whole window to a maximum 0.4 d_p below the start: no kink
  // near the onset, so h_p is the onset, the row where the darkening D crosses the 1 % threshold.
  {
    const double zm = 0.4 * d;
    const KinkProfile k = kink_profile(
        e,
        [&](double z) {
          return z <= 0 ? 0.0
                        : 2e-3 * (z < zm ? std::pow(z / zm, 2)
                                         : std::exp(-0.5 * std::pow((z - zm) / (0.05 * d), 2)));
        },
        r0);
    const rc::InterfaceEstimate est = rc::detect_interface(k.profile, k.g, k.e, "kink");
    // The exact profile's crossing: rel = -D exactly, the line fitted above being the clear line.
    double crossing = 0;
    for (std::size_t r = 1; r < k.darkening.size(); ++r)
      if (k.darkening[r] > 0.01) {
        crossing =
            static_cast<double>(r - 1) + (0.01 - k.darkening[r - 1]) / (k.darkening[r] - k.darkening[r - 1]);
        break;
      }
    // Mutation: the window's maximum instead of the onset reads row 166.5 for 160.7, 0.13 d_p low.
    EXPECT_NEAR(est.row, crossing, 0.01 * d) << "h_p at the onset, " << crossing;
    EXPECT_GT(crossing, r0);
  }
}

TEST(ImageMethod, GivenBedHeightOutsideTheFrameIsRefused) {
  rc::RenderPreset p = rc::render_preset("run1");
  p.experiment.processing.bed_height_m = 0.01;
  EXPECT_EQ(analysis_error_field(p), "processing.bed_height_m");
}

// ---- the reconstruction options ---------------------------------------------------------------------

namespace {

struct Analysed {
  rc::Experiment e;
  rc::ImageAnalysis a;
};

Analysed analysed_run1(unsigned seed) {
  rc::RenderPreset p = rc::render_preset("run1");
  p.options.seed = seed;
  p.options.bursts = 2;
  const rc::RenderedRun run = rc::render(p.experiment, p.options, p.model);
  rc::FrameSet set;
  set.frames_per_burst = p.options.frames_per_burst;
  return {p.experiment, rc::analyse_frames(p.experiment, as_float(run.frames), set, "frames")};
}

}  // namespace

// A measured clear-fluid profile replaces the reconstruction: G and tau_f(h_p) come from the parabola
// through it, exactly for a Couette-Poiseuille profile, whatever Q_f says.
TEST(Reconstruction, MeasuredFluidProfileGivesGAndTheInterfaceStress) {
  Analysed r = analysed_run1(201);
  const double h_p = r.a.h_p, L = r.e.channel_height_m, eta = r.e.fluid_viscosity_pa_s;
  const double G = -2345.0, u_in = 1.5e-3;
  auto u_f = [&](double y) {
    return G / (2 * eta) * (y * y - L * L) - (u_in / (L - h_p) + G / (2 * eta) * (h_p + L)) * (y - L);
  };
  TempDir d("fluid");
  {
    std::ofstream csv(d.path / "fluid.csv");
    csv.precision(17);
    csv << "y_m,u_f_m_s\n";
    for (double y = h_p - 1e-3; y <= L; y += 0.25e-3)
      csv << y << ',' << u_f(y) << '\n';  // rows below h_p are ignored
  }
  r.e.velocity_profile = d.path / "fluid.csv";
  const auto prof = rc::build_profile(r.e, r.a);
  EXPECT_NEAR(prof.scalars.at("dpdx_pa_m"), G, 1e-6 * std::abs(G));
  const double tau_exact = -G * (L - h_p) / 2 - eta * u_in / (L - h_p);
  EXPECT_NEAR(prof.scalars.at("tau_f_hp_pa"), tau_exact, 1e-6 * std::abs(tau_exact));
  EXPECT_EQ(prof.scalars.at("measured_fluid_profile"), 1.0);
  const auto y = prof.column("y_m"), uf = prof.column("u_f_m_s");
  for (std::size_t k = r.a.bins.interface + 1; k < y.size(); ++k) EXPECT_NEAR(uf[k], u_f(y[k]), 1e-9);
  // Too few measured points above h_p: an error naming the file.
  {
    std::ofstream csv(d.path / "short.csv");
    csv << "y_m,u_f_m_s\n" << h_p + 1e-3 << ",0.001\n" << h_p + 2e-3 << ",0.002\n";
  }
  r.e.velocity_profile = d.path / "short.csv";
  EXPECT_THROW(rc::build_profile(r.e, r.a), rc::ExperimentError);
}

// The side-wall correction divides the clear-fluid flux by the duct factor (DESIGN.md §4) and keeps the
// 2-D value beside it; off by default.
TEST(Reconstruction, SideWallCorrectionDividesTheClearFluidFlux) {
  Analysed r = analysed_run1(202);
  const auto plain = rc::build_profile(r.e, r.a);
  EXPECT_EQ(plain.scalars.at("side_wall_factor"), 1.0);
  EXPECT_EQ(plain.scalars.at("dpdx_pa_m"), plain.scalars.at("dpdx_2d_pa_m"));
  r.e.processing.side_wall_correction = true;
  const auto corrected = rc::build_profile(r.e, r.a);
  const double f = corrected.scalars.at("side_wall_factor");
  const double h_f = r.e.channel_height_m - r.a.h_p;
  EXPECT_NEAR(f, 1 - 0.630 * h_f / r.e.channel_width_m, 0.01);
  // G from the closed form of DESIGN.md §4 with the duct-corrected clear-fluid flux q_f/f, written out here
  // rather than through the library's from_flux (mutation: dropping the division by f in build_profile
  // leaves G at its 2-D value and fails this and the 5 % check below).
  const double eta = r.e.fluid_viscosity_pa_s, u_in = corrected.scalars.at("u_p_in_m_s");
  const double q_corrected = corrected.scalars.at("q_f_m2_s") / f;
  const double G = 6 * eta / (h_f * h_f * h_f) * (h_f * u_in - 2 * q_corrected);
  EXPECT_NEAR(corrected.scalars.at("dpdx_pa_m"), G, 1e-9 * std::abs(G));
  EXPECT_EQ(corrected.scalars.at("dpdx_2d_pa_m"), plain.scalars.at("dpdx_pa_m"));
  EXPECT_GT(std::abs(corrected.scalars.at("dpdx_pa_m")), 1.05 * std::abs(plain.scalars.at("dpdx_pa_m")));
}

TEST(Frames, MaskImageAndRoiLimitTheUsablePixels) {
  rc::RenderPreset p = rc::render_preset("run1");
  rc::Experiment& e = p.experiment;
  e.processing.roi_columns = std::array<int, 2>{10, 300};
  TempDir d("mask");
  cv::Mat mask(600, 320, CV_8U, cv::Scalar(255));
  mask.colRange(100, 120).setTo(0);
  write(d.path / "mask.png", mask);
  e.processing.mask_image = d.path / "mask.png";
  const cv::Mat m = rc::usable_mask(e, 600, 320);
  EXPECT_EQ(m.at<unsigned char>(300, 5), 0);    // outside the ROI
  EXPECT_EQ(m.at<unsigned char>(300, 110), 0);  // masked
  EXPECT_EQ(m.at<unsigned char>(300, 200), 1);
  EXPECT_EQ(m.at<unsigned char>(5, 200), 0);  // the top wall
  EXPECT_EQ(cv::countNonZero(m.row(300)), 290 - 20);
  write(d.path / "small.png", cv::Mat(60, 32, CV_8U, cv::Scalar(255)));
  e.processing.mask_image = d.path / "small.png";
  try {
    rc::usable_mask(e, 600, 320);
    ADD_FAILURE() << "a mask of the wrong size must be refused";
  } catch (const rc::ExperimentError& err) {
    EXPECT_EQ(err.field(), "processing.mask_image");
  }
}

namespace {

// The truth's comparison of an analysis, and the analysis itself (for its tilt fields).
struct Told {
  rc::ImageAnalysis a;
  rc::TruthComparison c;
};
Told analyse_told(const rc::Experiment& e, const rc::RenderedRun& run, const char* name) {
  rc::FrameSet set;
  set.frames_per_burst = run.options.frames_per_burst;
  Told t{rc::analyse_frames(e, as_float(run.frames), set, name), {}};
  t.c = rc::compare_with_truth(e, t.a, rc::build_profile(e, t.a), run.truth);
  return t;
}

}  // namespace

// A camera rolled against the channel (render-frames --tilt-deg): the roll is estimated from the top wall's
// edge and the frames rotated back before the analysis. 8 bursts: with 4, u_p RMS over these seeds and
// rolls spans 1-8 % with or without the roll (the shear layer under h_p), the untilted beds 3-5 %.
// Measured (seed, roll: phi RMS and G error corrected / left in): 108 +2: 0.0022 +0.17 % / 0.0101 -3.52 %;
// 108 -1.5: 0.0233 -0.95 % / 0.0273 -5.54 %; 111 +2: 0.0023 +2.18 % / 0.0109 +0.89 %; 111 -1.5: 0.0068
// -0.97 % / 0.0088 +3.00 %. Mutations (tried): the rotation back by +theta (untilt_map's sign) or
// estimate_tilt's slope sign flipped doubles the roll instead of undoing it, and the analysis refuses the
// frames (the wall's edge crosses the top usable rows: "clear fluid below the top wall").
TEST(ImageMethod, CameraRollIsEstimatedFromTheWallAndUndone) {
  double phi_corrected = 0, phi_left = 0;
  for (const unsigned seed : {108u, 111u})
    for (const double tilt : {2.0, -1.5}) {
      rc::RenderPreset p = rc::render_preset("run1");
      p.options.seed = seed;
      p.options.bursts = 8;
      p.options.tilt_deg = tilt;
      const rc::RenderedRun run = rc::render(p.experiment, p.options, p.model);
      const Told est = analyse_told(p.experiment, run, "estimated");
      std::printf("seed %u, roll %+.2f: estimated %+.4f +- %.4f\n", seed, tilt, est.a.tilt_deg,
                  est.a.tilt_stderr_deg);
      EXPECT_TRUE(est.a.tilt_from_wall && est.a.tilt_corrected);
      EXPECT_NEAR(est.a.tilt_deg, tilt, 0.01);
      EXPECT_LT(est.a.tilt_stderr_deg, 0.02);
      expect_core_targets(est.c, "roll estimated and undone");
      EXPECT_LT(std::abs(est.c.G_rel_error), 0.05);
      rc::Experiment left = p.experiment;
      left.processing.tilt_deg = 0;
      const Told raw = analyse_told(left, run, "left");
      EXPECT_FALSE(raw.a.tilt_corrected);
      std::printf("  left in: h_p error %+.3f d_p, phi RMS %.4f, u_p RMS %.2f %%, G %+.2f %%\n",
                  raw.c.h_p_error_d_p, raw.c.phi_rms, 100 * raw.c.u_p_rms_rel, 100 * raw.c.G_rel_error);
      phi_corrected += est.c.phi_rms, phi_left += raw.c.phi_rms;
    }
  EXPECT_LT(phi_corrected, 0.7 * phi_left);
}

// Without the wall in view (frames cut below it) the roll comes from the interface's edge, whose sparse top
// beads make it poor: measured +0.46 +- 2.6 degrees for a roll of +2 (seed 108, 4 bursts). An estimate
// within 3 standard errors of 0 is reported and not applied. Mutation (tried): without the 3-sigma rule the
// frames are rotated by the noisy estimate (tilt_corrected true).
TEST(ImageMethod, RollFromTheInterfaceIsAppliedOnlyWhenSignificant) {
  rc::RenderPreset p = rc::render_preset("run1");
  p.options.seed = 108;
  p.options.bursts = 4;
  p.options.tilt_deg = 2;
  rc::RenderedRun run = rc::render(p.experiment, p.options, p.model);
  const int cut = 40;
  for (auto& f : run.frames) f = f.rowRange(cut, f.rows).clone();
  rc::Experiment e = p.experiment;
  e.y_zero_row -= cut;
  for (auto* v : {&run.truth.y_m, &run.truth.phi, &run.truth.u_p_m_s}) v->erase(v->begin(), v->begin() + cut);
  const Told t = analyse_told(e, run, "interface");
  std::printf("roll +2 from the interface: %+.3f +- %.3f, corrected %d\n", t.a.tilt_deg, t.a.tilt_stderr_deg,
              t.a.tilt_corrected);
  EXPECT_TRUE(t.a.tilt_estimated);
  EXPECT_FALSE(t.a.tilt_from_wall);
  EXPECT_GT(t.a.tilt_stderr_deg, 0.3);
  EXPECT_EQ(t.a.tilt_corrected, std::abs(t.a.tilt_deg) >= 3 * t.a.tilt_stderr_deg);
  EXPECT_FALSE(t.a.tilt_corrected);
}

// A sheet of finite thickness (beads off its middle glow partially), index-mismatch halos (dark or bright
// rims), and then every optic the analysis does not assume at once: the targets hold against the truth of
// the sheet's mid-plane. The method assumes none of these; phi = phi_c (A - 1)/(A_c - 1) normalises each
// by the static bed, where it acts the same. 8 bursts (see the roll's test). Measured (seed 112; thick sheets
// with PIV on the cut discs): h_p error, phi RMS, u_p RMS, G error: sheet 0.5 d_p -0.050 d_p, 0.0089,
// 4.19 %, +2.05 %; with a dark halo (0.3, 3 px) -0.051, 0.0112, 3.48 %, +2.15 %; bright halo (-0.15, thin
// sheet, grey levels) -0.112, 0.0136, 2.47 %, +5.09 %; every optic (run 1, roll +1.5) +0.044, 0.0103,
// 3.33 %, -2.29 %; every optic (run 12, roll -1) +0.038, 0.0251, 2.97 %, -1.33 %.
// Mutation (tried): the strips matched by plain least squares instead of their correlation read the roll
// 0.10-0.13 degrees off under the uneven sheet and the camera's response (fails the roll check).
TEST(ImageMethod, ThickSheetHaloAndEveryOpticTogetherLeaveTheTargets) {
  struct Case {
    const char* preset;
    double fwhm_d_p, halo, tilt;
    bool camera;  // gamma 0.8, dark 200 (told), sheet +-10 % across, bead contrast spread 0.2
    const char* name;
  };
  const Case cases[] = {{"run1", 0.5, 0, 0, false, "run1, sheet 0.5 d_p"},
                        {"run1", 0.5, 0.3, 0, false, "run1, sheet 0.5 d_p, dark halo"},
                        {"run1", 0, -0.15, 0, false, "run1, bright halo"},
                        {"run1", 0.5, 0.3, 1.5, true, "run1, every optic"},
                        {"run12", 0.5, 0.3, -1.0, true, "run12, every optic"}};
  for (const Case& k : cases) {
    rc::RenderPreset p = rc::render_preset(k.preset);
    p.options.seed = 112;
    p.options.bursts = 8;
    p.options.sheet_fwhm_m = k.fwhm_d_p * p.experiment.particle_diameter_m;
    p.options.halo_level = k.halo;
    p.options.halo_width_px = k.halo != 0 ? 3 : 0;
    p.options.tilt_deg = k.tilt;
    rc::Experiment e = p.experiment;
    // A thick sheet gets PIV on the cut discs (processing.piv_segment); the thin sheet's bright halo does
    // not need it (2.0 % without, 3.2 % with it, seeds 112, 120-123: the clipped rim loses texture).
    e.processing.piv_segment = k.fwhm_d_p > 0;
    if (k.camera) {
      p.options.gamma = 0.8, p.options.dark_level = 200 * (p.options.bit_depth == 8 ? 1.0 / 16 : 1.0);
      p.options.illumination_x = 0.2, p.options.bead_contrast_spread = 0.2;
      e.processing.camera_gamma = p.options.gamma, e.processing.dark_level = p.options.dark_level;
    }
    const rc::RenderedRun run = rc::render(p.experiment, p.options, p.model);
    rc::FrameSet set;
    set.frames_per_burst = p.options.frames_per_burst;
    set.bit_depth = p.options.bit_depth;
    const rc::ImageAnalysis a = rc::analyse_frames(e, as_float(run.frames), set, k.name);
    const rc::TruthComparison c = rc::compare_with_truth(e, a, rc::build_profile(e, a), run.truth);
    if (k.tilt != 0) {
      EXPECT_NEAR(a.tilt_deg, k.tilt, 0.02) << k.name;
    }
    // A thick sheet smears u_p over the top layer when PIV correlates the grey levels: a bead whose equator
    // lies inside the sheet shows its whole outline, so a row sees beads centred up to R below it in full
    // where the mid-plane truth sees their chords, and the top bins read slower (the bed's u_p steepens
    // towards h_p). PIV on the cut discs removes it. u_p RMS over seeds 112, 120-123 (8 bursts), grey levels
    // -> cut discs: sheet 2.6-7.1 -> 1.4-4.2 %, with the dark halo 4.6-9.1 -> 3.0-5.4 %, every optic (run 1)
    // 2.2-8.2 -> 2.4-5.5 %, (run 12) 1.7-9.7 -> 1.1-3.1 %. Seed 120 is the one above 5 % (5.4, 5.5 %); with
    // 16 bursts it reads 1.6, 3.1, 2.3 and 1.3 % (5.9 and 8.0 % on the grey levels), so what is left is the
    // frames' noise. Mutation (tried): piv_segment off, the dark halo's 5.53 % fails the 5 %.
    expect_core_targets(c, k.name, 0.05);
    // A bright rim lifts the top beads' rows towards the clear-fluid line, so the 1 % onset is found lower:
    // h_p -0.125 d_p and G +5.5 % at -0.15 (-0.178 d_p and +7.9 % at -0.3). G within 5 % holds for the
    // rest; the bright halo is held to 8 %.
    EXPECT_LT(std::abs(c.G_rel_error), k.halo < 0 ? 0.08 : 0.05) << k.name;
  }
}

// PIV on the cut discs sets its ramp at half the bead contrast over the laser line: on plain frames (a thin
// sheet) the bed's normalised levels are the fluid's 1 and the renderer's bead_level (0.2 for both presets),
// which the analysis was not told. Measured: bead class 0.238 (run 1) and 0.237 (run 12; blurred edges and
// noise lift it), threshold 0.59 for both. Mutation (tried): the levels not divided by the laser line (grey
// levels of ~3e4 and ~200 all clamp into Otsu's top class, no split; before that was an error it defaulted
// to bead class 0, threshold 0.5): both fail.
TEST(ImageMethod, CutDiscRampSitsAtHalfTheBeadContrast) {
  for (const char* preset : {"run1", "run12"}) {
    rc::RenderPreset p = rc::render_preset(preset);
    p.options.seed = 124;
    p.options.bursts = 1;
    rc::Experiment e = p.experiment;
    e.processing.piv_segment = true;
    const rc::RenderedRun run = rc::render(p.experiment, p.options, p.model);
    rc::FrameSet set;
    set.frames_per_burst = p.options.frames_per_burst;
    const rc::ImageAnalysis a = rc::analyse_frames(e, as_float(run.frames), set, preset);
    std::printf("%s: bead class %.3f, threshold %.3f\n", preset, a.segment_dark, a.segment_threshold);
    EXPECT_NEAR(a.segment_dark, p.options.bead_level, 0.05) << preset;
    EXPECT_NEAR(a.segment_threshold, 0.5 * (1 + p.options.bead_level), 0.05) << preset;
    const auto prof = rc::build_profile(e, a);
    EXPECT_EQ(prof.scalars.at("piv_segment_threshold"), a.segment_threshold) << preset;
    EXPECT_GT(a.segment_separability, 0.9) << preset;  // measured 0.93
    // A bed of one level (here every pixel the same, the interface given) has no beads to cut: a clear error;
    // so has one level with noise (one Gaussian class: Otsu's separability ~2/pi). Mutation (tried): the
    // separability check removed: the noisy bed is cut and the error comes later, from "u_p".
    for (const float noise : {0.0f, 30.0f}) {
      std::vector<cv::Mat> flat = as_float(run.frames);
      cv::RNG rng(7);
      for (cv::Mat& f : flat) rng.fill(f, cv::RNG::NORMAL, 1000.0, std::max(noise, 1e-6f));
      rc::Experiment given = e;
      given.processing.bed_height_m = run.truth.h_p_m;
      given.processing.tilt_deg = 0.0;
      try {
        rc::analyse_frames(given, flat, set, preset);
        ADD_FAILURE() << preset << ": a bed of one level was segmented (noise " << noise << ")";
      } catch (const rc::ExperimentError& x) {
        EXPECT_NE(std::string(x.what()).find("processing.piv_segment"), std::string::npos) << x.what();
      }
    }
    // The ramp itself: 0 at threshold - w, 1/2 at the threshold, 1 at threshold + w, clipped beyond.
    EXPECT_FLOAT_EQ(rc::segment_ramp(0.45f, 0.6f, 0.15f), 0.0f);
    EXPECT_FLOAT_EQ(rc::segment_ramp(0.6f, 0.6f, 0.15f), 0.5f);
    EXPECT_FLOAT_EQ(rc::segment_ramp(0.75f, 0.6f, 0.15f), 1.0f);
    EXPECT_FLOAT_EQ(rc::segment_ramp(0.2f, 0.6f, 0.15f), 0.0f);
    EXPECT_FLOAT_EQ(rc::segment_ramp(1.3f, 0.6f, 0.15f), 1.0f);
  }
}

// G's error budget: phi_c's standard error carried into G by the scale of every phi agrees with two full
// analyses at phi_c -+ its error (which re-derive phi = phi_c (A - 1)/(A_c - 1) and the bed's flux); A_c's
// error is that scale too, h_p's definition (onset against kink) lies within the detector's window, and the
// total is the four in quadrature. Mutation (tried): reconstruct_at ignoring its phi scale gives
// dpdx_err_phi_c_pa_m = 0 against 0.0101 % of G from the two analyses. Measured (seed 113, 4 bursts, G
// 1300 Pa/m): h_p s.e. 4.84 %, definition 1.21 % (0.023 d_p), A_c 0.005 % (s.e. 0.0041), phi_c 0.0101 % for
// phi_c +- 0.01, total 4.98 %; the scale error of phi (and p_p, J, mu) 1.91 %.
TEST(ImageMethod, GErrorBudgetCarriesPhiScaleAndInterfaceDefinition) {
  rc::RenderPreset p = rc::render_preset("run1");
  p.options.seed = 113;
  p.options.bursts = 4;
  const rc::RenderedRun run = rc::render(p.experiment, p.options, p.model);
  rc::FrameSet set;
  set.frames_per_burst = p.options.frames_per_burst;
  const auto frames = as_float(run.frames);
  rc::Experiment e = p.experiment;
  e.phi_c_stderr = 0.01;
  auto summary = [&](const rc::Experiment& x) {
    const rc::ImageAnalysis a = rc::analyse_frames(x, frames, set, "budget");
    return rc::build_profile(x, a).scalars;
  };
  const auto s = summary(e);
  rc::Experiment hi = e, lo = e;
  hi.phi_c += 0.01, lo.phi_c -= 0.01;
  const double two = 0.5 * std::abs(summary(hi).at("dpdx_pa_m") - summary(lo).at("dpdx_pa_m"));
  const double G = std::abs(s.at("dpdx_pa_m"));
  std::printf(
      "G %.2f Pa/m: h_p s.e. %.3f %%, definition %.3f %% (%.3f d_p), A_c %.4f %% (A_c s.e. %.5f), "
      "phi_c %.4f %% (two analyses %.4f %%), total %.3f %%; phi scale %.2f %%\n",
      G, 100 * s.at("dpdx_stderr_pa_m") / G, 100 * s.at("dpdx_err_h_p_definition_pa_m") / G,
      s.at("h_p_definition_m") / e.particle_diameter_m, 100 * s.at("dpdx_err_A_c_pa_m") / G,
      s.at("A_c_stderr"), 100 * s.at("dpdx_err_phi_c_pa_m") / G, 100 * two / G,
      100 * s.at("dpdx_err_total_pa_m") / G, 100 * s.at("phi_scale_rel_err"));
  EXPECT_GT(two, 0.0);
  EXPECT_NEAR(s.at("dpdx_err_phi_c_pa_m"), two, 0.05 * two);
  EXPECT_GT(s.at("A_c_stderr"), 0.0);
  EXPECT_GT(s.at("dpdx_err_A_c_pa_m"), 0.0);
  EXPECT_GT(s.at("h_p_definition_m"), 0.0);
  EXPECT_LT(s.at("h_p_definition_m"), 0.35 * e.particle_diameter_m);  // the kink's window [-0.25, +0.1] d_p
  EXPECT_NEAR(s.at("phi_scale_rel_err"), std::hypot(s.at("A_c_stderr") / (1 - s.at("A_c")), 0.01 / e.phi_c),
              1e-12);
  const double quad =
      std::sqrt(std::pow(s.at("dpdx_stderr_pa_m"), 2) + std::pow(s.at("dpdx_err_h_p_definition_pa_m"), 2) +
                std::pow(s.at("dpdx_err_A_c_pa_m"), 2) + std::pow(s.at("dpdx_err_phi_c_pa_m"), 2));
  EXPECT_NEAR(s.at("dpdx_err_total_pa_m"), quad, 1e-9 * G);
}

// Multi-lag pairs (processing.piv_max_lag): the creeping layer between the static bed and h_c moves
// 0.001-0.5 px per frame, where a consecutive pair's error is a large share of the displacement; pairs up to
// 9 frames apart measure it with about the same error in pixels over up to 9 times the displacement. The
// hard case: 2 bursts and 6 times the preset's read noise (48 levels), six seeds pooled (one seed's 4-5
// bins decide nothing: on the bed with a pore flow seed 114 alone has lag 1 ahead in every bin). Truth: the
// rendered bed's coverage-weighted velocity, averaged over each bin's rows. Measured (seeds 114-119, 27
// bins from 0.0013 to 0.44 px per frame; 2026-12-24): RMS relative error 78 % with consecutive pairs (one
// bin at 0.003 px per frame 400 % off), 12 % up to lag 9; the medians 5.1 % and 5.8 %: the lagged pairs
// remove the slowest bins' outliers and do not lower the typical error (the fastest bins, 0.3-0.44 px per
// frame at lags 6-7, have 3-4 pairs per burst and read 8-26 % off against 3-14 %). The consecutive pairs'
// RMS is that one bin's (sqrt(16/27) = 0.77): the RMS and worst-bin checks below test that the lagged pairs
// remove such outliers, which is all they are shown to do here. Mutation (tried): the
// lag-L displacement divided by 1 instead of L puts the lagged bins up to 913 % off (RMS 345 %): fails.
TEST(ImageMethod, MultiLagPairsMeasureTheCreepingLayer) {
  std::vector<double> one, nine;
  int lagged1 = 0, lagged9 = 0;
  for (int seed = 114; seed < 120; ++seed) {
    rc::RenderPreset p = rc::render_preset("run1");
    p.options.seed = static_cast<std::uint64_t>(seed);
    p.options.bursts = 2;
    p.options.read_noise *= 6;
    const rc::RenderedRun run = rc::render(p.experiment, p.options, p.model);
    rc::FrameSet set;
    set.frames_per_burst = p.options.frames_per_burst;
    const auto frames = as_float(run.frames);
    const double px_per_frame = p.experiment.frame_interval_s / p.experiment.pixel_m();
    auto errors = [&](int max_lag, std::vector<double>& rel, int& lagged) {
      rc::Experiment e = p.experiment;
      e.processing.piv_max_lag = max_lag;
      const rc::ImageAnalysis a = rc::analyse_frames(e, frames, set, "lag");
      for (std::size_t k = 0; k + 1 < a.bins.interface; ++k) {
        double sum = 0;
        int n = 0;
        for (std::size_t r = 0; r < run.truth.y_m.size(); ++r)
          if (std::abs(run.truth.y_m[r] - a.bins.y[k]) < 0.5 * a.bins.height &&
              std::isfinite(run.truth.u_p_m_s[r]))
            sum += run.truth.u_p_m_s[r], ++n;
        const double truth = n > 0 ? sum / n : 0.0, disp = truth * px_per_frame;
        if (!(disp > 0.001 && disp < 0.5) || !std::isfinite(a.u_p[k])) continue;
        rel.push_back(std::abs(a.u_p[k] - truth) / truth);
        lagged += a.u_p_lag[k] > 1 ? 1 : 0;
      }
    };
    const std::size_t before = one.size();
    errors(1, one, lagged1);
    errors(9, nine, lagged9);
    ASSERT_EQ(one.size(), nine.size()) << seed;
    ASSERT_GE(one.size() - before, 3u) << seed;
  }
  auto rms = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x * x;
    return std::sqrt(s / static_cast<double>(v.size()));
  };
  std::vector<double> s1 = one, s9 = nine;
  std::sort(s1.begin(), s1.end());
  std::sort(s9.begin(), s9.end());
  std::printf(
      "creeping layer (%zu bins at 0.001-0.5 px/frame, 6 seeds): relative u_p error, consecutive pairs RMS "
      "%.1f %% median %.1f %% worst %.1f %%; up to lag 9 RMS %.1f %% median %.1f %% worst %.1f %% (%d bins "
      "lagged)\n",
      one.size(), 100 * rms(one), 100 * s1[s1.size() / 2], 100 * s1.back(), 100 * rms(nine),
      100 * s9[s9.size() / 2], 100 * s9.back(), lagged9);
  EXPECT_EQ(lagged1, 0);
  EXPECT_EQ(lagged9, static_cast<int>(nine.size()));
  EXPECT_LT(rms(nine), 0.5 * rms(one));
  EXPECT_LT(s9.back(), 0.5);
}

// Frames streamed from their files (analyse_frames(dir)): the profile is the frames-in-memory one bit for
// bit, with every burst kept (read once) and with none kept (read again at every pass over the frames), on
// a run with a camera response and a roll, so that the preparation (linearised, rotated back) is redone at
// each visit. Mutation (tried): PreparedFrames without set_tilt's cache drop leaves the pre-rotation frames
// in the cache for the analysis (the profiles differ).
TEST(ImageMethod, StreamedFramesGiveTheInMemoryProfile) {
  rc::RenderPreset p = rc::render_preset("run1");
  p.options.seed = 115;
  p.options.bursts = 3;
  p.options.gamma = 0.8;
  p.options.tilt_deg = 1.0;
  p.experiment.processing.camera_gamma = 0.8;
  const rc::RenderedRun run = rc::render(p.experiment, p.options, p.model);
  TempDir dir("streamed");
  rc::write_run(run, p.experiment, dir.path / "run", rc::ImageFormat::kTiff);
  rc::FrameSet set;
  set.frames_per_burst = p.options.frames_per_burst;
  set.bit_depth = p.options.bit_depth;
  const rc::ImageAnalysis mem = rc::analyse_frames(p.experiment, as_float(run.frames), set, "memory");
  const rheobed::rheology::Profile ref = rc::build_profile(p.experiment, mem);
  const long long n = static_cast<long long>(run.frames.size());
  for (const double mb : {2048.0, 0.0}) {
    rc::Experiment e = p.experiment;
    e.processing.frames_in_memory_mb = mb;
    const rc::ImageAnalysis a = rc::analyse_frames(e, dir.path / "run");
    const rheobed::rheology::Profile prof = rc::build_profile(e, a);
    std::printf("frames_in_memory_mb %g: %lld frames decoded for %lld, roll %.4f\n", mb, a.frames_decoded, n,
                a.tilt_deg);
    EXPECT_TRUE(a.tilt_corrected);
    EXPECT_EQ(a.tilt_deg, mem.tilt_deg);
    for (const char* c : {"phi", "u_p_m_s", "tau_pa", "p_p_pa", "J", "mu"}) {
      const auto x = prof.column(c), y = ref.column(c);
      ASSERT_EQ(x.size(), y.size());
      for (std::size_t i = 0; i < x.size(); ++i) {
        if (!(std::isnan(x[i]) && std::isnan(y[i]))) {
          EXPECT_EQ(x[i], y[i]) << c << " row " << i << ", " << mb << " MB";
        }
      }
    }
    if (mb > 0) {
      EXPECT_EQ(a.frames_decoded, 2 * n);  // the roll's pass, then every burst rotated and kept
    } else {
      EXPECT_GT(a.frames_decoded, 8 * n);  // read again at every pass
    }
  }
}

// The flat field (processing.flat_field_image): a sheet 60 % brighter on one side than the other
// (illumination_x 0.6, through a camera response gamma 0.8 that the analysis is told) leaves the mean
// image's clear fluid 1.80 times brighter at one edge than at the other; divided by the rendered
// clear-channel reference it is even to 0.08 % (0.9992), and the targets hold (h_p +0.006 d_p, phi RMS
// 0.0095, u_p 3.61 %, G -0.38 %). The flat lies in the frames' directory and is not taken for a frame
// (list_frames' exclusions). Mutation (tried): the gain not applied in PreparedFrames leaves the ratio at
// 1.80 (fails the evenness check).
TEST(ImageMethod, FlatFieldEvensAnUnevenSheet) {
  rc::RenderPreset p = rc::render_preset("run1");
  p.options.seed = 116;
  p.options.bursts = 3;
  p.options.illumination_x = 0.6;
  p.options.gamma = 0.8;
  p.experiment.processing.camera_gamma = 0.8;
  rc::RenderedRun run = rc::render(p.experiment, p.options, p.model);
  run.flat_field = rc::render_flat_field(p.experiment, p.options);
  TempDir dir("flat");
  rc::write_run(run, p.experiment, dir.path / "run", rc::ImageFormat::kTiff);
  const rc::Experiment told = rc::load_experiment(dir.path / "run" / "experiment.toml");
  ASSERT_TRUE(told.processing.flat_field_image.has_value());
  rc::Experiment plain = told;
  plain.processing.flat_field_image.reset();
  // The clear fluid's left and right edges (16 columns each) over the rows 2 d_p above h_p.
  auto edge_ratio = [&](const rc::ImageAnalysis& a) {
    const cv::Mat& m = a.grey.mean_image;
    const int r1 = static_cast<int>(p.experiment.row_of_y(a.h_p + 0.5 * p.experiment.particle_diameter_m));
    const int r0 = std::max(r1 - static_cast<int>(2 * p.experiment.d_p_px()), a.grey.first_row);
    const double left = cv::mean(m(cv::Range(r0, r1), cv::Range(0, 16)))[0];
    const double right = cv::mean(m(cv::Range(r0, r1), cv::Range(m.cols - 16, m.cols)))[0];
    return right / left;
  };
  const rc::ImageAnalysis a_plain = rc::analyse_frames(plain, dir.path / "run");
  const rc::ImageAnalysis a_flat = rc::analyse_frames(told, dir.path / "run");
  const double uneven = edge_ratio(a_plain), even = edge_ratio(a_flat);
  const rc::TruthComparison c =
      rc::compare_with_truth(told, a_flat, rc::build_profile(told, a_flat), run.truth);
  std::printf("sheet +-30 %%: clear fluid right/left %.4f without the flat field, %.4f with it\n", uneven,
              even);
  EXPECT_GT(uneven, 1.5);
  EXPECT_NEAR(even, 1.0, 0.005);
  expect_core_targets(c, "flat field");
  // A flat of another size: one error naming the key.
  rc::Experiment wrong = told;
  cv::imwrite((dir.path / "small.png").string(), cv::Mat(10, 10, CV_16U, cv::Scalar(1000)));
  wrong.processing.flat_field_image = dir.path / "small.png";
  try {
    rc::analyse_frames(wrong, dir.path / "run");
    ADD_FAILURE() << "expected an error naming processing.flat_field_image";
  } catch (const rc::ExperimentError& e) {
    EXPECT_EQ(e.field(), "processing.flat_field_image") << e.what();
  }
}

// The drag-coupled fluid (processing.fluid_model; rheology/drag_coupled.hpp) against the bed flow the frames
// were rendered from. The truth's assumptions differ from the model's: the bed flow is a continuum whose
// pore fluid slips past the particles under Tenneti et al.'s drag (not van der Hoef et al.'s) and whose
// particles' u_p steepens to 4 mm/s at h_p (run 1); the image sees rigid beads whose tops stay below h_p and
// move at ~1 mm/s. The paper's reconstruction takes the top beads' velocity for the fluid's (u_f(h_p) -84 %)
// and puts the flux on G (|G| 19-27 % too large); the drag-coupled fluid streams through the dilute top
// layer the image measures. Measured (seed 101 run-1-like, 102 run-12-like, 4 bursts; 2026-12-24): |G| 3.8 %,
// 1.6 % too large (issue 15's 5 %); u_f(h_p) 19 %, 22 % slow, since the drag ties the fluid to the beads'
// velocities, slower than the continuum's in the top half diameter. (Against the bed without a pore flow,
// whose fluid moved with the particles: u_f(h_p) +7.3 %, +1.4 %, |G| 5.4 %, 4.9 % too small.)
TEST(ImageMethod, DragCoupledFluidFindsTheFluidAtTheInterfaceAndG) {
  for (const char* name : {"run1", "run12"}) {
    rc::RenderPreset p = rc::render_preset(name);
    p.options.seed = std::string(name) == "run1" ? 101 : 102;
    p.options.bursts = 4;
    if (std::string(name) == "run12") p.options.width_px = 640;
    const rc::RenderedRun run = rc::render(p.experiment, p.options, p.model);
    const auto frames = as_float(run.frames);
    rc::Experiment e = p.experiment;
    e.processing.frames_per_average = p.options.frames_per_burst;
    const rc::TruthComparison paper = analyse_rendered(e, run, frames, name);
    e.processing.fluid_model = rc::FluidModel::kDragCoupled;
    const rc::TruthComparison drag = analyse_rendered(e, run, frames, name);
    std::printf(
        "%s-like: against the bed flow, Couette-Poiseuille u_f(h_p) %+.1f %%, G %+.1f %%; drag-coupled "
        "u_f(h_p) "
        "%+.1f %%, G %+.1f %% (against its own reconstruction of the truth profile %+.2f %%)\n",
        name, 100 * paper.u_f_in_model_rel_error, 100 * paper.G_model_rel_error,
        100 * drag.u_f_in_model_rel_error, 100 * drag.G_model_rel_error, 100 * drag.G_rel_error);
    // Mutation tried: fluid_model ignored by build_profile (the paper's fluid): u_f(h_p) -84 %, G 19-27 %
    // off: this fails.
    EXPECT_LT(std::abs(drag.u_f_in_model_rel_error), 0.30) << name;
    EXPECT_LT(std::abs(drag.G_model_rel_error), 0.05) << name;
    EXPECT_LT(std::abs(drag.G_model_rel_error), 0.7 * std::abs(paper.G_model_rel_error)) << name;
    EXPECT_LT(std::abs(drag.G_rel_error), 0.05) << name;
    // The particles' u_p,in is reported unchanged.
    EXPECT_EQ(drag.u_p_in, paper.u_p_in) << name;
    if (std::string(name) != "run1") continue;
    // A profile the drag cannot be solved on (no bed in the deepest bin: its Darcy condition needs phi > 0)
    // is an input error naming the key, not an internal one. Mutation tried: the catch removed (the
    // rheology library's std::invalid_argument escapes): this fails.
    rc::FrameSet set;
    set.frames_per_burst = run.options.frames_per_burst;
    rc::ImageAnalysis a = rc::analyse_frames(e, frames, set, name);
    a.phi[0] = 0;
    try {
      rc::build_profile(e, a);
      ADD_FAILURE() << "no error for a bed-less deepest bin";
    } catch (const rc::ExperimentError& ex) {
      EXPECT_NE(std::string(ex.what()).find("processing.fluid_model"), std::string::npos) << ex.what();
    }
  }
}
