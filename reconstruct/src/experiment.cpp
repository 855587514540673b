#include "rheobed/reconstruct/experiment.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <vector>

#include "rheobed/rheology/profile_io.hpp"

namespace rheobed::reconstruct {

ExperimentError::ExperimentError(std::string file, std::string field, const std::string& expected)
    : std::runtime_error(file + ": " + (field.empty() ? std::string() : "field '" + field + "': ") +
                         expected),
      file_(std::move(file)),
      field_(std::move(field)) {}

namespace {

const std::map<std::string, std::set<std::string>>& known_keys() {
  static const std::map<std::string, std::set<std::string>> keys = {
      {"", {"camera", "channel", "fluid", "particles", "processing"}},
      {"camera", {"mm_per_pixel", "frame_interval_s", "y_zero_row"}},
      {"channel", {"height_m", "width_m"}},
      {"fluid", {"viscosity_pa_s", "density_kg_m3", "flow_rate_m3_s", "velocity_profile"}},
      {"particles", {"diameter_m", "density_kg_m3", "phi_c"}},
      {"processing",
       {"frames_per_average", "bin_d_p", "roi_columns", "mask_image", "wall_margin_px",
        "interface_smoothing_d_p", "clear_fluid_margin_d_p", "bed_height_m", "piv_window_px",
        "piv_window_height_px", "piv_overlap", "piv_passes", "piv_mode", "outlier_threshold",
        "outlier_epsilon_px", "h_c_fraction", "a_c_depth_d_p", "side_wall_correction", "gravity_m_s2"}},
  };
  return keys;
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string hint(const std::string& key, const std::set<std::string>& candidates) {
  std::string best;
  std::size_t best_d = 1000;
  for (const auto& c : candidates)
    if (const std::size_t d = edit_distance(key, c); d < best_d) best_d = d, best = c;
  if (best_d <= std::max<std::size_t>(2, key.size() / 3)) return " (did you mean '" + best + "'?)";
  std::string all;
  for (const auto& c : candidates) all += (all.empty() ? "" : ", ") + c;
  return " (expected one of: " + all + ")";
}

class Reader {
 public:
  Reader(const toml::table& root, std::string source) : root_(root), source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& field, const std::string& expected) const {
    throw ExperimentError(source_, field, expected);
  }

  void check_unknown() const {
    for (const auto& [k, v] : root_) {
      const std::string table(k.str());
      if (!known_keys().at("").count(table)) fail(table, "unknown table" + hint(table, known_keys().at("")));
      if (!v.is_table()) fail(table, "expected a table [" + table + "]");
      const auto& keys = known_keys().at(table);
      for (const auto& [kk, vv] : *v.as_table()) {
        const std::string key(kk.str());
        if (!keys.count(key)) fail(table + "." + key, "unknown key" + hint(key, keys));
      }
    }
  }

  const toml::node* node(const std::string& table, const std::string& key) const {
    const toml::table* t = root_[table].as_table();
    return t ? t->get(key) : nullptr;
  }

  std::optional<double> number(const std::string& table, const std::string& key) const {
    const toml::node* n = node(table, key);
    if (!n) return std::nullopt;
    const auto v = n->value<double>();
    if (!v || !std::isfinite(*v)) fail(table + "." + key, "expected a finite number");
    return *v;
  }

  double required(const std::string& table, const std::string& key, const std::string& what) const {
    if (!root_[table].as_table()) fail(table, "missing table [" + table + "]");
    const auto v = number(table, key);
    if (!v) fail(table + "." + key, "missing: " + what);
    return *v;
  }

  // A required number with value > lo (or >= lo when inclusive).
  double positive(const std::string& table, const std::string& key, const std::string& what) const {
    const double v = required(table, key, what);
    if (!(v > 0)) fail(table + "." + key, "expected a number > 0 (" + what + "), got " + fmt(v));
    return v;
  }

  std::optional<std::int64_t> integer(const std::string& table, const std::string& key) const {
    const toml::node* n = node(table, key);
    if (!n) return std::nullopt;
    if (!n->is_integer()) fail(table + "." + key, "expected an integer");
    return n->as_integer()->get();
  }

  std::optional<std::string> string(const std::string& table, const std::string& key) const {
    const toml::node* n = node(table, key);
    if (!n) return std::nullopt;
    if (!n->is_string()) fail(table + "." + key, "expected a string");
    return n->as_string()->get();
  }

  std::optional<bool> boolean(const std::string& table, const std::string& key) const {
    const toml::node* n = node(table, key);
    if (!n) return std::nullopt;
    if (!n->is_boolean()) fail(table + "." + key, "expected true or false");
    return n->as_boolean()->get();
  }

  static std::string fmt(double v) {
    std::ostringstream s;
    s.precision(17);
    s << v;
    return s.str();
  }

 private:
  const toml::table& root_;
  std::string source_;
};

std::string toml_double(double v) {
  std::string t = rheology::format_double(v);  // shortest text that reads back to the same double
  if (t.find_first_of(".eEn") == std::string::npos) t += ".0";
  return t;
}

}  // namespace

Experiment parse_experiment(const std::string& text, const std::string& source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << "valid TOML (syntax error at line " << e.source().begin.line << ": " << e.description() << ")";
    throw ExperimentError(source, "", s.str());
  }
  const Reader r(root, source);
  r.check_unknown();
  Experiment e;
  e.mm_per_pixel = r.positive("camera", "mm_per_pixel", "the image scale [mm/pixel]");
  e.frame_interval_s = r.positive("camera", "frame_interval_s", "the time between consecutive frames [s]");
  e.y_zero_row = r.required("camera", "y_zero_row", "the image row where y = 0 (the channel bottom)");
  e.channel_height_m = r.positive("channel", "height_m", "the channel height L_y [m]");
  e.channel_width_m = r.positive("channel", "width_m", "the channel width L_z [m]");
  e.fluid_viscosity_pa_s = r.positive("fluid", "viscosity_pa_s", "the fluid viscosity [Pa s]");
  e.fluid_density_kg_m3 = r.positive("fluid", "density_kg_m3", "the fluid density [kg/m^3]");
  e.flow_rate_m3_s = r.required("fluid", "flow_rate_m3_s", "the imposed flow rate Q_f [m^3/s]");
  if (e.flow_rate_m3_s < 0) r.fail("fluid.flow_rate_m3_s", "expected a flow rate >= 0 [m^3/s]");
  if (auto v = r.string("fluid", "velocity_profile")) {
    if (v->empty()) r.fail("fluid.velocity_profile", "expected a CSV file name");
    e.velocity_profile = *v;
  }
  e.particle_diameter_m = r.positive("particles", "diameter_m", "the particle diameter [m]");
  e.particle_density_kg_m3 = r.positive("particles", "density_kg_m3", "the particle density [kg/m^3]");
  if (!(e.particle_density_kg_m3 > e.fluid_density_kg_m3))
    r.fail("particles.density_kg_m3",
           "expected a density above fluid.density_kg_m3 (a settling bed; p_p needs rho_p > rho_f)");
  e.phi_c = r.required("particles", "phi_c", "the volume fraction of the immobile bed");
  if (!(e.phi_c > 0 && e.phi_c < 1))
    r.fail("particles.phi_c", "expected 0 < phi_c < 1, got " + Reader::fmt(e.phi_c));

