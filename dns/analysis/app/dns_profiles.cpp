// dns-profiles: a run-dns output directory -> coarse-grained, double-averaged depth profiles and stress
// balances -> a rheology Profile for fit-rheology (DESIGN.md §3, §5 "Analysis"; the paper's §3-4).
//
//   dns-profiles DIR --from T0 --to T1 --out profile.h5 [--csv profile.csv] [--summary s.json]
//                [--plots DIR] [--kernel-width-d-p 1.5] [--dy-d-p 0.1] [--blocks N]
//                [--y-ref-m Y] [--exclude-below-y-ref 0.68] [--interface-phi 0.05] [--keep-above-interface]
//                [--static-strain 0.01] [--rate fluid|particles]
// The snapshots DIR/snapshots/snap_*.h5 with T0 <= time_s <= T1 are averaged in time by the trapezoidal
// rule over their times (the method: depth_profiles.hpp, docs/dns-profiles.md). --blocks N also cuts them
// into N consecutive blocks of (nearly) equal snapshot counts and writes each as its own Profile, OUT with
// ".block_K" before the extension (profile.block_1.h5, ...; the CSV likewise): independent replicates of one
// run for `fit-rheology profile.block_*.h5 --scheme replicates`. Time blocks rather than running statistics
// in run-dns: the blocks need no change of the engine or its checkpoints, any window can be re-cut after the
// run, and a block longer than the flow's correlation time is an honest replicate.
// --reduced-run DIR2 also writes the window as a run directory of reduced snapshots (DIR2/scene.toml and
// DIR2/snapshots/snap_*.h5 with /fluid_planes instead of /fluid: depth_profiles.hpp FluidPlanes), which
// dns-profiles reads to the same Profile bit for bit, at a thousandth of the size of the fluid fields: how
// datasets/dns bundles runs.
// The static base (the rows from the bottom up strained less than --static-strain over the window) is
// flagged static_bed = 1, which fit-rheology leaves out (depth_profiles.hpp static_base_top); y_ref is the
// scene's paper_run.reference_height_m when it sets one. --rate particles makes du_p/dy the rate of the
// rheology columns instead of the fluid's d<u_f>/dy (the paper's; AnalysisOptions::rate says when it
// matters). Exit 0 on success, 2 on bad input (one line naming the file and the field), 1 on an internal
// failure. Outputs are written atomically after the whole window was read.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>

#include "rheobed/base/atomic_file.hpp"
#include "rheobed/base/error.hpp"
#include "rheobed/base/paths.hpp"
#include "rheobed/base/program.hpp"
#include "rheobed/base/provenance.hpp"
#include "rheobed/base/reporter.hpp"
#include "rheobed/base/text_file.hpp"
#include "rheobed/dns/analysis/depth_profiles.hpp"
#include "rheobed/rheology/profile_io.hpp"

namespace fs = std::filesystem;
namespace da = rheobed::dns::analysis;
namespace rr = rheobed::rheology;

