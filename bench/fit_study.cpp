// fit-study: error of mu_c and phi_c against the number of points, the noise level and the bootstrap
// sample count, with run times (DESIGN.md §7). Data: mu = 0.3 + 2 sqrt(J), phi = 0.585 - 0.5 sqrt(J) at
// log-uniform J in [1e-5, 1e-2] with independent Gaussian noise (sigma_mu, sigma_phi = 0.4 sigma_mu),
// R replicates per row. Prints markdown tables (docs/fits_study.md holds a run).
//
//   fit-study [--replicates R] [--threads T]
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "rheobed/fits/bootstrap.hpp"
#include "rheobed/rheology/malloc_tuning.hpp"

using namespace rheobed;
using Clock = std::chrono::steady_clock;

namespace {
constexpr double kMuC = 0.3, kA = 2.0, kPhiC = 0.585, kB = -0.5;

fits::FitData make(int n, double s_mu, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0, 1);
  std::vector<double> J(n), mu(n), phi(n);
  for (int i = 0; i < n; ++i) {
    J[i] = 1e-5 * std::pow(1e3, (i + 0.5) / n);
    mu[i] = kMuC + kA * std::sqrt(J[i]) + s_mu * n01(rng);
    phi[i] = kPhiC + kB * std::sqrt(J[i]) + 0.4 * s_mu * n01(rng);
  }
  rheology::Profile p;
  p.set_column("J", J);
  p.set_column("mu", mu);
  p.set_column("phi", phi);
  return fits::collect({p});
}

struct Row {
  double rms_mu, rms_phi, width_mu, cover_mu, seconds;
};

Row study(int n, double s_mu, int B, int R, int threads) {
  double e_mu = 0, e_phi = 0, w = 0, cover = 0, t = 0;
  for (int r = 0; r < R; ++r) {
    const fits::FitData d = make(n, s_mu, 100u + r);
    const auto a = Clock::now();
    const fits::SqrtJFit f = fits::fit_sqrt_j(d, {});
    const fits::BootstrapResult bs =
        fits::bootstrap_sqrt_j(d, f, {}, {.replicates = B, .seed = 7u + r, .threads = threads});
    t += std::chrono::duration<double>(Clock::now() - a).count();
    e_mu += std::pow(f.mu.intercept - kMuC, 2);
    e_phi += std::pow(f.phi.intercept - kPhiC, 2);
    w += bs.mu_c.hi - bs.mu_c.lo;
    cover += bs.mu_c.lo <= kMuC && kMuC <= bs.mu_c.hi;
  }
  return {std::sqrt(e_mu / R), std::sqrt(e_phi / R), w / R, cover / R, t / R};
}
}  // namespace

int main(int argc, char** argv) {
  rheology::tune_malloc_for_repeated_solves();
  CLI::App app{"Error of the sqrt(J) fit against points, noise and bootstrap samples, with run times"};
  int R = 100, threads = 0;
  app.add_option("--replicates", R, "data replicates per row");
  app.add_option("--threads", threads, "bootstrap threads (0: all cores)");
  CLI11_PARSE(app, argc, argv);

  std::printf(
      "## Error against the number of points (sigma_mu = 0.01, 1000 bootstrap samples, %d replicates)\n\n",
      R);
  std::printf(
      "| points | RMS error mu_c | RMS error phi_c | mean 95%% CI width mu_c | coverage mu_c | s per "
      "fit+bootstrap |\n");
  std::printf("|---|---|---|---|---|---|\n");
  for (int n : {10, 20, 50, 100, 200, 500, 1000, 3000, 10000}) {
    const Row r = study(n, 0.01, 1000, n >= 3000 ? std::max(10, R / 10) : R, threads);
    std::printf("| %d | %.2e | %.2e | %.2e | %.2f | %.4f |\n", n, r.rms_mu, r.rms_phi, r.width_mu, r.cover_mu,
                r.seconds);
  }
  std::printf("\n## Error against the noise level (200 points, 1000 bootstrap samples)\n\n");
  std::printf(
      "| sigma_mu | RMS error mu_c | RMS error phi_c | mean 95%% CI width mu_c | coverage mu_c | s per "
      "fit+bootstrap |\n");
  std::printf("|---|---|---|---|---|---|\n");
  for (double s : {0.001, 0.003, 0.01, 0.03, 0.1}) {
    const Row r = study(200, s, 1000, R, threads);
    std::printf("| %.3f | %.2e | %.2e | %.2e | %.2f | %.4f |\n", s, r.rms_mu, r.rms_phi, r.width_mu,
                r.cover_mu, r.seconds);
  }
  std::printf(
      "\n## Bootstrap sample count (200 points, sigma_mu = 0.01): Monte-Carlo spread of the interval\n\n");
  std::printf(
      "| samples | spread of CI lower bound (over 20 seeds, same data) | coverage mu_c | s per bootstrap "
      "|\n");
  std::printf("|---|---|---|---|\n");
  for (int B : {50, 100, 200, 500, 1000, 2000, 5000}) {
    const fits::FitData d = make(200, 0.01, 1);
    const fits::SqrtJFit f = fits::fit_sqrt_j(d, {});
    std::vector<double> lo;
    double t = 0;
    for (int k = 0; k < 20; ++k) {
      const auto a = Clock::now();
      lo.push_back(
          fits::bootstrap_sqrt_j(d, f, {}, {.replicates = B, .seed = 1000u + k, .threads = threads}).mu_c.lo);
      t += std::chrono::duration<double>(Clock::now() - a).count();
    }
    double m = 0, v = 0;
    for (double x : lo) m += x / 20;
    for (double x : lo) v += (x - m) * (x - m) / 19;
    const Row r = study(200, 0.01, B, R, threads);
    std::printf("| %d | %.2e | %.2f | %.4f |\n", B, std::sqrt(v), r.cover_mu, t / 20);
  }
  return 0;
}
