// fit-rheology: fits mu_c and phi_c (sqrt(J) asymptotic regression with bootstrap intervals), the full
// Boyer 2011 and Morris & Boulay 1999 correlations, and compares the data with them (DESIGN.md §3-§4).
//
//   fit-rheology PROFILE... --out fit.json [--j-max 1e-2] [--plots DIR] [options]
// PROFILE: a Profile .h5 or .csv; a CSV with the columns J, mu, phi is enough (without y_m its rows are
// independent samples). Exit 0 on success, 2 on bad input or usage (one line on stderr), 1 on an internal
// failure. The fit.json schema is documented in the README ("fit.json").
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "rheobed/base/atomic_file.hpp"
#include "rheobed/base/constants.hpp"
#include "rheobed/base/error.hpp"
#include "rheobed/base/paths.hpp"
#include "rheobed/base/program.hpp"
#include "rheobed/base/provenance.hpp"
#include "rheobed/base/range.hpp"
#include "rheobed/fits/bootstrap.hpp"
#include "rheobed/fits/correlation_fit.hpp"
#include "rheobed/fits/diagnostics.hpp"
#include "rheobed/fits/fit_data.hpp"
#include "rheobed/fits/sqrt_j.hpp"
#include "rheobed/rheology/correlations.hpp"
#include "rheobed/rheology/malloc_tuning.hpp"
#include "rheobed/rheology/profile_io.hpp"

namespace fs = std::filesystem;
namespace rf = rheobed::fits;
namespace rr = rheobed::rheology;
using json = nlohmann::ordered_json;
using rheobed::base::kNaN;