namespace {

fs::path block_path(const fs::path& p, int k) {
  fs::path out = p;
  out.replace_filename(p.stem().string() + ".block_" + std::to_string(k) + p.extension().string());
  return out;
}

void write_outputs(const rr::Profile& profile, const fs::path& out, const fs::path& csv,
                   const fs::path& summary) {
  rr::write_profile_hdf5(profile, out);
  if (!csv.empty()) rr::write_profile_csv(profile, csv);
  if (!summary.empty()) rr::write_profile_summary_json(profile, summary);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "dns-profiles: run-dns snapshots -> coarse-grained depth profiles and stress balances -> "
      "rheology profile"};
  fs::path dir, out, csv, summary, plots, reduced;
  double t0 = 0, t1 = 0;
  int blocks = 1;
  da::AnalysisOptions options;
  app.add_option("DIR", dir, "a run-dns output directory (scene.toml, snapshots/)");
  app.add_option("--from", t0, "the window's first time [s] (snapshots with time_s >= T0)");
  app.add_option("--to", t1, "the window's last time [s] (snapshots with time_s <= T1)");
  app.add_option("--out", out, "the Profile (HDF5, .h5)");
  app.add_option("--csv", csv, "also write the Profile as CSV");
  app.add_option("--summary", summary, "also write the JSON summary (scalars)");
  app.add_option("--plots", plots,
                 "write the stress balances and flow profiles (PNG, PDF) and the data behind them here");
  app.add_option("--kernel-width-d-p", options.kernel_width_d_p,
                 "coarse-graining kernel's half support in particle diameters (the paper: 1.5)");
  app.add_option("--dy-d-p", options.dy_d_p, "output spacing in particle diameters");
  app.add_option("--blocks", blocks, "also write N time-block Profiles (replicates for fit-rheology)");
  app.add_option(
      "--y-ref-m", options.y_ref_m,
      "reference length y_ref [m] (default: the scene's paper_run.reference_height_m, else L_y/3)");
  app.add_option("--static-strain", options.static_strain,
                 "rows from the bottom up strained less than this over the window are the static base "
                 "(static_bed = 1; 0: no column)");
  std::string rate = "fluid";
  app.add_option("--rate", rate,
                 "the shear rate of gamma_dot_1_s, J, eta_s and eta_n: fluid (d<u_f>/dy, the paper's) or "
                 "particles (du_p/dy); both are written beside it");
  app.add_option("--exclude-below-y-ref", options.exclude_below_y_ref,
                 "leave out the rows below this times y_ref (the paper: 0.68; 0 keeps all)");
  app.add_option("--interface-phi", options.interface_phi, "h_p where phi falls through this value");
  app.add_flag("--keep-above-interface", options.keep_above_interface,
               "keep the rows above h_p in the Profile (the clear fluid, where mu and J grow without bound)");
  app.add_option("--reduced-run", reduced,
                 "also write the window's snapshots with the fluid reduced to its plane averages here (a run "
                 "directory dns-profiles reads to the same Profile)");
  return rheobed::base::run_program("dns-profiles", app, argc, argv, [&] {
    using rheobed::base::UsageError;
    if (dir.empty()) throw UsageError("DIR", "is required (see --help)");
    if (out.empty()) throw UsageError("--out", "is required (see --help)");
    if (app.count("--from") == 0 || app.count("--to") == 0)
      throw UsageError("--from/--to", "are required: the averaging window [s]");
    if (!(std::isfinite(t0) && std::isfinite(t1) && t1 >= t0))
      throw UsageError("--from/--to", "expected finite times with T0 <= T1");
    if (blocks < 1) throw UsageError("--blocks", "expected an integer >= 1");
    if (!(options.exclude_below_y_ref >= 0))
      throw UsageError("--exclude-below-y-ref", "expected a number >= 0");
    if (!(options.y_ref_m >= 0))
      throw UsageError("--y-ref-m", "expected a length >= 0 (0: the scene's, else L_y/3)");
    if (!(options.static_strain >= 0 && std::isfinite(options.static_strain)))
      throw UsageError("--static-strain", "expected a strain >= 0 (0: no static_bed column)");
    if (rate != "fluid" && rate != "particles")
      throw UsageError("--rate", "expected fluid or particles, got '" + rate + "'");
    options.rate = rate == "fluid" ? da::AnalysisOptions::Rate::fluid : da::AnalysisOptions::Rate::particles;
    if (!(options.interface_phi > 0 && options.interface_phi < 1))
      throw UsageError("--interface-phi", "expected a number in (0, 1)");

    const std::vector<da::SnapshotEntry> all = da::list_snapshots(dir);
    std::vector<da::SnapshotEntry> window;
    // Snapshot times are sums of steps: 1.55 may be stored as 1.5499999999999998. A window edge takes the
    // snapshots within 1e-9 s (and 1e-12 relative) of it.
    const double slack = 1e-9 + 1e-12 * std::max(std::abs(t0), std::abs(t1));
    for (const auto& e : all)
      if (e.time_s >= t0 - slack && e.time_s <= t1 + slack) window.push_back(e);
    if (window.empty()) {
      std::ostringstream span;
      if (all.empty())
        span << "the run has no snapshots";
      else
        span << "its snapshots span " << all.front().time_s << " to " << all.back().time_s << " s";
      throw rheobed::base::InputError(dir.string(), "--from/--to",
                                      "expected snapshots with T0 <= time_s <= T1 (" + span.str() + ")");
    }
    if (static_cast<std::size_t>(blocks) > window.size())
      throw UsageError("--blocks", "expected at most " + std::to_string(window.size()) +
                                       " blocks (the window's snapshots)");
    // y_ref as the run's scene has it (a [paper_run] scene may set it apart from L_y/3: the deeper bed).
    if (options.y_ref_m == 0) options.y_ref_m = da::scene_reference_height(dir / "scene.toml");
    std::vector<fs::path> inputs = {dir / "scene.toml"};
    for (const auto& e : window) inputs.push_back(e.path);
    std::vector<rheobed::base::OutputPath> outputs = {{"--out", out},
                                                      {"--csv", csv},
                                                      {"--summary", summary},
                                                      {"--plots", plots, true},
                                                      {"--reduced-run", reduced, true}};
    if (blocks > 1)
      for (int k = 1; k <= blocks; ++k) {
        outputs.push_back({"--blocks", block_path(out, k)});
        if (!csv.empty()) outputs.push_back({"--blocks", block_path(csv, k)});
      }
    rheobed::base::check_outputs(outputs, inputs);

    // One pass over the window: every snapshot goes to the whole-window average and to its block's.
    rheobed::base::StderrReporter reporter("dns-profiles");
    const auto start = std::chrono::steady_clock::now();
    auto last_report = start;
    std::optional<da::WindowAverage> whole;
    std::vector<std::optional<da::WindowAverage>> parts(static_cast<std::size_t>(blocks));
    const std::size_t n = window.size();
    // Time weights by the trapezoidal rule, over the whole window and over each block's own snapshots.
    std::vector<double> times(n);
    for (std::size_t i = 0; i < n; ++i) times[i] = window[i].time_s;
    const std::vector<double> weight = da::trapezoid_weights(times);
    auto block_of = [&](std::size_t i) { return i * static_cast<std::size_t>(blocks) / n; };
    std::vector<double> block_weight(n, 1.0);
    for (std::size_t lo = 0, hi = 0; blocks > 1 && lo < n; lo = hi) {
      for (hi = lo; hi < n && block_of(hi) == block_of(lo);) ++hi;
      const std::vector<double> w =
          da::trapezoid_weights(std::vector<double>(times.begin() + lo, times.begin() + hi));
      std::copy(w.begin(), w.end(), block_weight.begin() + lo);
    }
    for (std::size_t i = 0; i < n; ++i) {
      const da::Snapshot s = da::read_snapshot(window[i].path);
      if (!reduced.empty()) {
        if (i == 0) {
          rheobed::base::create_output_directory(reduced / "snapshots");
          rheobed::base::write_text_atomically(
              reduced / "scene.toml",
              rheobed::base::read_text_file(dir / "scene.toml", "a run's scene.toml"));
        }
        da::write_reduced_snapshot(reduced / "snapshots" / window[i].path.filename(), s);
      }
      if (!whole) whole.emplace(s, options);
      whole->add(s, weight[i]);
      if (blocks > 1) {
        auto& part = parts[block_of(i)];
        if (!part) part.emplace(s, options);
        part->add(s, block_weight[i]);
      }
      const auto now = std::chrono::steady_clock::now();
      if (now - last_report > std::chrono::seconds(2) && i + 1 < n) {
        const double spent = std::chrono::duration<double>(now - start).count();
        std::ostringstream line;
        line.precision(3);
        line << "snapshot " << i + 1 << "/" << n << " (t = " << s.header.time_s << " s), ETA "
             << spent / static_cast<double>(i + 1) * static_cast<double>(n - i - 1) << " s";
        reporter.progress(line.str());
        last_report = now;
      }
    }
    std::ostringstream config;
    config << "from=" << t0 << " to=" << t1 << " kernel_width_d_p=" << options.kernel_width_d_p
           << " dy_d_p=" << options.dy_d_p << " blocks=" << blocks << " y_ref_m=" << options.y_ref_m
           << " exclude_below_y_ref=" << options.exclude_below_y_ref
           << " interface_phi=" << options.interface_phi << " static_strain=" << options.static_strain
           << " rate=" << rate;
    const rr::Provenance provenance = rheobed::base::make_provenance("dns-profiles", config.str(), inputs);
    rr::Profile profile = whole->profile();
    profile.provenance = provenance;
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    profile.scalars["seconds"] = seconds;
    for (const fs::path& f : {out, csv, summary})
      if (!f.empty() && f.has_parent_path()) rheobed::base::create_output_directory(f.parent_path());
    write_outputs(profile, out, csv, summary);
    if (blocks > 1)
      for (int k = 1; k <= blocks; ++k) {
        rr::Profile b = parts[static_cast<std::size_t>(k - 1)]->profile();
        // A block is a replicate of the window: its static base is the window's (static_base_top).
        // (Whenever a block has a window the whole window has one, so a block never flags by its own.)
        if (profile.scalars.contains("h_s_m"))
          da::flag_static_base(b, profile.scalars.at("h_s_m"), options.static_strain);
        b.provenance = provenance;
        b.scalars["block"] = k;
        b.scalars["blocks"] = blocks;
        write_outputs(b, block_path(out, k), csv.empty() ? fs::path() : block_path(csv, k), fs::path());
      }
    if (!plots.empty()) {
      rheobed::base::create_output_directory(plots);
      rr::Profile full = whole->full_profile();
      full.provenance = provenance;
      rr::write_profile_csv(full, plots / "depth_profiles.csv");
      const std::string script = std::string(RHEOBED_SCRIPT_DIR) + "/plot_dns_profiles.py";
      const std::string cmd = "/usr/bin/python3 '" + script + "' '" + plots.string() + "' > /dev/null";
      if (std::system(cmd.c_str()) != 0)
        throw std::runtime_error("plotting failed: " + cmd + " (needs Debian's python3-matplotlib)");
    }
    const auto& sc = profile.scalars;
    std::cout << "dns-profiles: " << n << " snapshots, t = " << sc.at("t0") << " to " << sc.at("t1")
              << " s, h_p = " << sc.at("h_p_m") << " m, sigma_ref = " << sc.at("sigma_ref_pa")
              << " Pa, x-balance residual max = " << sc.at("tau_residual_max_pa") << " Pa ("
              << sc.at("tau_residual_max_over_sigma_ref") << " sigma_ref), " << profile.size() << " rows, "
              << seconds << " s -> " << out.string() << "\n";
    return 0;
  });
}
