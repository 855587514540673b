// The image method end to end on rendered frames it was not tuned on (new seeds, another laser decay and
// noise), against the accuracy targets, and every kind of bad input (one error naming the field).
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "rheobed/reconstruct/analysis.hpp"
#include "rheobed/reconstruct/frames.hpp"
#include "rheobed/reconstruct/render.hpp"
#include "rheobed/reconstruct/truth.hpp"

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
  }
  const auto& c = acc.estimated;
  std::printf(
      "%s: h_p error %+.3f d_p, phi RMS %.4f (%d bins), u_p RMS %.2f %% of u_p,in (%d bins), G error %+.2f "
      "%% "
      "(reported stderr %.2f %%), with the true h_p: G %+.2f %%, u_p %.2f %%\n",
      name, c.h_p_error_d_p, c.phi_rms, c.phi_bins, 100 * c.u_p_rms_rel, c.u_p_bins, 100 * c.G_rel_error,
      100 * c.G_stderr_rel, 100 * acc.given.G_rel_error, 100 * acc.given.u_p_rms_rel);
  return acc;
}

void expect_targets(const Accuracy& acc) {
  const auto& c = acc.estimated;
  EXPECT_LT(std::abs(c.h_p_error_d_p), 0.3);
  EXPECT_LT(c.phi_rms, 0.04);
  EXPECT_GE(c.phi_bins, 4);
  EXPECT_LT(c.u_p_rms_rel, 0.05);
  EXPECT_GE(c.u_p_bins, 3);
  EXPECT_LT(std::abs(c.G_rel_error), 0.15);
  EXPECT_LT(std::abs(acc.given.G_rel_error), 0.02);
  EXPECT_LT(acc.given.u_p_rms_rel, 0.05);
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

// The instantaneous-vector mode (per-pair vectors, normalised median test on the 2-D field, bin means of
// the valid vectors) runs on the same frames, but a single pair of 64x20 windows on ~40-px beads holds too
// little texture: many vectors fail the median test and the survivors are biased (measured: 33 % RMS
// error, 27 % rejected, against 2.5 % for the ensemble). That is why the ensemble is the default; the
// instantaneous mode is for seeded (tracer) images, where the PIV tests above measure it.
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

TEST(ImageMethod, NoDetectableInterfaceIsAnErrorNamingTheInterface) {
  rc::RenderPreset no_bed = rc::render_preset("run1");
  no_bed.model.h_p_m = 0.03;  // far below the frame: only clear fluid in view
  EXPECT_EQ(analysis_error_field(no_bed), "interface");
  rc::RenderPreset full = rc::render_preset("run1");
  full.model.h_p_m = full.experiment.channel_height_m - 0.1e-3;  // the bed reaches the top wall
  EXPECT_EQ(analysis_error_field(full), "interface");
}

TEST(ImageMethod, GivenBedHeightOutsideTheFrameIsRefused) {
  rc::RenderPreset p = rc::render_preset("run1");
  p.experiment.processing.bed_height_m = 0.01;
  EXPECT_EQ(analysis_error_field(p), "processing.bed_height_m");
}
