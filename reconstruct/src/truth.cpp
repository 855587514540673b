#include "rheobed/reconstruct/truth.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "rheobed/base/constants.hpp"
#include "rheobed/rheology/profile_io.hpp"
#include "rheobed/rheology/two_phase.hpp"

namespace rheobed::reconstruct {
namespace {
using rheobed::base::kNaN;

struct TruthBins {
  std::vector<double> phi, u_p;
};

TruthBins bin_truth(const Truth& t, const Bins& bins) {
  TruthBins out;
  const std::size_t n = bins.y.size();
  std::vector<double> sp(n, 0), su(n, 0), sw(n, 0), cnt(n, 0);
  const double lo = bins.y.front() - 0.5 * bins.height;
  for (std::size_t r = 0; r < t.y_m.size(); ++r) {
    const double k = std::floor((t.y_m[r] - lo) / bins.height);
    if (k < 0 || k >= static_cast<double>(n)) continue;
    const std::size_t b = static_cast<std::size_t>(k);
    sp[b] += t.phi[r], cnt[b] += 1;
    if (std::isfinite(t.u_p_m_s[r]) && t.phi[r] > 0) su[b] += t.phi[r] * t.u_p_m_s[r], sw[b] += t.phi[r];
  }
  out.phi.resize(n), out.u_p.resize(n);
  for (std::size_t b = 0; b < n; ++b) {
    out.phi[b] = cnt[b] > 0 ? sp[b] / cnt[b] : kNaN;
    out.u_p[b] = sw[b] > 0 ? su[b] / sw[b] : kNaN;
  }
  return out;
}

}  // namespace

Truth read_truth(const std::filesystem::path& dir) {
  Truth t;
  {
    std::ifstream in(dir / "truth.json");
    if (!in) throw ExperimentError((dir / "truth.json").string(), "", "a readable truth.json");
    const auto j = nlohmann::json::parse(in);
    t.h_p_m = j.at("h_p_m").get<double>();
    t.phi_c = j.at("phi_c").get<double>();
    t.u_p_in_m_s = j.value("u_p_in_m_s", kNaN);
    t.G_model = j.contains("bed_flow") ? j["bed_flow"].value("dpdx_pa_m", kNaN) : kNaN;
    // A bed flow without a pore flow (runs rendered before it) has its fluid at h_p at u_p,in.
    t.u_f_in_model = j.contains("bed_flow") ? j["bed_flow"].value("u_f_in_m_s", t.u_p_in_m_s) : kNaN;
  }
  std::ifstream in(dir / "truth.csv");
  if (!in) throw ExperimentError((dir / "truth.csv").string(), "", "a readable truth.csv");
  std::string line;
  std::getline(in, line);
  if (line != "row,y_m,phi,u_p_m_s")
    throw ExperimentError((dir / "truth.csv").string(), "header", "row,y_m,phi,u_p_m_s");
  while (std::getline(in, line)) {
    std::stringstream s(line);
    std::string f[4];
    double v[4];
    for (int i = 0; i < 4; ++i) {
      std::getline(s, f[i], ',');
      if (!rheology::parse_double(f[i], v[i]))
        throw ExperimentError((dir / "truth.csv").string(), "row", "4 numbers per row");
    }
    t.y_m.push_back(v[1]), t.phi.push_back(v[2]), t.u_p_m_s.push_back(v[3]);
  }
  return t;
}

TruthComparison compare_with_truth(const Experiment& e, const ImageAnalysis& a,
                                   const rheology::Profile& profile, const Truth& t) {
  namespace rh = rheobed::rheology;
  TruthComparison c;
  const double d = e.particle_diameter_m;
  c.h_p_error_d_p = (a.h_p - t.h_p_m) / d;
  const TruthBins tb = bin_truth(t, a.bins);
  // The truth profile on bins centred on the true h_p, for u_p,in and G.
  const Bins true_bins =
      make_bins(t.h_p_m, a.bins.height, a.bins.y.front(), a.bins.y.back() + 0.5 * a.bins.height);
  const TruthBins tt = bin_truth(t, true_bins);
  const std::size_t top = true_bins.interface;
  c.u_p_in_truth = tt.u_p[top];
  double s2 = 0, u2 = 0;
  for (std::size_t k = 0; k <= a.bins.interface; ++k) {
    const double y = a.bins.y[k];
    if (y >= a.h_c - 2 * d && std::isfinite(tb.phi[k])) s2 += std::pow(a.phi[k] - tb.phi[k], 2), ++c.phi_bins;
    if (y >= a.h_c && std::isfinite(tb.u_p[k]) && std::isfinite(a.u_p[k]))
      u2 += std::pow((a.u_p[k] - tb.u_p[k]) / c.u_p_in_truth, 2), ++c.u_p_bins;
  }
  c.phi_rms = c.phi_bins ? std::sqrt(s2 / c.phi_bins) : kNaN;
  c.u_p_rms_rel = c.u_p_bins ? std::sqrt(u2 / c.u_p_bins) : kNaN;
  std::vector<double> y(true_bins.y.begin(), true_bins.y.begin() + static_cast<std::ptrdiff_t>(top + 1));
  std::vector<double> phi(tt.phi.begin(), tt.phi.begin() + static_cast<std::ptrdiff_t>(top + 1));
  std::vector<double> u(tt.u_p.begin(), tt.u_p.begin() + static_cast<std::ptrdiff_t>(top + 1));
  for (double& v : u)
    if (!std::isfinite(v)) v = 0;  // bins without beads in view (none inside a bed)
  const rh::ChannelFlow channel{t.h_p_m, e.channel_height_m, e.flow_rate_m3_s / e.channel_width_m,
                                e.fluid_viscosity_pa_s};
  const rh::FluidReconstruction rec = reconstruct_fluid_of_model(e, y, phi, u, channel);
  c.G_truth = rec.flow.pressure_gradient;
  c.G = profile.scalars.at("dpdx_pa_m");
  c.G_rel_error = (c.G - c.G_truth) / std::abs(c.G_truth);
  c.G_stderr_rel = profile.scalars.at("dpdx_stderr_pa_m") / std::abs(c.G_truth);
  c.u_p_in = profile.scalars.at("u_p_in_m_s");
  c.u_p_in_rel_error = (c.u_p_in - c.u_p_in_truth) / c.u_p_in_truth;
  c.G_model = t.G_model;
  c.u_p_in_model = std::isfinite(t.G_model) ? t.u_p_in_m_s : kNaN;
  c.G_model_rel_error = (c.G - c.G_model) / std::abs(c.G_model);
  c.u_p_in_model_rel_error = (c.u_p_in - c.u_p_in_model) / c.u_p_in_model;
  c.u_f_in = profile.scalars.at("u_f_in_m_s");
  c.u_f_in_model_rel_error = (c.u_f_in - t.u_f_in_model) / t.u_f_in_model;
  return c;
}

}  // namespace rheobed::reconstruct
