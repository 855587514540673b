#include "rheobed/fits/correlation_fit.hpp"

#include <ceres/ceres.h>

#include "ceres_loss.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <set>
#include <stdexcept>

#include "rheobed/base/constants.hpp"
#include "rheobed/base/error.hpp"

namespace rheobed::fits {
namespace {

using rheobed::base::kNaN;

// The laws, templated for automatic differentiation. p[k] points to parameter k.
struct BoyerLaw {
  static constexpr int kCount = 4;
  static constexpr std::array<const char*, 4> kNames = {"mu1", "mu2", "i0", "phi_c"};
  static constexpr std::array<double, 4> kLower = {0.0, 0.0, 1e-8, 0.3};
  static constexpr std::array<double, 4> kUpper = {2.0, 10.0, 10.0, 0.74};
  double c = 1.0;  // unused
  // J is a number, or (errors in variables) a latent parameter.
  template <typename T, typename TJ>
  static T mu(const T* const* p, TJ J, double) {
    using std::sqrt;
    return p[0][0] + (p[1][0] - p[0][0]) / (T(1.0) + p[2][0] / J) + T(J) + 2.5 * p[3][0] * sqrt(J);
  }
  template <typename T, typename TJ>
  static T phi(const T* const* p, TJ J, double) {
    using std::sqrt;
    return p[3][0] / (T(1.0) + sqrt(J));
  }
};

struct MorrisLaw {
  static constexpr int kCount = 3;
  static constexpr std::array<const char*, 3> kNames = {"k_s", "k_n", "phi_m"};
  static constexpr std::array<double, 3> kLower = {1e-6, 1e-6, 0.3};
  static constexpr std::array<double, 3> kUpper = {10.0, 100.0, 0.9};
  // c = lambda_2 or 1 (the normalisation factor), passed as the last argument.
  template <typename T, typename TJ>
  static T mu(const T* const* p, TJ J, double c) {
    using std::sqrt;
    const T ckn = c * p[1][0];
    return p[0][0] / ckn + T(J) + 2.5 * p[2][0] * sqrt(T(J) / ckn);
  }
  template <typename T, typename TJ>
  static T phi(const T* const* p, TJ J, double c) {
    using std::sqrt;
    return p[2][0] / (T(1.0) + sqrt(c * p[1][0] * T(J)));
  }
};

// Without a robust loss the rows of a run can share a residual block: kChunk rows per block instead of
// one, which cuts Ceres' per-block memory and time by that factor (measured: 10^6 rows, fit-rheology with
// the default bootstrap, 1.06 GB and 52 s with one block per row). A robust loss acts on a block's squared
// norm, so with one it stays one row per block.
constexpr std::size_t kChunk = 128;

template <class Law>
struct ChunkResidual {
  struct Point {
    double J, log_mu, log_phi;
  };
  std::vector<Point> points;
  double inv_s_mu, inv_s_phi, c;
  template <typename T>
  bool operator()(const T* const* p, T* r) const {
    using std::log;
    for (std::size_t k = 0; k < points.size(); ++k) {
      r[2 * k] = (T(points[k].log_mu) - log(Law::mu(p, points[k].J, c))) * inv_s_mu;
      r[2 * k + 1] = (T(points[k].log_phi) - log(Law::phi(p, points[k].J, c))) * inv_s_phi;
    }
    return true;
  }
};

// Errors in variables: one point, its J a latent parameter ln J_hat (the block after the law's), with the
// stated errors of ln mu, ln phi and ln J (mu_std/mu, phi_std/phi, J_std/J).
template <class Law>
struct EivPointResidual {
  double log_J, log_mu, log_phi, inv_s_mu, inv_s_phi, inv_s_J, c;
  template <typename T>
  bool operator()(const T* const* p, T* r) const {
    using std::exp;
    using std::log;
    const T J = exp(p[Law::kCount][0]);
    r[0] = (T(log_mu) - log(Law::mu(p, J, c))) * inv_s_mu;
    r[1] = (T(log_phi) - log(Law::phi(p, J, c))) * inv_s_phi;
    r[2] = (T(log_J) - p[Law::kCount][0]) * inv_s_J;
    return true;
  }
};

template <class Law>
CorrelationFit fit_law(const FitData& data, const CorrelationFitOptions& options,
                       const std::array<double, Law::kCount>& start, double c, const char* law_name) {
  for (const auto& [name, value] : options.fixed)
    if (std::find_if(Law::kNames.begin(), Law::kNames.end(), [&](const char* n) { return name == n; }) ==
        Law::kNames.end())
      throw std::invalid_argument(std::string(law_name) + ": unknown parameter '" + name + "' to fix");
  for (const auto& name : options.per_run)
    if (std::find_if(Law::kNames.begin(), Law::kNames.end(), [&](const char* n) { return name == n; }) ==
        Law::kNames.end())
      throw std::invalid_argument(std::string(law_name) + ": unknown per-run parameter '" + name + "'");
  if (options.loss.kind != LossKind::kNone && !(options.loss.scale > 0))
    throw std::invalid_argument(std::string(law_name) + ": a robust loss needs a scale > 0");
  const bool eiv = options.errors_in_variables;
  if (eiv && options.loss.kind != LossKind::kNone)
    throw std::invalid_argument(std::string(law_name) + ": errors in variables are not with a robust loss");

  std::vector<std::size_t> rows;
  for (std::size_t i = 0; i < data.size(); ++i)
    if (data.J[i] > 0 && data.mu[i] > 0 && data.phi[i] > 0 && data.J[i] >= options.j_min &&
        data.J[i] <= options.j_max)
      rows.push_back(i);
  CorrelationFit out;
  out.law = law_name;
  out.n = rows.size();
  // Errors in variables: the rows' stated errors, and a latent ln J per row (starting at the measured one).
  std::vector<std::array<double, 1>> latent;
  if (eiv) {
    for (const std::size_t i : rows) {
      const char* missing = missing_standard_error(data, i);
      if (missing)
        throw base::InputError(
            data.runs[data.run[i]].name, missing,
            "a finite standard error > 0 on every row of the " + std::string(law_name) +
                " fit with errors in variables (--errors-in-variables), found none or 0 at J = " +
                std::to_string(data.J[i]));
      latent.push_back({std::log(data.J[i])});
    }
  }
  const int runs = static_cast<int>(data.runs.size());

  // Parameter storage: shared values, and per-run copies for the per-run parameters.
  std::vector<std::array<double, 1>> storage;
  std::vector<FittedParameter> meta;
  std::vector<int> law_index;  // meta[j] is an instance of the law's parameter law_index[j]
  std::vector<std::vector<int>> index(Law::kCount, std::vector<int>(runs, -1));  // [param][run] -> storage
  for (int k = 0; k < Law::kCount; ++k) {
    const std::string name = Law::kNames[k];
    const auto fixed = options.fixed.find(name);
    const double v0 = fixed != options.fixed.end() ? fixed->second : start[k];
    if (options.per_run.count(name)) {
      for (int r = 0; r < runs; ++r) {
        index[k][r] = static_cast<int>(storage.size());
        storage.push_back({v0});
        law_index.push_back(k);
        meta.push_back(
            {name + "[" + data.runs[r].name + "]", r, v0, kNaN, fixed != options.fixed.end(), false});
      }
    } else {
      for (int r = 0; r < runs; ++r) index[k][r] = static_cast<int>(storage.size());
      storage.push_back({v0});
      law_index.push_back(k);
      meta.push_back({name, -1, v0, kNaN, fixed != options.fixed.end(), false});
    }
  }
  std::size_t free_count = 0;
  for (const auto& m : meta) free_count += m.fixed ? 0 : 1;
  if (rows.size() * 2 < free_count + 1) {
    out.parameters = meta;
    out.note = "undefined: " + std::to_string(rows.size()) + " usable points for " +
               std::to_string(free_count) + " free parameters";
    return out;
  }

  auto solve = [&](double s_mu, double s_phi, bool keep_problem,
                   std::unique_ptr<ceres::Problem>& problem_out) {
    auto problem = std::make_unique<ceres::Problem>();
    auto blocks_of_run = [&](int r) {
      std::vector<double*> blocks;
      for (int k = 0; k < Law::kCount; ++k) blocks.push_back(storage[index[k][r]].data());
      return blocks;
    };
    // Errors in variables: a block per row, the law's blocks and the row's latent ln J.
    for (std::size_t a = 0; eiv && a < rows.size(); ++a) {
      const std::size_t i = rows[a];
      auto* functor = new EivPointResidual<Law>{std::log(data.J[i]),
                                                std::log(data.mu[i]),
                                                std::log(data.phi[i]),
                                                data.mu[i] / data.mu_std[i],
                                                data.phi[i] / data.phi_std[i],
                                                data.J[i] / data.J_std[i],
                                                c};
      auto* cost = new ceres::DynamicAutoDiffCostFunction<EivPointResidual<Law>, 4>(functor);
      for (int k = 0; k <= Law::kCount; ++k) cost->AddParameterBlock(1);
      cost->SetNumResiduals(3);
      std::vector<double*> blocks = blocks_of_run(data.run[i]);
      blocks.push_back(latent[a].data());
      problem->AddResidualBlock(cost, nullptr, blocks);
    }
    // Rows of one run in blocks of kChunk, or of 1 with a robust loss (rows is in data order: runs are
    // contiguous).
    const std::size_t chunk = options.loss.kind == LossKind::kNone ? kChunk : 1;
    for (std::size_t a = 0; !eiv && a < rows.size();) {
      const int r = data.run[rows[a]];
      auto* functor = new ChunkResidual<Law>{{}, 1.0 / s_mu, 1.0 / s_phi, c};
      std::size_t b = a;
      for (; b < rows.size() && b - a < chunk && data.run[rows[b]] == r; ++b) {
        const std::size_t i = rows[b];
        functor->points.push_back({data.J[i], std::log(data.mu[i]), std::log(data.phi[i])});
      }
      auto* cost = new ceres::DynamicAutoDiffCostFunction<ChunkResidual<Law>, 4>(functor);
      for (int k = 0; k < Law::kCount; ++k) cost->AddParameterBlock(1);
      cost->SetNumResiduals(static_cast<int>(2 * (b - a)));
      problem->AddResidualBlock(cost, make_loss(options.loss), blocks_of_run(r));
      a = b;
    }
    for (std::size_t j = 0; j < storage.size(); ++j) {
      double* p = storage[j].data();
      if (!problem->HasParameterBlock(p)) continue;  // a per-run copy of a run without usable points
      const int k = law_index[j];
      if (meta[j].fixed) {
        problem->SetParameterBlockConstant(p);
      } else {
        problem->SetParameterLowerBound(p, 0, Law::kLower[k]);
        problem->SetParameterUpperBound(p, 0, Law::kUpper[k]);
      }
    }
    ceres::Solver::Options so;
    // With a latent J per row the normal equations are a bundle adjustment's: the Schur complement
    // eliminates the latent blocks.
    so.linear_solver_type = eiv ? ceres::DENSE_SCHUR : ceres::DENSE_QR;
    so.logging_type = ceres::SILENT;
    so.max_num_iterations = 500;
    so.function_tolerance = 1e-14;
    so.gradient_tolerance = 1e-14;
    so.parameter_tolerance = 1e-12;
    so.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(so, problem.get(), &summary);
    if (keep_problem) problem_out = std::move(problem);
    return summary.IsSolutionUsable() && summary.termination_type == ceres::CONVERGENCE;
  };

  auto log_residual_rms = [&](double& rmu, double& rphi) {
    double smu = 0, sphi = 0;
    for (std::size_t i : rows) {
      const int r = data.run[i];
      std::array<const double*, Law::kCount> p{};
      for (int k = 0; k < Law::kCount; ++k) p[k] = storage[index[k][r]].data();
      const double dm = std::log(data.mu[i]) - std::log(Law::mu(p.data(), data.J[i], c));
      const double dp = std::log(data.phi[i]) - std::log(Law::phi(p.data(), data.J[i], c));
      smu += dm * dm;
      sphi += dp * dp;
    }
    rmu = std::sqrt(smu / static_cast<double>(rows.size()));
    rphi = std::sqrt(sphi / static_cast<double>(rows.size()));
  };

  std::unique_ptr<ceres::Problem> problem;
  if (eiv) {  // the stated errors weigh the residuals: one solve
    out.converged = solve(1.0, 1.0, true, problem);
  } else {
    solve(1.0, 1.0, false, problem);  // step 1: unit scales
    double rmu = 0, rphi = 0;
    log_residual_rms(rmu, rphi);
    // Floors keep noise-free data (residuals at round-off) well conditioned.
    out.s_mu = std::max(rmu, 1e-12);
    out.s_phi = std::max(rphi, 1e-12);
    out.converged = solve(out.s_mu, out.s_phi, true, problem);  // step 2: balanced scales
  }
  log_residual_rms(out.rms_log_mu, out.rms_log_phi);

  for (std::size_t j = 0; j < storage.size(); ++j) {
    meta[j].value = storage[j][0];
    if (!meta[j].fixed) {
      const int k = law_index[j];
      const double span = Law::kUpper[k] - Law::kLower[k];
      meta[j].at_bound = std::min(std::abs(meta[j].value - Law::kLower[k]),
                                  std::abs(meta[j].value - Law::kUpper[k])) < 1e-9 * span;
    }
  }
  // Covariance of the free parameters.
  std::vector<double*> free_blocks;
  std::vector<std::size_t> free_index;
  for (std::size_t j = 0; j < storage.size(); ++j)
    if (!meta[j].fixed && problem->HasParameterBlock(storage[j].data())) {
      free_blocks.push_back(storage[j].data());
      free_index.push_back(j);
      out.free_names.push_back(meta[j].name);
    }
  // Errors in variables: 3 residuals and one latent parameter per row, the latent ones eliminated from the
  // covariance (its marginal over the law's parameters), scaled by the Birge ratio as below.
  const double dof = 2.0 * static_cast<double>(rows.size()) - static_cast<double>(free_blocks.size());
  std::set<const double*> nuisance;
  for (const auto& l : latent) nuisance.insert(l.data());
  const NormalCovariance nc = free_blocks.empty()
                                  ? NormalCovariance{}
                                  : normal_covariance(*problem, free_blocks, eiv ? &nuisance : nullptr);
  const bool finite = nc.finite;
  if (dof > 0.5 && !free_blocks.empty() && nc.full_rank) {
    const double s2 = 2.0 * nc.cost / dof;
    const int m = static_cast<int>(free_blocks.size());
    out.correlation.assign(static_cast<std::size_t>(m), std::vector<double>(static_cast<std::size_t>(m)));
    for (int a = 0; a < m; ++a) {
      meta[free_index[static_cast<std::size_t>(a)]].stderr_ = std::sqrt(s2 * nc.at(a, a));
      for (int b = 0; b < m; ++b)
        out.correlation[static_cast<std::size_t>(a)][static_cast<std::size_t>(b)] =
            nc.at(a, b) / std::sqrt(nc.at(a, a) * nc.at(b, b));
    }
    out.stderr_defined = true;
  } else {
    out.note = dof <= 0.5 ? "standard errors undefined: no degrees of freedom"
               : !finite  ? "standard errors undefined: the Jacobian is not finite at the solution"
                          : "standard errors undefined: the Jacobian is rank deficient";
  }
  if (!out.converged && out.note.empty()) out.note = "the solver did not report convergence";
  for (const auto& m : meta)
    if (m.at_bound)
      out.note += (out.note.empty() ? "" : "; ") + m.name + " is at a bound (its error is not meaningful)";
  out.parameters = meta;
  return out;
}

}  // namespace

const FittedParameter& CorrelationFit::parameter(const std::string& name) const {
  for (const auto& p : parameters)
    if (p.name == name) return p;
  throw std::out_of_range("no fitted parameter '" + name + "'");
}

CorrelationFit fit_boyer(const FitData& data, const CorrelationFitOptions& options,
                         const rheology::Boyer2011& start) {
  return fit_law<BoyerLaw>(data, options, {start.mu1, start.mu2, start.i0, start.phi_c}, 1.0, "boyer2011");
}

CorrelationFit fit_morris(const FitData& data, const CorrelationFitOptions& options,
                          const rheology::MorrisBoulay1999& start) {
  return fit_law<MorrisLaw>(data, options, {start.k_s, start.k_n, start.phi_m}, start.normal_factor(),
                            "morris_boulay1999");
}

namespace {
double value_of(const CorrelationFit& fit, const std::string& name, int run) {
  for (const auto& p : fit.parameters)
    if (p.name.rfind(name, 0) == 0 && (p.name.size() == name.size() || p.name[name.size()] == '[') &&
        (p.run == -1 || p.run == std::max(run, 0)))
      return p.value;
  throw std::out_of_range("no fitted parameter '" + name + "'");
}
}  // namespace

rheology::Boyer2011 boyer_from(const CorrelationFit& fit, int run) {
  return {value_of(fit, "mu1", run), value_of(fit, "mu2", run), value_of(fit, "i0", run),
          value_of(fit, "phi_c", run)};
}

rheology::MorrisBoulay1999 morris_from(const CorrelationFit& fit, rheology::MorrisNormalisation normalisation,
                                       int run) {
  rheology::MorrisBoulay1999 m;
  m.k_s = value_of(fit, "k_s", run);
  m.k_n = value_of(fit, "k_n", run);
  m.phi_m = value_of(fit, "phi_m", run);
  m.normalisation = normalisation;
  return m;
}

}  // namespace rheobed::fits
