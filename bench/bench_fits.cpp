// bench-fits: speed of the fits (issue "fit-rheology": the sqrt(J) regression on 1e4 points with 1000
// block-bootstrap replicates in under 2 s on 2 cores; the full Boyer fit of 1e4 points timed).
//
//   bench-fits [--points N] [--replicates B] [--repeat R] [--threads T]
// Prints the median wall time over R repetitions of each task; the last line is
//   fits_bench points=N replicates=B threads=T sqrt_j_s=.. bootstrap_s=.. boyer_fit_s=.. morris_fit_s=..
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "rheobed/fits/bootstrap.hpp"
#include "rheobed/fits/correlation_fit.hpp"
#include "rheobed/fits/synthetic.hpp"
#include "rheobed/rheology/correlations.hpp"
#include "rheobed/rheology/malloc_tuning.hpp"

using namespace rheobed;
using Clock = std::chrono::steady_clock;

template <typename F>
double median_seconds(int repeat, F&& f) {
  std::vector<double> t;
  for (int r = 0; r < repeat; ++r) {
    const auto a = Clock::now();
    f();
    t.push_back(std::chrono::duration<double>(Clock::now() - a).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

int main(int argc, char** argv) {
  rheobed::rheology::tune_malloc_for_repeated_solves();
  CLI::App app{"Benchmark the fits"};
  int n = 10000, B = 1000, repeat = 5, threads = 0;
  app.add_option("--points", n);
  app.add_option("--replicates", B);
  app.add_option("--repeat", repeat);
  app.add_option("--threads", threads);
  CLI11_PARSE(app, argc, argv);
  // A manufactured profile with n rows, all below J_max (J from 1e-2 down), with correlated noise; d_p so
  // that the blocks are 3 d_p = 30 rows long.
  fits::ManufacturedSetup s;
  s.rows = n;
  s.height = 1e-4 * n;
  s.j_top = 9.9e-3;
  s.j_decay_length = s.height / 8;
  s.particle_diameter = 1e-3;
  const rheology::Boyer2011 boyer;
  const auto p = fits::add_noise(
      fits::law_profile(
          s, [&](double J) { return boyer.mu(J); }, [&](double J) { return boyer.phi(J); }),
      {.tau = 0.03, .gamma_dot = 0.05, .p_p = 0.03, .phi = 0.004, .correlation_length = 3e-4, .seed = 1},
      0.39);
  const fits::FitData data = fits::collect({p});
  const fits::SqrtJOptions opt{.j_max = 1e-2};
  fits::SqrtJFit fit;
  const double t_fit = median_seconds(repeat, [&] { fit = fits::fit_sqrt_j(data, opt); });
  fits::BootstrapResult bs;
  const double t_boot = median_seconds(repeat, [&] {
    bs = fits::bootstrap_sqrt_j(data, fit, opt, {.replicates = B, .seed = 7, .threads = threads});
  });
  fits::CorrelationFit bf, mf;
  const double t_boyer = median_seconds(repeat, [&] { bf = fits::fit_boyer(data, {}); });
  const double t_morris = median_seconds(repeat, [&] { mf = fits::fit_morris(data, {}); });
  std::printf("sqrt(J) fit of %zu points: %.4f s (mu_c = %.4f +- %.4f)\n", fit.rows.size(), t_fit,
              fit.mu.intercept, fit.mu.intercept_stderr);
  std::printf("bootstrap, %d replicates, blocks of %d rows: %.3f s (mu_c 95%% [%.4f, %.4f])\n", bs.replicates,
              bs.block_rows.empty() ? 0 : bs.block_rows[0], t_boot, bs.mu_c.lo, bs.mu_c.hi);
  std::printf("Boyer fit of %zu points: %.3f s (mu1 = %.4f, phi_c = %.4f, converged %d)\n", bf.n, t_boyer,
              bf.parameter("mu1").value, bf.parameter("phi_c").value, int(bf.converged));
  std::printf("Morris fit of %zu points: %.3f s\n", mf.n, t_morris);
  std::printf(
      "fits_bench points=%d replicates=%d threads=%d sqrt_j_s=%.4f bootstrap_s=%.3f boyer_fit_s=%.3f "
      "morris_fit_s=%.3f\n",
      n, B, threads, t_fit, t_boot, t_boyer, t_morris);
  return 0;
}
