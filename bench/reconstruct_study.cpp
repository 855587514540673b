// reconstruct-study: error of the image method against its accuracy knobs, with run times (the issue's
// "error against run time" study). Renders run-1-like frames (render-frames' preset, new seeds) and
// reports, per configuration, the mean over seeds of |h_p error| [d_p], phi RMS, u_p RMS [% of u_p,in],
// |G error| [%] (estimated h_p) and the signed error of u_p,in against the truth profile (the top beads' as
// an image sees them, area-weighted on h_p's bin), the signed errors of u_p,in and G against the
// bed flow the frames were rendered from (its fluid velocity at h_p and its pressure gradient), and the
// analysis time (frames in memory: decoding excluded).
//   reconstruct-study [--preset run1|run12] [--seeds N] [--optics plain|all] [--sheet-fwhm-d-p F] [--segment]
//                     [--knob NAME] [--markdown]
// Knobs: bursts (frames averaged, 10 frames a burst), PIV window width, PIV passes, PIV mode (ensemble,
// instantaneous, instantaneous with image deformation), multi-lag pairs, read noise. --optics all renders
// every optic the analysis does not assume (issue 15 §2; as ImageMethod.ThickSheetHaloAndEveryOptic...): a
// sheet 0.5 d_p thick, a dark halo (0.3, 3 px), a camera roll of 1.5 degrees (estimated and undone), a
// camera response gamma 0.8 with a dark offset of 200 levels (both told), the sheet +-10 % across the frame
// and a bead-to-bead contrast spread of 0.2.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "rheobed/reconstruct/analysis.hpp"
#include "rheobed/reconstruct/render.hpp"
#include "rheobed/reconstruct/truth.hpp"

namespace rc = rheobed::reconstruct;
using Clock = std::chrono::steady_clock;

