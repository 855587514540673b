#include "rheobed/fits/fit_data.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <set>
#include <tuple>

#include "rheobed/base/constants.hpp"
#include "rheobed/base/error.hpp"

namespace rheobed::fits {

DropCounts& DropCounts::operator+=(const DropCounts& o) {
  non_finite += o.non_finite;
  negative += o.negative;
  out_of_range += o.out_of_range;
  bad_pressure += o.bad_pressure;
  duplicate += o.duplicate;
  static_bed += o.static_bed;
  return *this;
}

DropCounts FitData::dropped() const {
  DropCounts d;
  for (const RunInfo& r : runs) d += r.dropped;
  return d;
}

std::vector<std::size_t> FitData::rows_of_run(int r) const {
  std::vector<std::size_t> rows;
  for (std::size_t i = 0; i < run.size(); ++i)
    if (run[i] == r) rows.push_back(i);
  return rows;
}

namespace {
using rheobed::base::kNaN;

std::span<const double> optional_column(const rheology::Profile& p, const char* name) {
  return p.has_column(name) ? p.column(name) : std::span<const double>{};
}
}  // namespace

const char* missing_standard_error(const FitData& data, std::size_t i) {
  const auto ok = [i](const std::vector<double>& v) {
    return i < v.size() && v[i] > 0 && std::isfinite(v[i]);
  };
  return !ok(data.J_std) ? "J_std" : !ok(data.mu_std) ? "mu_std" : !ok(data.phi_std) ? "phi_std" : nullptr;
}

FitData collect(const std::vector<rheology::Profile>& profiles, const std::vector<std::string>& names,
                const CollectOptions& options) {
  FitData data;
  data.has_hydro_contact = !profiles.empty();
  for (std::size_t k = 0; k < profiles.size(); ++k) {
    const rheology::Profile& p = profiles[k];
    RunInfo info;
    info.name = k < names.size() ? names[k] : "run " + std::to_string(k);
    info.rows = p.size();
    info.has_y = p.has_column("y_m");
    if (auto it = p.scalars.find("d_p_m"); it != p.scalars.end() && it->second > 0) info.d_p = it->second;
    const auto J = p.column("J"), mu = p.column("mu"), phi = p.column("phi");
    const auto y = optional_column(p, "y_m");
    const auto pp = optional_column(p, "p_p_pa");
    const auto eta_s = optional_column(p, "eta_s");
    const auto J_sd = optional_column(p, "J_std"), mu_sd = optional_column(p, "mu_std"),
               phi_sd = optional_column(p, "phi_std");
    const auto tau = optional_column(p, "tau_pa");
    const auto th = optional_column(p, "tau_hydro_pa");
    const auto still = options.keep_static ? std::span<const double>{} : optional_column(p, "static_bed");
    const bool hydro = !th.empty() && p.has_column("tau_contact_pa") && !tau.empty();
    data.has_hydro_contact = data.has_hydro_contact && hydro;

    std::vector<std::size_t> order(p.size());
    std::iota(order.begin(), order.end(), 0);
    if (info.has_y) std::stable_sort(order.begin(), order.end(), [&](auto a, auto b) { return y[a] < y[b]; });
    std::set<std::tuple<double, double, double, double>> seen;
    std::vector<double> kept_y;
    for (const std::size_t i : order) {
      if (!still.empty() && still[i] == 1.0) {
        ++info.dropped.static_bed;
        continue;
      }
      auto unusable = [](double x) { return !std::isfinite(x) || std::fpclassify(x) == FP_SUBNORMAL; };
      if (unusable(J[i]) || unusable(mu[i]) || unusable(phi[i])) {
        ++info.dropped.non_finite;
        continue;
      }
      if (J[i] < 0.0 || mu[i] < 0.0 || phi[i] < 0.0) {
        ++info.dropped.negative;
        continue;
      }
      if (phi[i] > 1.0 || J[i] > kMaxFitValue || mu[i] > kMaxFitValue) {
        ++info.dropped.out_of_range;
        continue;
      }
      if (!pp.empty() && !(pp[i] > 0.0 && std::isfinite(pp[i]))) {
        ++info.dropped.bad_pressure;
        continue;
      }
      const double yi = info.has_y ? y[i] : kNaN;
      if (!seen.insert({info.has_y ? yi : 0.0, J[i], mu[i], phi[i]}).second) {
        ++info.dropped.duplicate;
        continue;
      }
      data.J.push_back(J[i]);
      data.mu.push_back(mu[i]);
      data.phi.push_back(phi[i]);
      data.y.push_back(yi);
      data.eta_s.push_back(eta_s.empty() ? kNaN : eta_s[i]);
      data.J_std.push_back(J_sd.empty() ? kNaN : J_sd[i]);
      data.mu_std.push_back(mu_sd.empty() ? kNaN : mu_sd[i]);
      data.phi_std.push_back(phi_sd.empty() ? kNaN : phi_sd[i]);
      data.tau_hydro_fraction.push_back(hydro && tau[i] != 0.0 ? th[i] / tau[i] : kNaN);
      data.run.push_back(static_cast<int>(k));
      if (info.has_y) kept_y.push_back(yi);
    }
    if (kept_y.size() >= 2) {
      std::vector<double> dy;
      for (std::size_t i = 1; i < kept_y.size(); ++i)
        if (kept_y[i] > kept_y[i - 1]) dy.push_back(kept_y[i] - kept_y[i - 1]);
      if (!dy.empty()) {
        std::nth_element(dy.begin(), dy.begin() + static_cast<std::ptrdiff_t>(dy.size() / 2), dy.end());
        info.bin_spacing = dy[dy.size() / 2];
      }
    }
    if (info.rows > 0 && info.dropped.total() == info.rows)
      throw base::InputError(
          info.name, "rows",
          "expected at least one usable row (finite J >= 0, mu >= 0, 0 <= phi <= 1" +
              std::string(pp.empty() ? "" : ", p_p > 0") +
              std::string(still.empty() ? "" : ", not flagged static_bed (--keep-static)") + "): all " +
              std::to_string(info.rows) + " were left out");
    data.runs.push_back(info);
  }
  return data;
}

}  // namespace rheobed::fits
