// render-frames: synthetic laser-sheet frames of the channel experiment with their exact truth
// (reconstruct/README.md "Renderer"; render.hpp).
//
//   render-frames --out DIR [--preset run1|run12] [--seed N] [--bursts N] [--frames-per-burst N]
//                 [--format tiff|png] [--bit-depth 8|16] [--width PX] [--height PX] [--noise-read SIGMA]
//                 [--gain G] [--blur SIGMA] [--y0 M] [--drift F] [--illumination-x F] [--dark-level L]
//                 [--gamma G] [--sensor-bits B] [--bead-contrast-spread S] [--tilt-deg T]
//                 [--sheet-fwhm-mm W] [--halo-level H --halo-width PX] [--snapshot FILE...]
//                 [--flat-field] [--overwrite]
//
// Writes DIR/frame_BBB_FF.{tif,png}, DIR/experiment.toml, DIR/truth.csv, DIR/truth.json (atomically).
// Options not given keep the preset's values. With --snapshot the beads come from DNS snapshots (one per
// burst, cycled) instead of the preset's bed model; --preset dns also takes the experiment (channel, fluid,
// beads, Q_f, phi_c, image scale, frame interval) from them, with the camera of --optics (render.hpp
// dns_preset): the closed loop DNS -> frames -> reconstruct-images. Exit 0 on success, 2 on bad usage or
// input (one line on stderr), 1 on an internal failure.
#include <CLI/CLI.hpp>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "rheobed/base/error.hpp"
#include "rheobed/base/paths.hpp"
#include "rheobed/base/program.hpp"
#include "rheobed/reconstruct/experiment.hpp"
#include "rheobed/reconstruct/render.hpp"

namespace fs = std::filesystem;
namespace rc = rheobed::reconstruct;