namespace {

using rheobed::base::UsageError;
namespace config = rheobed::base::config;

// JSON number, or null when not finite (JSON has no NaN).
json num(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

json estimate(double value, double stderr_, const rf::Interval& ci, bool stderr_defined,
              const std::string& note) {
  json j;
  j["value"] = num(value);
  j["stderr"] = stderr_defined ? num(stderr_) : json(nullptr);
  j["ci95"] = ci.defined ? json::array({num(ci.lo), num(ci.hi)}) : json(nullptr);
  j["stderr_defined"] = stderr_defined;
  j["ci_defined"] = ci.defined;
  if (!note.empty()) j["note"] = note;
  return j;
}

json drops(const rf::DropCounts& d) {
  return {{"non_finite", d.non_finite},
          {"negative", d.negative},
          {"out_of_range", d.out_of_range},
          {"bad_pressure", d.bad_pressure},
          {"duplicate", d.duplicate},
          {"static_bed", d.static_bed},
          {"total", d.total()}};
}

json correlation_fit_json(const rf::CorrelationFit& f) {
  json j;
  j["n_points"] = f.n;
  j["converged"] = f.converged;
  json params = json::object();
  for (const auto& p : f.parameters)
    params[p.name] = {{"value", num(p.value)},
                      {"stderr", f.stderr_defined && !p.fixed ? num(p.stderr_) : json(nullptr)},
                      {"fixed", p.fixed},
                      {"at_bound", p.at_bound}};
  j["parameters"] = params;
  j["correlation"] = {{"names", f.free_names}, {"matrix", f.correlation}};
  j["rms_log_mu"] = num(f.rms_log_mu);
  j["rms_log_phi"] = num(f.rms_log_phi);
  j["residual_scales"] = {{"s_mu", f.s_mu}, {"s_phi", f.s_phi}};
  if (!f.note.empty()) j["note"] = f.note;
  return j;
}

json comparison_json(const rf::FitData& data, const std::function<double(double)>& mu,
                     const std::function<double(double)>& phi) {
  json j;
  const rf::LogRms pooled = rf::log_rms(data, mu, phi);
  j["pooled"] = {
      {"rms_log_mu", num(pooled.rms_log_mu)}, {"rms_log_phi", num(pooled.rms_log_phi)}, {"n", pooled.n}};
  json per_run = json::array();
  for (int r = 0; r < static_cast<int>(data.runs.size()); ++r) {
    const rf::LogRms x = rf::log_rms(data, mu, phi, r);
    per_run.push_back({{"run", data.runs[r].name},
                       {"rms_log_mu", num(x.rms_log_mu)},
                       {"rms_log_phi", num(x.rms_log_phi)},
                       {"n", x.n}});
  }
  j["per_run"] = per_run;
  return j;
}

void write_text(const fs::path& path, const std::string& text) {
  rheobed::base::write_text_atomically(path, text);
}

// The data behind the figures, written beside them.
void write_plot_data(const fs::path& dir, const rf::FitData& data, const rf::SqrtJFit& sj,
                     const rf::CorrelationFit& boyer_fit, const rf::CorrelationFit& morris_fit,
                     rr::MorrisNormalisation norm, const json& summary) {
  rheobed::base::create_output_directory(dir);
  auto f = [](double v) { return rr::format_double(v); };
  std::vector<char> used(data.size(), 0);
  for (std::size_t i : sj.rows) used[i] = 1;
  std::ostringstream pts;
  pts << "run,y_m,J,mu,phi,eta_s,eta_n,tau_hydro_fraction,used_in_sqrt_j\n";
  for (std::size_t i = 0; i < data.size(); ++i)
    pts << data.run[i] << ',' << f(data.y[i]) << ',' << f(data.J[i]) << ',' << f(data.mu[i]) << ','
        << f(data.phi[i]) << ',' << f(data.eta_s[i]) << ',' << f(data.J[i] > 0 ? 1.0 / data.J[i] : kNaN)
        << ',' << f(data.tau_hydro_fraction[i]) << ',' << int(used[i]) << '\n';
  write_text(dir / "points.csv", pts.str());

  const rr::Boyer2011 boyer_paper;
  rr::MorrisBoulay1999 morris_paper;
  morris_paper.normalisation = norm;
  const rr::Boyer2011 boyer_fitted = rf::boyer_from(boyer_fit);
  const rr::MorrisBoulay1999 morris_fitted = rf::morris_from(morris_fit, norm);
  std::ostringstream cj;
  cj << "J,boyer_mu,boyer_phi,morris_mu,morris_phi,boyer_fit_mu,boyer_fit_phi,morris_fit_mu,morris_fit_phi,"
        "sqrt_j_mu,sqrt_j_phi\n";
  for (int i = 0; i <= 300; ++i) {
    const double J = std::pow(10.0, -7.0 + 9.0 * i / 300.0);
    const double s = std::sqrt(J);
    cj << f(J) << ',' << f(boyer_paper.mu(J)) << ',' << f(boyer_paper.phi(J)) << ',' << f(morris_paper.mu(J))
       << ',' << f(morris_paper.phi(J)) << ',' << f(boyer_fitted.mu(J)) << ',' << f(boyer_fitted.phi(J))
       << ',' << f(morris_fitted.mu(J)) << ',' << f(morris_fitted.phi(J)) << ','
       << f(J <= sj.j_max ? sj.mu.intercept + sj.mu.slope * s : kNaN) << ','
       << f(J <= sj.j_max ? sj.phi.intercept + sj.phi.slope * s : kNaN) << '\n';
  }
  write_text(dir / "curves_vs_J.csv", cj.str());
  std::ostringstream cp;
  cp << "phi_over_phi_c,boyer_eta_s,boyer_eta_n,morris_eta_s,morris_eta_n,einstein_eta_s_at_boyer_phi\n";
  for (int i = 1; i < 300; ++i) {
    const double r = i / 300.0;
    cp << f(r) << ',' << f(boyer_paper.eta_s(r * boyer_paper.phi_c)) << ','
       << f(boyer_paper.eta_n(r * boyer_paper.phi_c)) << ',' << f(morris_paper.eta_s(r * morris_paper.phi_m))
       << ',' << f(morris_paper.eta_n(r * morris_paper.phi_m)) << ','
       << f(rr::einstein_eta_s(r * boyer_paper.phi_c)) << '\n';
  }
  write_text(dir / "curves_vs_phi.csv", cp.str());
  write_text(dir / "fit.json", summary.dump(2) + "\n");
}

}  // namespace

int main(int argc, char** argv) {
  rheobed::rheology::tune_malloc_for_repeated_solves();
  rf::quiet_solver_logging();
  CLI::App app{
      "Fit mu_c and phi_c (sqrt(J) regression with bootstrap intervals) and the Boyer 2011 and "
      "Morris & Boulay 1999 correlations to rheology profiles"};
  std::vector<fs::path> inputs;
  fs::path out, plots;
  double j_max = 1e-2;
  int replicates = 1000;
  std::uint64_t seed = 20261214;
  std::string scheme = "auto", loss = "none", normalisation = "gradient";
  double loss_scale = 0, block_length = 0, jamming_ratio = 0.8;
  std::vector<double> sensitivity = {1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 3e-2};
  std::vector<std::string> fix_boyer, per_run;
  int threads = 0;
  bool keep_static = false, errors_in_variables = false;
  app.add_option("profiles", inputs, "Profile files (.h5 or .csv; a CSV needs at least J, mu, phi)")
      ->required();
  app.add_option("--out", out, "the fit summary (JSON)")->required();
  app.add_option("--j-max", j_max, "sqrt(J) regression on points with 0 < J < J_max")->capture_default_str();
  app.add_option("--plots", plots, "write the figures (PNG, PDF) and the data behind them here");
  app.add_option("--bootstrap", replicates, "bootstrap replicates")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000000));
  app.add_option("--seed", seed, "bootstrap seed")->capture_default_str()->check(CLI::NonNegativeNumber);
  app.add_option("--scheme", scheme,
                 "bootstrap scheme: auto (block with y_m, else iid), block, iid, "
                 "replicates (inputs are time-block replicates of one run)")
      ->capture_default_str();
  app.add_option("--block-length", block_length,
                 "bootstrap block length [m] (default 3 d_p from the d_p_m scalar)");
  app.add_option("--loss", loss, "robust loss: none, huber, cauchy, soft_l1")->capture_default_str();
  app.add_option("--loss-scale", loss_scale,
                 "robust loss scale (sqrt(J) fit: in units of mu/phi; "
                 "correlation fits: in units of the residual scale)");
  app.add_option("--morris-normalisation", normalisation,
                 "gradient (lambda_2 eta_n, mu_c = 0.167) or plain (eta_n as printed, mu_c = 0.133)")
      ->capture_default_str();
  app.add_option("--fix-boyer", fix_boyer, "hold a Boyer parameter fixed: NAME=VALUE (mu1, mu2, i0, phi_c)");
  app.add_option("--per-run", per_run, "Boyer parameters fitted per run (phi_c stays shared unless named)");
  app.add_option("--sensitivity", sensitivity, "J_max values of the sensitivity table")->delimiter(',');
  app.add_option("--jamming-ratio", jamming_ratio, "eta_n exponent fit on phi/phi_c >= this")
      ->capture_default_str();
  app.add_option("--threads", threads, "bootstrap threads (0: all cores)");
  app.add_flag("--keep-static", keep_static,
               "keep rows flagged static_bed = 1 (the image method's bed at rest; left out by default)");
  app.add_flag("--errors-in-variables", errors_in_variables,
               "fits with errors in J as well (York's sqrt(J) lines, latent J in the Boyer and Morris fits; "
               "needs J_std, mu_std, phi_std columns)");
  return rheobed::base::run_program("fit-rheology", app, argc, argv, [&] {
    // Option bounds (config::Range: finite, so inf and nan are refused too).
    config::Range::greater_than(0).check(j_max, "", "--j-max");
    config::Range::at_least(0).check(block_length, "", "--block-length");
    config::Range::open(0, 1).check(jamming_ratio, "", "--jamming-ratio");
    config::Range::at_least(0).check(loss_scale, "", "--loss-scale");
    for (double v : sensitivity) config::Range::greater_than(0).check(v, "", "--sensitivity");
    if (threads < 0) throw UsageError("--threads", "expected an integer >= 0");
    std::vector<rheobed::base::OutputPath> outputs = {{"--out", out}, {"--plots", plots, true}};
    rheobed::base::check_outputs(outputs, inputs);
    rf::SqrtJOptions sopt{.j_max = j_max, .loss = {}};
    rf::BootstrapOptions bopt{
        .replicates = replicates, .seed = seed, .block_length_m = block_length, .threads = threads};
    rf::CorrelationFitOptions copt;
    rr::MorrisNormalisation norm;
    try {
      sopt.loss = {rf::parse_loss(loss), loss_scale};
      if (sopt.loss.kind != rf::LossKind::kNone && !(loss_scale > 0))
        throw std::invalid_argument("--loss-scale: expected a number > 0 with --loss " + loss);
      if (errors_in_variables && sopt.loss.kind != rf::LossKind::kNone)
        throw std::invalid_argument(
            "--errors-in-variables: expected --loss none (York's line has no robust form)");
      sopt.errors_in_variables = errors_in_variables;
      bopt.scheme = rf::parse_scheme(scheme);
      if (normalisation == "gradient")
        norm = rr::MorrisNormalisation::kGradientDirection;
      else if (normalisation == "plain")
        norm = rr::MorrisNormalisation::kPlain;
      else
        throw std::invalid_argument("--morris-normalisation '" + normalisation +
                                    "': expected gradient or plain");
      for (const std::string& f : fix_boyer) {
        const auto eq = f.find('=');
        double v;
        if (eq == std::string::npos || !rr::parse_double(f.substr(eq + 1), v))
          throw std::invalid_argument("--fix-boyer '" + f + "': expected NAME=VALUE");
        copt.fixed[f.substr(0, eq)] = v;
      }
      copt.per_run = {per_run.begin(), per_run.end()};
      copt.loss = sopt.loss;
      copt.errors_in_variables = errors_in_variables;
    } catch (const std::invalid_argument& e) {
      throw UsageError("", e.what());
    }

    // Read and clean.
    std::vector<rr::Profile> profiles;
    std::vector<std::string> names;
    for (const fs::path& p : inputs) {
      profiles.push_back(
          rr::read_profile(p, {.required = {"J", "mu", "phi"}, .require_increasing_y = false}));
      names.push_back(p.filename().string());
    }
    rf::CollectOptions collect_options;
    collect_options.keep_static = keep_static;
    const rf::FitData data = rf::collect(profiles, names, collect_options);

    // sqrt(J) regression and its uncertainty.
    rf::SqrtJFit sj;
    try {
      sj = rf::fit_sqrt_j(data, sopt);
    } catch (const rheobed::base::InputError& e) {  // a property of the data: name the files
      std::string files;
      for (const auto& n : names) files += (files.empty() ? "" : ", ") + n;
      throw rheobed::base::InputError(files, e.field(), e.expected());
    }
    const rf::BootstrapResult bs = rf::bootstrap_sqrt_j(data, sj, sopt, bopt);
    const auto table = rf::sqrt_j_sensitivity(data, sensitivity, sopt.loss, sopt.errors_in_variables);

    // Correlation fits and comparisons.
    rf::CorrelationFitOptions mopt{
        .fixed = {}, .per_run = {}, .loss = copt.loss, .errors_in_variables = errors_in_variables};
    rr::MorrisBoulay1999 morris_start;
    morris_start.normalisation = norm;
    rf::CorrelationFit boyer_fit, morris_fit;
    try {
      boyer_fit = rf::fit_boyer(data, copt);
      morris_fit = rf::fit_morris(data, mopt, morris_start);
    } catch (const rheobed::base::InputError& e) {  // a row without its errors: name the files
      std::string files;
      for (const auto& n : names) files += (files.empty() ? "" : ", ") + n;
      throw rheobed::base::InputError(files, e.field(), e.expected());
    } catch (const std::invalid_argument& e) {
      throw UsageError("", e.what());
    }
    const rr::Boyer2011 boyer_paper;
    rr::MorrisBoulay1999 morris_paper;
    morris_paper.normalisation = norm;
    const rr::Boyer2011 boyer_fitted = rf::boyer_from(boyer_fit);
    const rr::MorrisBoulay1999 morris_fitted = rf::morris_from(morris_fit, norm);
    // ln eta_n against ln(1 - phi/phi_c) is very sensitive to phi_c near jamming: use the full Boyer fit's
    // phi_c (free of the sqrt(J) truncation bias) when it converged, else the sqrt(J) intercept.
    const bool use_boyer_phi_c = boyer_fit.converged && std::isfinite(boyer_fitted.phi_c);
    const double phi_c_for_jamming = use_boyer_phi_c ? boyer_fitted.phi_c : sj.phi.intercept;
    const rf::JammingExponent jam = rf::jamming_exponent(data, phi_c_for_jamming, jamming_ratio);
    const rf::HydroContactSplit split = rf::hydro_contact_split(data);

    json j;
    j["schema_version"] = 1;
    j["mu_c"] =
        estimate(sj.mu.intercept, sj.mu.intercept_stderr, bs.mu_c, sj.mu.stderr_defined, sj.mu.stderr_note);
    j["phi_c"] = estimate(sj.phi.intercept, sj.phi.intercept_stderr, bs.phi_c, sj.phi.stderr_defined,
                          sj.phi.stderr_note);
    j["slopes"] = {
        {"mu_a", estimate(sj.mu.slope, sj.mu.slope_stderr, bs.mu_slope, sj.mu.stderr_defined, "")},
        {"phi_b", estimate(sj.phi.slope, sj.phi.slope_stderr, bs.phi_slope, sj.phi.stderr_defined, "")}};
    j["n_points"] = sj.rows.size();
    j["j_max"] = j_max;
    j["j_range"] = {num(sj.j_lo), num(sj.j_hi)};
    j["loss"] = {{"kind", rf::to_string(sopt.loss.kind)}, {"scale", sopt.loss.scale}};
    j["errors_in_variables"] = sopt.errors_in_variables;  // the sqrt(J), Boyer and Morris fits
    j["uncertainty"] = {
        {"method", bs.interval_method == "t" ? "t interval of the regression (" + to_string(bs.scheme) +
                                                   " bootstrap: too few blocks)"
                                             : to_string(bs.scheme) + " bootstrap, expanded percentile"},
        {"replicates", bs.replicates},
        {"seed", seed},
        {"block_rows", bs.block_rows},
        {"effective_blocks", bs.effective_blocks},
        {"bootstrap_std", {{"mu_c", num(bs.mu_c_std)}, {"phi_c", num(bs.phi_c_std)}}},
        {"note", bs.note}};
    if (bs.scheme == rf::BootstrapScheme::kReplicates) {
      auto nums = [](const std::vector<double>& v) {
        json a = json::array();
        for (double x : v) a.push_back(num(x));
        return a;
      };
      auto iv = [](const rf::Interval& i) {
        return i.defined ? json::array({num(i.lo), num(i.hi)}) : json(nullptr);
      };
      j["uncertainty"]["per_replicate"] = {{"mu_c", nums(bs.per_run_mu_c)},
                                           {"phi_c", nums(bs.per_run_phi_c)},
                                           {"mu_c_mean_ci95", iv(bs.per_run_mu_c_mean)},
                                           {"phi_c_mean_ci95", iv(bs.per_run_phi_c_mean)},
                                           {"stationarity_warning", bs.stationarity_warning}};
    }
    json inputs_j = json::array();
    for (std::size_t r = 0; r < data.runs.size(); ++r) {
      const auto& info = data.runs[r];
      inputs_j.push_back({{"file", inputs[r].string()},
                          {"rows", info.rows},
                          {"dropped", drops(info.dropped)},
                          {"has_y", info.has_y},
                          {"d_p_m", num(info.d_p)}});
    }
    j["inputs"] = inputs_j;
    j["dropped"] = drops(data.dropped());
    json sens = json::array();
    for (const auto& row : table)
      sens.push_back({{"j_max", row.j_max},
                      {"n", row.n},
                      {"mu_c", num(row.mu_c)},
                      {"mu_c_stderr", num(row.mu_c_stderr)},
                      {"phi_c", num(row.phi_c)},
                      {"phi_c_stderr", num(row.phi_c_stderr)}});
    j["sensitivity"] = sens;
    j["bias_note"] =
        "the sqrt(J) asymptote is biased low in mu_c on Boyer-shaped data (the contact term ~ (mu2-mu1) "
        "J/I0): "
        "noise-free Boyer data give 0.300 on J in [1e-5, 1e-2] for a true 0.32; compare with boyer_fit";
    j["boyer_fit"] = correlation_fit_json(boyer_fit);
    j["morris_fit"] = correlation_fit_json(morris_fit);
    j["morris_fit"]["normalisation"] = std::string(rr::to_string(norm));
    j["comparisons"] = {{"boyer_paper", comparison_json(
                                            data, [&](double x) { return boyer_paper.mu(x); },
                                            [&](double x) { return boyer_paper.phi(x); })},
                        {"morris_paper", comparison_json(
                                             data, [&](double x) { return morris_paper.mu(x); },
                                             [&](double x) { return morris_paper.phi(x); })},
                        {"boyer_fitted", comparison_json(
                                             data, [&](double x) { return boyer_fitted.mu(x); },
                                             [&](double x) { return boyer_fitted.phi(x); })},
                        {"morris_fitted", comparison_json(
                                              data, [&](double x) { return morris_fitted.mu(x); },
                                              [&](double x) { return morris_fitted.phi(x); })}};
    j["jamming_exponent"] = {
        {"beta", estimate(jam.fit.slope, jam.fit.slope_stderr, {}, jam.fit.stderr_defined, jam.note)},
        {"phi_c", phi_c_for_jamming},
        {"phi_c_from", use_boyer_phi_c ? "boyer_fit" : "sqrt_j"},
        {"phi_over_phi_c_min", jamming_ratio},
        {"n_points", jam.n},
        {"at_or_above_phi_c", jam.at_or_above_phi_c}};
    if (split.available) {
      j["hydro_contact"] = {{"crossover_phi", num(split.crossover_phi)},
                            {"einstein_rms_relative_deviation", num(split.einstein_rms_relative_deviation)},
                            {"n_below", split.n_below},
                            {"note", split.note}};
    } else {
      j["hydro_contact"] = nullptr;
    }
    std::ostringstream config;
    config << "j_max=" << j_max << " bootstrap=" << replicates << " seed=" << seed << " scheme=" << scheme
           << " block_length=" << block_length << " loss=" << loss << " loss_scale=" << loss_scale
           << " morris_normalisation=" << normalisation << " jamming_ratio=" << jamming_ratio;
    const rr::Provenance prov = rheobed::base::make_provenance("fit-rheology", config.str(), inputs);
    j["provenance"] = {{"program", prov.program},
                       {"version", prov.version},
                       {"configuration", prov.configuration},
                       {"input_hashes", prov.input_hashes},
                       {"created_utc", prov.created_utc}};

    if (!plots.empty()) {
      write_plot_data(plots, data, sj, boyer_fit, morris_fit, norm, j);
      const std::string script = std::string(RHEOBED_SCRIPT_DIR) + "/plot_fits.py";
      const std::string cmd = "/usr/bin/python3 '" + script + "' '" + plots.string() + "' > /dev/null";
      if (std::system(cmd.c_str()) != 0)
        throw std::runtime_error("plotting failed: " + cmd + " (needs Debian's python3-matplotlib)");
    }
    if (out.has_parent_path()) rheobed::base::create_output_directory(out.parent_path());
    write_text(out, j.dump(2) + "\n");
    if (bs.stationarity_warning)
      std::cerr << "fit-rheology: warning: the " << bs.per_run_mu_c.size()
                << " replicates fitted one by one spread more than the interval allows (per-run mean mu_c ["
                << bs.per_run_mu_c_mean.lo << ", " << bs.per_run_mu_c_mean.hi << "], phi_c ["
                << bs.per_run_phi_c_mean.lo << ", " << bs.per_run_phi_c_mean.hi
                << "]): not one steady state? see uncertainty.per_replicate in " << out.string() << '\n';
    std::cout << "fit-rheology: mu_c = " << sj.mu.intercept << " [" << bs.mu_c.lo << ", " << bs.mu_c.hi
              << "], phi_c = " << sj.phi.intercept << " [" << bs.phi_c.lo << ", " << bs.phi_c.hi << "] from "
              << sj.rows.size() << " points with J < " << j_max
              << "; Boyer fit mu1 = " << boyer_fit.parameter("mu1").value
              << ", phi_c = " << boyer_fit.parameter("phi_c").value << " -> " << out.string() << '\n';
    return 0;
  });
}
