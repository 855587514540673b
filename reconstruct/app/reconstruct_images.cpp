// reconstruct-images: laser-sheet frames of one run of the channel experiment -> a rheology Profile
// (the paper's §2; DESIGN.md §3-§4).
//
//   reconstruct-images --frames DIR --meta experiment.toml --out run.h5 [--csv run.csv]
//                      [--summary run.json] [--series bursts.csv] [--plots DIR] [--set table.key=value ...]
//   reconstruct-images --manifest runs.toml --out-dir DIR   (every run; DIR/summary.csv; manifest.hpp)
// Exit 0 on success, 2 on bad input or usage (one line on stderr naming the file, the field and what was
// expected; nothing is written), 1 on an internal failure. Outputs are written atomically and only after
// the whole analysis succeeded.
#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "rheobed/base/atomic_file.hpp"
#include "rheobed/base/constants.hpp"
#include "rheobed/base/error.hpp"
#include "rheobed/base/paths.hpp"
#include "rheobed/base/program.hpp"
#include "rheobed/base/provenance.hpp"
#include "rheobed/reconstruct/analysis.hpp"
#include "rheobed/reconstruct/experiment.hpp"
#include "rheobed/reconstruct/frames.hpp"
#include "rheobed/reconstruct/manifest.hpp"
#include "rheobed/rheology/profile_io.hpp"

namespace fs = std::filesystem;
namespace rc = rheobed::reconstruct;
namespace rr = rheobed::rheology;