  Processing& p = e.processing;
  const std::string t = "processing";
  if (auto v = r.integer(t, "frames_per_average")) {
    if (*v < 2 || *v > 100000)
      r.fail("processing.frames_per_average", "expected an integer >= 2 (PIV pairs)");
    p.frames_per_average = static_cast<int>(*v);
  }
  auto positive_opt = [&](const char* key, double& out) {
    if (auto v = r.number(t, key)) {
      if (!(*v > 0)) r.fail(t + "." + key, "expected a number > 0");
      out = *v;
    }
  };
  auto nonneg_opt = [&](const char* key, double& out) {
    if (auto v = r.number(t, key)) {
      if (!(*v >= 0)) r.fail(t + "." + key, "expected a number >= 0");
      out = *v;
    }
  };
  positive_opt("bin_d_p", p.bin_d_p);
  nonneg_opt("wall_margin_px", p.wall_margin_px);
  nonneg_opt("interface_smoothing_d_p", p.interface_smoothing_d_p);
  nonneg_opt("clear_fluid_margin_d_p", p.clear_fluid_margin_d_p);
  positive_opt("outlier_threshold", p.outlier_threshold);
  nonneg_opt("outlier_epsilon_px", p.outlier_epsilon_px);
  positive_opt("a_c_depth_d_p", p.a_c_depth_d_p);
  positive_opt("gravity_m_s2", p.gravity_m_s2);
  if (const toml::node* n = r.node(t, "roi_columns")) {
    const toml::array* a = n->as_array();
    if (!a || a->size() != 2 || !(*a)[0].is_integer() || !(*a)[1].is_integer())
      r.fail("processing.roi_columns", "expected [first, last) as two integers");
    const auto c0 = (*a)[0].as_integer()->get(), c1 = (*a)[1].as_integer()->get();
    if (c0 < 0 || c1 <= c0) r.fail("processing.roi_columns", "expected 0 <= first < last");
    p.roi_columns = std::array<int, 2>{static_cast<int>(c0), static_cast<int>(c1)};
  }
  if (auto v = r.string(t, "mask_image")) p.mask_image = *v;
  if (auto v = r.number(t, "bed_height_m")) {
    if (!(*v > 0 && *v < e.channel_height_m))
      r.fail("processing.bed_height_m", "expected 0 < h_p < channel.height_m");
    p.bed_height_m = *v;
  }
  if (auto v = r.integer(t, "piv_window_px")) {
    if (*v < 8 || *v > 512) r.fail("processing.piv_window_px", "expected an integer in [8, 512]");
    p.piv_window_px = static_cast<int>(*v);
  }
  if (auto v = r.integer(t, "piv_window_height_px")) {
    if (*v != 0 && (*v < 4 || *v > 512))
      r.fail("processing.piv_window_height_px", "expected 0 (square) or an integer in [4, 512]");
    p.piv_window_height_px = static_cast<int>(*v);
  }
  if (auto v = r.number(t, "piv_overlap")) {
    if (!(*v >= 0 && *v < 1)) r.fail("processing.piv_overlap", "expected 0 <= overlap < 1");
    p.piv_overlap = *v;
  }
  if (auto v = r.integer(t, "piv_passes")) {
    if (*v < 1 || *v > 8) r.fail("processing.piv_passes", "expected an integer in [1, 8]");
    p.piv_passes = static_cast<int>(*v);
  }
  if (auto v = r.string(t, "piv_mode")) {
    if (*v == "ensemble")
      p.piv_mode = PivMode::kEnsemble;
    else if (*v == "instantaneous")
      p.piv_mode = PivMode::kInstantaneous;
    else
      r.fail("processing.piv_mode", "expected \"ensemble\" or \"instantaneous\", got \"" + *v + "\"");
  }
  if (auto v = r.number(t, "h_c_fraction")) {
    if (!(*v > 0 && *v < 1)) r.fail("processing.h_c_fraction", "expected 0 < fraction < 1");
    p.h_c_fraction = *v;
  }
  if (auto v = r.boolean(t, "side_wall_correction")) p.side_wall_correction = *v;
  return e;
}