namespace {

struct Row {
  std::string knob, value;
  double h = 0, phi = 0, u = 0, G = 0, u_in = 0, seconds = 0;  // u_in: signed u_p,in error [%]
  double u_in_model = 0, G_model = 0, u_f_model = 0;           // signed errors against the bed flow [%]
  int failed = 0;
};

std::string g_only;       // --knob
bool g_per_seed = false;  // --per-seed

Row evaluate(const std::string& knob, const std::string& value, rc::RenderPreset p, int seeds) {
  Row row{knob, value};
  if (!g_only.empty() && knob != g_only) return row;
  int ok = 0;
  for (int s = 0; s < seeds; ++s) {
    p.options.seed = 1000 + static_cast<std::uint64_t>(s);
    const rc::RenderedRun run = rc::render(p.experiment, p.options, p.model);
    std::vector<cv::Mat> frames;
    for (const auto& f : run.frames) {
      cv::Mat g;
      f.convertTo(g, CV_32F);
      frames.push_back(g);
    }
    rc::FrameSet set;
    set.frames_per_burst = p.options.frames_per_burst;
    set.bit_depth = p.options.bit_depth;  // for the camera response, when told
    rc::Experiment e = p.experiment;
    e.processing.frames_per_average = p.options.frames_per_burst;
    try {
      const auto t0 = Clock::now();
      const auto a = rc::analyse_frames(e, frames, set, "study");
      const auto prof = rc::build_profile(e, a);
      row.seconds += std::chrono::duration<double>(Clock::now() - t0).count();
      const auto c = rc::compare_with_truth(e, a, prof, run.truth);
      row.h += std::abs(c.h_p_error_d_p), row.phi += c.phi_rms, row.u += 100 * c.u_p_rms_rel;
      row.G += 100 * std::abs(c.G_rel_error), row.u_in += 100 * c.u_p_in_rel_error;
      row.u_in_model += 100 * c.u_p_in_model_rel_error, row.G_model += 100 * c.G_model_rel_error;
      row.u_f_model += 100 * c.u_f_in_model_rel_error;
      if (g_per_seed) {
        // The interface's two marks against the truth: the onset of darkening and the kink that is h_p.
        const double d = e.particle_diameter_m;
        const double onset = e.y_of_row(a.interface.departure_row);
        std::printf("  seed %llu %s=%s: h_p %+.3f d_p (onset %+.3f d_p, noise %.4f), u_p,in %+.1f %%\n",
                    static_cast<unsigned long long>(p.options.seed), knob.c_str(), value.c_str(),
                    c.h_p_error_d_p, c.h_p_error_d_p + (onset - a.interface.h_p_m) / d,
                    a.interface.clear_fluid_noise, 100 * c.u_p_in_rel_error);
        // Each burst's ensemble value on h_p's bin against the same truth (NaN: failed its tests).
        const double truth = a.u_p_in / (1 + c.u_p_in_rel_error);
        std::printf("    bursts' u_p,in [%%]:");
        for (double u : a.u_p_in_bursts) std::printf(" %+.1f", 100 * (u / truth - 1));
        std::printf("\n");
      }
      ++ok;
    } catch (const std::exception&) {
      ++row.failed;
    }
  }
  if (ok) {
    row.h /= ok, row.phi /= ok, row.u /= ok, row.G /= ok, row.u_in /= ok, row.seconds /= ok;
    row.u_in_model /= ok, row.G_model /= ok, row.u_f_model /= ok;
  }
  return row;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"reconstruct-study: image-method error against frames averaged, PIV window, passes and noise"};
  std::string preset = "run1";
  int seeds = 3;
  bool markdown = false;
  app.add_option("--preset", preset, "run1 or run12");
  app.add_option("--seeds", seeds, "renderings per configuration")->check(CLI::PositiveNumber);
  std::string optics = "plain";
  app.add_option("--optics", optics, "plain, or all: every optic the analysis does not assume")
      ->check(CLI::IsMember({"plain", "all"}));
  app.add_flag("--markdown", markdown, "print a Markdown table");
  std::string only;
  app.add_option("--knob", only, "only the rows of this knob (its name as printed)");
  double sheet_d_p = -1;
  app.add_option("--sheet-fwhm-d-p", sheet_d_p, "the sheet's thickness [d_p], over --optics's");
  app.add_flag("--per-seed", g_per_seed,
               "print each rendering's h_p, its onset of darkening and u_p,in errors");
  bool segment = false;
  app.add_flag("--segment", segment, "PIV on the cut discs (processing.piv_segment) in every row");
  CLI11_PARSE(app, argc, argv);
  rc::RenderPreset base = rc::render_preset(preset);
  if (optics == "all") {
    rc::RenderOptions& o = base.options;
    o.sheet_fwhm_m = 0.5 * base.experiment.particle_diameter_m;
    o.halo_level = 0.3, o.halo_width_px = 3;
    o.tilt_deg = 1.5;
    o.gamma = 0.8, o.dark_level = 200 * (o.bit_depth == 8 ? 1.0 / 16 : 1.0);
    o.illumination_x = 0.2, o.bead_contrast_spread = 0.2;
    base.experiment.processing.camera_gamma = o.gamma;
    base.experiment.processing.dark_level = o.dark_level;
  }
  g_only = only;
  base.experiment.processing.piv_segment = segment;
  if (sheet_d_p >= 0) base.options.sheet_fwhm_m = sheet_d_p * base.experiment.particle_diameter_m;
  std::vector<Row> rows;
  for (int bursts : {1, 2, 4, 8}) {
    rc::RenderPreset p = base;
    p.options.bursts = bursts;
    rows.push_back(evaluate("bursts x 10 frames", std::to_string(bursts), p, seeds));
  }
  for (int w : {32, 64, 128}) {
    rc::RenderPreset p = base;
    p.experiment.processing.piv_window_px = w;
    rows.push_back(evaluate("PIV window width [px]", std::to_string(w), p, seeds));
  }
  for (int passes : {1, 2, 4}) {
    rc::RenderPreset p = base;
    p.experiment.processing.piv_passes = passes;
    rows.push_back(evaluate("PIV passes", std::to_string(passes), p, seeds));
  }
  for (const char* mode : {"ensemble", "instantaneous", "instantaneous+deform"}) {
    rc::RenderPreset p = base;
    const std::string m = mode;
    p.experiment.processing.piv_mode = m == "ensemble" ? rc::PivMode::kEnsemble : rc::PivMode::kInstantaneous;
    p.experiment.processing.piv_deform = m == "instantaneous+deform";
    rows.push_back(evaluate("PIV mode", m, p, seeds));
  }
  for (int lag : {1, 9}) {
    rc::RenderPreset p = base;
    p.experiment.processing.piv_max_lag = lag;
    rows.push_back(evaluate("PIV max lag (ensemble)", std::to_string(lag), p, seeds));
  }
  for (double f : {0.0, 1.0, 4.0, 16.0}) {
    rc::RenderPreset p = base;
    p.options.read_noise *= f;
    if (f == 0.0) p.options.gain = 0;  // no noise at all
    char v[32];
    std::snprintf(v, sizeof v, "%g", p.options.read_noise);
    rows.push_back(evaluate("read noise [levels]", v, p, seeds));
  }
  // The fluid model (processing.fluid_model) and the drag-coupled solver's grid, its accuracy knob.
  for (const char* model : {"couette-poiseuille", "drag-coupled"}) {
    rc::RenderPreset p = base;
    if (std::string(model) == "drag-coupled")
      p.experiment.processing.fluid_model = rc::FluidModel::kDragCoupled;
    rows.push_back(evaluate("fluid model", model, p, seeds));
  }
  // PIV on the cut discs (processing.piv_segment) and its ramp's half-width (a fraction of the contrast).
  for (double ramp : {0.0, 0.05, 0.15, 0.3}) {
    rc::RenderPreset p = base;
    p.experiment.processing.piv_segment = ramp > 0;
    if (ramp > 0) p.experiment.processing.piv_segment_ramp = ramp;
    char v[32];
    std::snprintf(v, sizeof v, ramp > 0 ? "ramp %g" : "off", ramp);
    rows.push_back(evaluate("PIV on the cut discs", v, p, seeds));
  }
  for (int cells : {5, 10, 20, 40, 80, 160}) {
    rc::RenderPreset p = base;
    p.experiment.processing.fluid_model = rc::FluidModel::kDragCoupled;
    p.experiment.processing.drag_cells_per_d_p = cells;
    rows.push_back(evaluate("drag cells per d_p", std::to_string(cells), p, seeds));
  }
  // A --knob that names no row (evaluate skips the others at no cost) is a mistake, not an empty table.
  if (!only.empty() && std::none_of(rows.begin(), rows.end(), [&](const Row& r) { return r.knob == only; })) {
    std::fprintf(stderr,
                 "reconstruct-study: --knob: expected one of the knobs' names as printed, got \"%s\"\n",
                 only.c_str());
    return 2;
  }
  if (markdown) {
    std::printf(
        "| knob | value | \\|h_p error\\| [d_p] | phi RMS | u_p RMS [%% u_p,in] | \\|G error\\| [%%] | "
        "u_p,in [%%] | u_p,in vs bed flow [%%] | G vs bed flow [%%] | u_f(h_p) vs bed flow [%%] | analysis "
        "[s] | failed "
        "|\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  } else {
    std::printf("%-22s %6s %10s %8s %8s %8s %8s %10s %10s %10s %10s %6s\n", "knob", "value", "h_p[d_p]",
                "phi_rms", "u_p[%]", "G[%]", "u_in[%]", "u_in_bed[%]", "G_bed[%]", "u_f_bed[%]", "seconds",
                "failed");
  }
  for (const auto& r : rows)
    if (g_only.empty() || r.knob == g_only)
      std::printf(
          markdown ? "| %s | %s | %.3f | %.4f | %.2f | %.2f | %+.1f | %+.1f | %+.1f | %+.1f | %.3f | %d |\n"
                   : "%-22s %6s %10.3f %8.4f %8.2f %8.2f %+8.1f %10.1f %10.1f %10.1f %10.3f %6d\n",
          r.knob.c_str(), r.value.c_str(), r.h, r.phi, r.u, r.G, r.u_in, r.u_in_model, r.G_model, r.u_f_model,
          r.seconds, r.failed);
  return 0;
}