namespace {

// The data behind the paper's figure exp: the averaged image, the grey-level profile with its fit and h_p.
void write_plot_data(const fs::path& dir, const rc::Experiment& e, const rc::ImageAnalysis& a) {
  rheobed::base::create_output_directory(dir);
  cv::Mat img;
  double lo = 0, hi = 0;
  cv::minMaxLoc(a.grey.mean_image, &lo, &hi);
  a.grey.mean_image.convertTo(img, CV_8U, 255.0 / std::max(hi - lo, 1e-9),
                              -lo * 255.0 / std::max(hi - lo, 1e-9));
  rheobed::base::write_atomically(dir / "mean_image.png", [&](const fs::path& tmp) {
    if (!cv::imwrite(tmp.string() + ".png", img)) throw std::runtime_error("cannot write " + tmp.string());
    fs::rename(tmp.string() + ".png", tmp);
  });
  std::ostringstream out;
  {
    out << "# h_p_m=" << rr::format_double(a.h_p) << " h_c_m=" << rr::format_double(a.h_c)
        << " y_zero_row=" << rr::format_double(e.y_zero_row)
        << " mm_per_pixel=" << rr::format_double(e.mm_per_pixel)
        << " d_p_m=" << rr::format_double(e.particle_diameter_m) << " phi_c=" << rr::format_double(e.phi_c)
        << "\n";
    out << "row,y_m,P_I,P_I_smoothed,clear_fluid_line,A\n";
    double a0 = 0, b0 = 0;
    for (const auto& l : a.laser) a0 += l.a, b0 += l.b;
    a0 /= static_cast<double>(a.laser.size()), b0 /= static_cast<double>(a.laser.size());
    for (std::size_t r = 0; r < a.grey.y.size(); ++r) {
      const double sm = a.interface.smoothed.empty() ? rheobed::base::kNaN : a.interface.smoothed[r];
      out << r << ',' << rr::format_double(a.grey.y[r]) << ',' << rr::format_double(a.grey.mean[r]) << ','
          << rr::format_double(sm) << ',' << rr::format_double(a0 + b0 * a.grey.y[r]) << ','
          << rr::format_double(a.A_row[r]) << '\n';
    }
  }
  rheobed::base::write_text_atomically(dir / "grey_profile.csv", out.str());
}

// One run: frames + experiment.toml -> the Profile and its optional outputs (atomically, after the whole
// analysis succeeded). Returns the profile (for the manifest's summary); the one-line report goes to stdout.
struct RunOutputs {
  fs::path out, csv, summary, series, plots;
};

rr::Profile analyse_run(const fs::path& frames, const fs::path& meta, const RunOutputs& o,
                        const std::vector<std::string>& sets) {
  const fs::path &out = o.out, &csv = o.csv, &summary = o.summary, &series = o.series, &plots = o.plots;
  const rc::Experiment e = rc::load_experiment(meta, sets);
  std::vector<fs::path> inputs{meta};
  const rc::FrameSet listed =
      rc::list_frames(frames, e.processing.frames_per_average, rc::reference_images(e));
  inputs.insert(inputs.end(), listed.paths.begin(), listed.paths.end());
  if (e.processing.mask_image) inputs.push_back(*e.processing.mask_image);
  if (e.velocity_profile) inputs.push_back(*e.velocity_profile);
  // Before the analysis: no output may overwrite an input (a frame, the toml) or another output.
  rheobed::base::check_outputs({{"--out", out},
                                {"--csv", csv},
                                {"--summary", summary},
                                {"--series", series},
                                {"--plots", plots, true}},
                               inputs);
  const rc::ImageAnalysis a = rc::analyse_frames(e, frames);
  rr::Profile profile = rc::build_profile(e, a);
  profile.provenance = rheobed::base::make_provenance("reconstruct-images", rc::to_toml(e), inputs);
  profile.scalars["seconds_io"] = a.seconds_io;
  profile.scalars["seconds_compute"] = a.seconds_compute;
  for (const fs::path& f : {out, csv, summary, series})  // parent directories of the outputs are created
    if (!f.empty() && f.has_parent_path()) rheobed::base::create_output_directory(f.parent_path());
  rr::write_profile_hdf5(profile, out);
  if (!csv.empty()) rr::write_profile_csv(profile, csv);
  if (!summary.empty()) rr::write_profile_summary_json(profile, summary);
  if (!series.empty()) {
    // One row per burst; h_p is NaN for a burst too noisy for its own interface (or all bursts when
    // processing.bed_height_m is given), u_p,in NaN where its ensemble failed the PIV tests.
    std::ostringstream t;
    t << "burst,first_frame,h_p_m,u_p_in_m_s,P0l,y0_m\n";
    for (int b = 0; b < a.frames.bursts; ++b) {
      const auto at = [](const std::vector<double>& v, int i) {
        return i < static_cast<int>(v.size()) ? v[static_cast<std::size_t>(i)] : rheobed::base::kNaN;
      };
      const auto& first = a.frames.paths[static_cast<std::size_t>(b * a.frames.frames_per_burst)];
      t << b << ',' << first.filename().string() << ',' << rr::format_double(at(a.h_p_bursts, b)) << ','
        << rr::format_double(at(a.u_p_in_bursts, b)) << ',' << rr::format_double(a.laser[b].P0l()) << ','
        << rr::format_double(a.laser[b].y0()) << '\n';
    }
    rheobed::base::write_text_atomically(series, t.str());
  }
  if (!plots.empty()) {
    write_plot_data(plots, e, a);
    const std::string script = std::string(RHEOBED_SCRIPT_DIR) + "/plot_experiment.py";
    const std::string cmd =
        "/usr/bin/python3 '" + script + "' '" + plots.string() + "' '" + out.string() + "' > /dev/null";
    if (std::system(cmd.c_str()) != 0)
      throw std::runtime_error("plotting failed: " + cmd + " (needs Debian's python3-matplotlib)");
  }
  std::cout << "reconstruct-images: " << a.frames.bursts << " bursts of " << a.frames.frames_per_burst
            << " frames, h_p = " << a.h_p * 1e3 << " mm (+- " << a.h_p_stderr * 1e3
            << "), h_c = " << a.h_c * 1e3 << " mm, u_p,in = " << profile.scalars.at("u_p_in_m_s") * 1e3
            << " mm/s, G = " << profile.scalars.at("dpdx_pa_m") << " Pa/m, io " << a.seconds_io
            << " s, compute " << a.seconds_compute << " s -> " << out.string() << "\n";
  return profile;
}

// --manifest: every run of the manifest into DIR (NAME.h5, NAME.json, NAME_bursts.csv), then DIR/summary.csv
// with one row per run, failed runs included (their error in the last column). Exit 2 when any failed.
int run_manifest(const fs::path& manifest, const fs::path& dir, const std::vector<std::string>& sets) {
  const std::vector<rc::ManifestRun> runs = rc::read_manifest(manifest);
  rheobed::base::create_output_directory(dir);
  static const char* kColumns[] = {"bursts",    "h_p_m",       "h_p_stderr_m", "h_c_m",
                                   "h_s_m",     "u_p_in_m_s",  "phi_in",       "A_c",
                                   "dpdx_pa_m", "tau_f_hp_pa", "q_bed_m2_s",   "seconds_compute"};
  std::ostringstream table;
  table << "name,frames";
  for (const char* c : kColumns) table << ',' << c;
  table << ",error\n";
  int failed = 0;
  for (const rc::ManifestRun& r : runs) {
    table << r.name << ',' << r.frames.string();
    try {
      const rr::Profile p = analyse_run(
          r.frames, r.meta,
          {dir / (r.name + ".h5"), {}, dir / (r.name + ".json"), dir / (r.name + "_bursts.csv"), {}}, sets);
      for (const char* c : kColumns) {
        const auto it = p.scalars.find(c);
        table << ',' << rr::format_double(it == p.scalars.end() ? rheobed::base::kNaN : it->second);
      }
      table << ",\n";
    } catch (const rheobed::base::InputError& e) {
      ++failed;
      for (std::size_t k = 0; k < std::size(kColumns); ++k) table << ",nan";
      std::string what = e.what();
      for (char& ch : what)
        if (ch == ',' || ch == '\n') ch = ';';
      table << ',' << what << '\n';
      std::cerr << "reconstruct-images: run " << r.name << ": " << e.what() << "\n";
    }
  }
  rheobed::base::write_text_atomically(dir / "summary.csv", table.str());
  std::cout << "reconstruct-images: " << runs.size() - static_cast<std::size_t>(failed) << " of "
            << runs.size() << " runs -> " << (dir / "summary.csv").string() << "\n";
  if (failed > 0)
    throw rheobed::base::InputError(manifest.string(), "run",
                                    "runs that all analyse: " + std::to_string(failed) + " of " +
                                        std::to_string(runs.size()) + " failed (their errors are in " +
                                        (dir / "summary.csv").string() + ")");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "reconstruct-images: laser-sheet frames -> h_p, phi(y), u_p(y) -> Couette-Poiseuille -> rheology "
      "profile"};
  fs::path frames, meta, out, csv, summary, series, plots;
  bool reference = false;
  app.add_option("--frames", frames,
                 "directory of frames (*.png, *.tif, *.tiff; 8/16-bit grey, sorted by name)");
  app.add_option("--meta", meta, "experiment.toml (DESIGN.md §3)");
  app.add_option("--out", out, "the Profile (HDF5, .h5)");
  app.add_flag("--experiment-reference", reference,
               "print every experiment.toml key with its unit, default and bound (Markdown), and exit");
  app.add_option("--csv", csv, "also write the Profile as CSV");
  app.add_option("--summary", summary, "also write the JSON summary (scalars)");
  app.add_option(
      "--series", series,
      "also write the per-burst time series (CSV: burst, first_frame, h_p_m, u_p_in_m_s, P0l, y0_m)");
  app.add_option("--plots", plots, "write the paper's figure exp for the run (PNG, PDF) and its data here");
  fs::path manifest, out_dir;
  app.add_option("--manifest", manifest,
                 "analyse every [[run]] of this TOML manifest into --out-dir, with one summary.csv");
  app.add_option("--out-dir", out_dir, "with --manifest: the directory of the runs' outputs");
  std::vector<std::string> sets;
  app.add_option("--set", sets,
                 "override an experiment.toml key, table.key=value (repeatable; a TOML value, e.g. --set "
                 "'processing.fluid_model=\"drag-coupled\"'; with --manifest, every run's); the profile's "
                 "provenance records the resolved experiment");
  return rheobed::base::run_program("reconstruct-images", app, argc, argv, [&] {
    if (reference) {
      std::cout << rc::experiment_reference();
      return 0;
    }
    if (!manifest.empty()) {
      for (const auto& [option, value] : {std::pair{"--frames", frames},
                                          {"--meta", meta},
                                          {"--out", out},
                                          {"--csv", csv},
                                          {"--summary", summary},
                                          {"--series", series},
                                          {"--plots", plots}})
        if (!value.empty()) throw rheobed::base::UsageError(option, "is for one run: not with --manifest");
      if (out_dir.empty()) throw rheobed::base::UsageError("--out-dir", "is required with --manifest");
      return run_manifest(manifest, out_dir, sets);
    }
    if (!out_dir.empty()) throw rheobed::base::UsageError("--out-dir", "is for --manifest");
    for (const auto& [option, value] : {std::pair{"--frames", frames}, {"--meta", meta}, {"--out", out}})
      if (value.empty()) throw rheobed::base::UsageError(option, "is required (see --help)");
    if (std::error_code ec; !fs::is_directory(frames, ec))
      throw rheobed::base::InputError(frames.string(), "--frames",
                                      "expected a directory of frames (*.png, *.tif, *.tiff)");
    analyse_run(frames, meta, {out, csv, summary, series, plots}, sets);
    return 0;
  });
}