int main(int argc, char** argv) {
  CLI::App app{"Render synthetic laser-sheet frames of the channel experiment with their exact truth"};
  fs::path out;
  std::string preset = "run1", format;
  std::uint64_t seed = 0;
  int bursts = 0, frames = 0, bit_depth = 0, width = 0, height = 0, sensor_bits = 0;
  double read_noise = 0, gain = 0, blur = 0, y0 = 0, drift = 0, illumination_x = 0, dark = 0, gamma = 1,
         contrast_spread = 0, tilt = 0, sheet_mm = 0, halo_level = 0, halo_width = 0;
  std::vector<fs::path> snapshots;
  bool overwrite = false;
  app.add_option("--out", out, "output directory (created; refused if not empty without --overwrite)")
      ->required();
  app.add_option("--preset", preset,
                 "run1 (borosilicate, 16-bit TIFF), run12 (PMMA, 8-bit PNG), or dns: the experiment of the "
                 "--snapshot files' run (the closed loop) with the camera of --optics")
      ->capture_default_str();
  std::string optics = "run12";
  double displacement = 2;
  app.add_option("--optics", optics, "dns preset: the camera of run1 or run12")->capture_default_str();
  app.add_option("--displacement-px", displacement,
                 "dns preset: the frame interval moves the 95th percentile of |u_x| of the beads this far")
      ->capture_default_str();
  auto* o_seed = app.add_option("--seed", seed, "random seed (packings, thinning, drift, noise)")
                     ->check(CLI::NonNegativeNumber);
  auto* o_bursts = app.add_option("--bursts", bursts, "number of bursts (independent bed configurations)");
  auto* o_frames = app.add_option("--frames-per-burst", frames, "frames per burst (>= 2)");
  auto* o_format = app.add_option("--format", format, "tiff or png");
  auto* o_bits = app.add_option("--bit-depth", bit_depth, "8 or 16");
  auto* o_width = app.add_option("--width", width, "frame width [px]");
  auto* o_height =
      app.add_option("--height", height, "frame height [px] (the top wall stays in the top rows)");
  auto* o_read = app.add_option("--noise-read", read_noise, "read noise sigma [grey levels]");
  auto* o_gain = app.add_option("--gain", gain, "electrons per grey level for shot noise (0: none)");
  auto* o_blur = app.add_option("--blur", blur, "Gaussian optics blur sigma [px] (0: none)");
  auto* o_y0 = app.add_option("--y0", y0, "decay length y0 of the sheet's intensity [m]");
  auto* o_drift = app.add_option("--drift", drift, "per-burst relative laser drift of P0l and y0");
  auto* o_illum = app.add_option("--illumination-x", illumination_x,
                                 "relative variation of the sheet's intensity across the frame (0: uniform)");
  auto* o_dark = app.add_option("--dark-level", dark, "camera dark offset [grey levels]");
  auto* o_gamma = app.add_option("--gamma", gamma, "camera response exponent (1: linear)");
  auto* o_contrast = app.add_option("--bead-contrast-spread", contrast_spread,
                                    "relative spread of the beads' levels (0: all at the preset's level)");
  auto* o_sensor =
      app.add_option("--sensor-bits", sensor_bits, "the sensor's bits (levels clip at 2^bits - 1)");
  auto* o_tilt =
      app.add_option("--tilt-deg", tilt, "camera roll against the channel [degrees] (|tilt| <= 5)");
  auto* o_sheet = app.add_option("--sheet-fwhm-mm", sheet_mm,
                                 "the sheet's thickness, FWHM of a Gaussian [mm] (0: a plane)");
  auto* o_halo = app.add_option("--halo-level", halo_level,
                                "share of the fluid's light lost in a rim outside each bead (<0: bright)");
  auto* o_halo_w = app.add_option("--halo-width", halo_width, "width of the halo rim [px]");
  app.add_option("--snapshot", snapshots, "DNS snapshot files (.h5), one per burst, cycled");
  bool flat_field = false;
  app.add_flag(
      "--flat-field", flat_field,
      "also write flat_field.tif/.png (the clear channel through the same sheet and camera) and name "
      "it in experiment.toml");
  app.add_flag("--overwrite", overwrite, "replace an existing non-empty output directory");
  return rheobed::base::run_program("render-frames", app, argc, argv, [&] {
    rc::RenderPreset p;
    // The renderer states a bad option as std::invalid_argument "FIELD: expected ..." (render.hpp); here
    // every option is the user's, so it is a usage error naming the option that set the field.
    auto as_usage = [](const auto& f) {
      static const std::pair<const char*, const char*> kOptionOf[] = {
          {"width_px", "--width"},
          {"height_px", "--height"},
          {"bursts", "--bursts"},
          {"frames_per_burst", "--frames-per-burst"},
          {"y0_m", "--y0"},
          {"drift", "--drift"},
          {"blur_px", "--blur"},
          {"gain", "--gain"},
          {"read_noise", "--noise-read"},
          {"bit_depth", "--bit-depth"},
          {"illumination_x", "--illumination-x"},
          {"dark_level", "--dark-level"},
          {"gamma", "--gamma"},
          {"sensor_bits", "--sensor-bits"},
          {"bead_contrast_spread", "--bead-contrast-spread"},
          {"tilt_deg", "--tilt-deg"},
          {"sheet_fwhm_m", "--sheet-fwhm-mm"},
          {"halo_level", "--halo-level"},
          {"halo_width_px", "--halo-width"},
          {"format", "--format"}};
      try {
        return f();
      } catch (const std::invalid_argument& e) {
        std::string what = e.what();
        for (const auto& [field, option] : kOptionOf)
          if (what.rfind(std::string(field) + ":", 0) == 0)
            what = std::string(option) + what.substr(std::string(field).size());
        throw rheobed::base::InputError("", "", what);
      }
    };
    as_usage([&] {
      if (preset == "dns" && snapshots.empty())
        throw std::invalid_argument("--preset dns: expected --snapshot files (the run to image)");
      p = preset == "dns" ? rc::dns_preset(snapshots, optics, displacement) : rc::render_preset(preset);
      rc::RenderOptions& o = p.options;
      if (*o_seed) o.seed = seed;
      if (*o_bursts) o.bursts = bursts;
      if (*o_frames) o.frames_per_burst = frames;
      if (*o_format) p.format = rc::parse_image_format(format);
      if (*o_bits) o.bit_depth = bit_depth;
      if (*o_width) o.width_px = width;
      if (*o_height) o.height_px = height;
      if (*o_read) o.read_noise = read_noise;
      if (*o_gain) o.gain = gain;
      if (*o_blur) o.blur_px = blur;
      if (*o_y0) o.y0_m = y0;
      if (*o_drift) o.drift = drift;
      if (*o_illum) o.illumination_x = illumination_x;
      if (*o_dark) o.dark_level = dark;
      if (*o_gamma) o.gamma = gamma;
      if (*o_sensor) o.sensor_bits = sensor_bits;
      if (*o_contrast) o.bead_contrast_spread = contrast_spread;
      if (*o_tilt) o.tilt_deg = tilt;
      if (*o_sheet) o.sheet_fwhm_m = sheet_mm * 1e-3;
      if (*o_halo) o.halo_level = halo_level;
      if (*o_halo_w) o.halo_width_px = halo_width;
      rc::validate(o);
      // The library renders saturated frames when asked (the analysis's saturation check is tested so); a
      // user asking for a depth that cannot hold the preset's fluid level gets frames that are refused.
      const double top = o.top_level();
      if (o.P0l * (1 + 3 * o.drift) > top)
        throw std::invalid_argument(
            "bit_depth: expected a depth (and --sensor-bits) whose largest level " +
            std::to_string(static_cast<int>(top)) + " holds the preset's fluid level " +
            std::to_string(static_cast<int>(o.P0l)) + " (with drift): the frames would saturate");
      if (o.frames_per_burst < 2)
        throw std::invalid_argument("--frames-per-burst: expected >= 2 (PIV pairs within a burst)");
      return 0;
    });
    // --overwrite replaces DIR: no snapshot it reads may lie inside it; without it DIR must be new or empty.
    rheobed::base::check_outputs({{"--out", out, true, overwrite}}, snapshots);
    std::error_code ec;
    if (!overwrite && fs::is_directory(out, ec) && !fs::is_empty(out, ec))
      throw rheobed::base::OutputError("--out " + out.string(),
                                       "exists and is not empty: pass --overwrite to replace it");
    rc::RenderedRun run = as_usage([&] {
      return snapshots.empty() ? rc::render(p.experiment, p.options, p.model)
                               : rc::render_snapshots(p.experiment, p.options, snapshots);
    });
    if (flat_field) run.flat_field = rc::render_flat_field(p.experiment, p.options);
    as_usage([&] {
      rc::write_run(run, p.experiment, out, p.format, overwrite);
      return 0;
    });
    std::cout << "render-frames: " << run.frames.size() << " frames (" << p.options.bursts << " bursts) in "
              << out.string() << '\n';
    return 0;
  });
}
