#include "rheobed/fits/synthetic.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include "rheobed/base/constants.hpp"
#include "rheobed/rheology/bed_flow.hpp"
#include "rheobed/rheology/quantities.hpp"

namespace rheobed::fits {
namespace {

using rheobed::base::kNaN;

void fill_rheology(rheology::Profile& p, std::vector<double> y, std::vector<double> phi,
                   std::vector<double> gd, std::vector<double> tau, std::vector<double> pp, double eta_f) {
  const auto rc = rheology::rheology_columns(tau, gd, pp, eta_f);
  std::vector<double> u(y.size(), 0.0);  // u_p = int gamma_dot dy from the bottom (trapezoid)
  for (std::size_t i = 1; i < y.size(); ++i) u[i] = u[i - 1] + 0.5 * (gd[i] + gd[i - 1]) * (y[i] - y[i - 1]);
  p.set_column("y_m", std::move(y));
  p.set_column("phi", std::move(phi));
  p.set_column("u_p_m_s", u);
  p.set_column("u_f_m_s", u);  // the bed approximation u_f = u_p (the paper's §2)
  p.set_column("gamma_dot_1_s", std::move(gd));
  p.set_column("tau_pa", std::move(tau));
  p.set_column("p_p_pa", std::move(pp));
  p.set_column("J", rc.J);
  p.set_column("mu", rc.mu);
  p.set_column("eta_s", rc.eta_s);
  p.set_column("eta_n", rc.eta_n);
}

}  // namespace

rheology::Profile bed_profile(const BedSetup& s, const Law& mu_of_j, const Law& phi_of_j) {
  if (!(s.bin_spacing > 0 && s.bed_height > s.bottom && s.interface_stress > 0 && s.density_difference > 0 &&
        s.gravity > 0 && s.fluid_viscosity > 0 && s.pressure_gradient <= 0))
    throw std::invalid_argument("bed_profile: non-physical set-up");
  const auto bins = static_cast<int>(std::floor((s.bed_height - s.bottom) / s.bin_spacing + 1e-9));
  if (bins < 2) throw std::invalid_argument("bed_profile: non-physical set-up (fewer than 3 rows)");
  // The bed column of rheology/bed_flow.hpp under the prescribed tau_f and G, on rows h_p - k bin_spacing.
  const rheology::FrictionalLaw law{"bed_profile", mu_of_j, phi_of_j, mu_of_j(0.0)};
  rheology::BedFlowInputs in;
  in.bed_height_m = s.bed_height;
  in.fluid_viscosity_pa_s = s.fluid_viscosity;
  in.density_difference_kg_m3 = s.density_difference;
  in.gravity_m_s2 = s.gravity;
  rheology::BedFlowOptions options;
  options.points = bins + 1;
  const rheology::BedFlow f = rheology::bed_under_stress(law, in, s.interface_stress, s.pressure_gradient,
                                                         s.bed_height - bins * s.bin_spacing, options);
  std::vector<double> gd = f.shear_rate;
  gd[bins] = gd[bins - 1];  // the surface row: gamma_dot continued from below (p_p = 0 there)
  rheology::Profile prof;
  fill_rheology(prof, f.y, f.phi, gd, f.tau, f.p_p, s.fluid_viscosity);
  prof.scalars = {{"h_p_m", s.bed_height},
                  {"d_p_m", s.particle_diameter},
                  {"dpdx_pa_m", s.pressure_gradient},
                  {"tau_f_hp_pa", s.interface_stress},
                  {"h_c_m", f.mobile_bottom_m}};
  return prof;
}

rheology::Profile law_profile(const ManufacturedSetup& s, const Law& mu_of_j, const Law& phi_of_j) {
  if (s.rows < 3 || !(s.height > 0 && s.j_top > 0 && s.j_decay_length > 0 && s.fluid_viscosity > 0))
    throw std::invalid_argument("law_profile: non-physical set-up");
  std::vector<double> y(s.rows), phi(s.rows), gd(s.rows), tau(s.rows), pp(s.rows);
  const double y_top = s.height * (s.rows - 0.5) / s.rows;
  for (int i = 0; i < s.rows; ++i) {
    y[i] = s.height * (i + 0.5) / s.rows;
    const double J = s.j_top * std::exp(-(y_top - y[i]) / s.j_decay_length);
    pp[i] = s.pressure_scale * (s.height - y[i]) / s.height + s.pressure_floor;
    tau[i] = mu_of_j(J) * pp[i];
    gd[i] = J * pp[i] / s.fluid_viscosity;
    phi[i] = phi_of_j(J);
  }
  rheology::Profile prof;
  fill_rheology(prof, y, phi, gd, tau, pp, s.fluid_viscosity);
  prof.scalars = {{"d_p_m", s.particle_diameter}};
  return prof;
}

rheology::Profile add_noise(const rheology::Profile& in, const NoiseModel& noise, double fluid_viscosity) {
  rheology::validate(in, "<memory>",
                     {.required = {"y_m", "phi", "tau_pa", "gamma_dot_1_s", "p_p_pa"}});  // y ascending
  const auto y = in.column("y_m");
  const std::size_t n = y.size();
  std::mt19937_64 rng(noise.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  // Correlated unit-variance noise: white noise smoothed by a Gaussian kernel of width l, renormalised.
  auto field = [&]() {
    std::vector<double> w(n), out(n, 0.0);
    for (double& v : w) v = normal(rng);
    if (!(noise.correlation_length > 0)) return w;
    const double reach = 7.5 * noise.correlation_length;  // the kernel is below 1e-12 beyond
    for (std::size_t i = 0; i < n; ++i) {
      double s = 0, s2 = 0;
      const auto lo =
          static_cast<std::size_t>(std::lower_bound(y.begin(), y.end(), y[i] - reach) - y.begin());
      for (std::size_t j = lo; j < n && y[j] <= y[i] + reach; ++j) {
        const double k = std::exp(-0.5 * std::pow((y[i] - y[j]) / noise.correlation_length, 2));
        s += k * w[j];
        s2 += k * k;
      }
      out[i] = s / std::sqrt(s2);
    }
    return out;
  };
  const auto xt = field(), xg = field(), xp = field(), xf = field();
  std::vector<double> tau(in.column("tau_pa").begin(), in.column("tau_pa").end());
  std::vector<double> gd(in.column("gamma_dot_1_s").begin(), in.column("gamma_dot_1_s").end());
  std::vector<double> pp(in.column("p_p_pa").begin(), in.column("p_p_pa").end());
  std::vector<double> phi(in.column("phi").begin(), in.column("phi").end());
  for (std::size_t i = 0; i < n; ++i) {
    tau[i] *= 1.0 + noise.tau * xt[i];
    gd[i] *= 1.0 + noise.gamma_dot * xg[i];
    pp[i] *= 1.0 + noise.p_p * xp[i];
    phi[i] += noise.phi * xf[i];
  }
  rheology::Profile out = in;
  const auto rc = rheology::rheology_columns(tau, gd, pp, fluid_viscosity);
  out.set_column("tau_pa", tau);
  out.set_column("gamma_dot_1_s", gd);
  out.set_column("p_p_pa", pp);
  out.set_column("phi", phi);
  out.set_column("J", rc.J);
  out.set_column("mu", rc.mu);
  out.set_column("eta_s", rc.eta_s);
  out.set_column("eta_n", rc.eta_n);
  return out;
}

}  // namespace rheobed::fits