Experiment load_experiment(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ExperimentError(path.string(), "", "a readable experiment.toml");
  std::ostringstream s;
  s << in.rdbuf();
  Experiment e = parse_experiment(s.str(), path.string());
  const auto dir = path.parent_path();
  if (e.velocity_profile && e.velocity_profile->is_relative()) e.velocity_profile = dir / *e.velocity_profile;
  if (e.processing.mask_image && e.processing.mask_image->is_relative())
    e.processing.mask_image = dir / *e.processing.mask_image;
  return e;
}

std::string to_toml(const Experiment& e) {
  std::ostringstream s;
  auto d = toml_double;
  s << "[camera]\n"
    << "mm_per_pixel = " << d(e.mm_per_pixel) << "\n"
    << "frame_interval_s = " << d(e.frame_interval_s) << "\n"
    << "y_zero_row = " << d(e.y_zero_row) << "\n\n"
    << "[channel]\n"
    << "height_m = " << d(e.channel_height_m) << "\n"
    << "width_m = " << d(e.channel_width_m) << "\n\n"
    << "[fluid]\n"
    << "viscosity_pa_s = " << d(e.fluid_viscosity_pa_s) << "\n"
    << "density_kg_m3 = " << d(e.fluid_density_kg_m3) << "\n"
    << "flow_rate_m3_s = " << d(e.flow_rate_m3_s) << "\n";
  if (e.velocity_profile) s << "velocity_profile = \"" << e.velocity_profile->generic_string() << "\"\n";
  s << "\n[particles]\n"
    << "diameter_m = " << d(e.particle_diameter_m) << "\n"
    << "density_kg_m3 = " << d(e.particle_density_kg_m3) << "\n"
    << "phi_c = " << d(e.phi_c) << "\n\n";
  const Processing& p = e.processing;
  s << "[processing]\n"
    << "frames_per_average = " << p.frames_per_average << "\n"
    << "bin_d_p = " << d(p.bin_d_p) << "\n";
  if (p.roi_columns) s << "roi_columns = [" << (*p.roi_columns)[0] << ", " << (*p.roi_columns)[1] << "]\n";
  if (p.mask_image) s << "mask_image = \"" << p.mask_image->generic_string() << "\"\n";
  if (p.bed_height_m) s << "bed_height_m = " << d(*p.bed_height_m) << "\n";
  s << "wall_margin_px = " << d(p.wall_margin_px) << "\n"
    << "interface_smoothing_d_p = " << d(p.interface_smoothing_d_p) << "\n"
    << "clear_fluid_margin_d_p = " << d(p.clear_fluid_margin_d_p) << "\n"
    << "piv_window_px = " << p.piv_window_px << "\n"
    << "piv_window_height_px = " << p.piv_window_height_px << "\n"
    << "piv_overlap = " << d(p.piv_overlap) << "\n"
    << "piv_passes = " << p.piv_passes << "\n"
    << "piv_mode = \"" << (p.piv_mode == PivMode::kEnsemble ? "ensemble" : "instantaneous") << "\"\n"
    << "outlier_threshold = " << d(p.outlier_threshold) << "\n"
    << "outlier_epsilon_px = " << d(p.outlier_epsilon_px) << "\n"
    << "h_c_fraction = " << d(p.h_c_fraction) << "\n"
    << "a_c_depth_d_p = " << d(p.a_c_depth_d_p) << "\n"
    << "side_wall_correction = " << (p.side_wall_correction ? "true" : "false") << "\n"
    << "gravity_m_s2 = " << d(p.gravity_m_s2) << "\n";
  return s.str();
}

}  // namespace rheobed::reconstruct
