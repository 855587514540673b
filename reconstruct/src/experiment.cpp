#include "rheobed/reconstruct/experiment.hpp"

#include "rheobed/base/config.hpp"
#include "rheobed/base/text_file.hpp"
#include "rheobed/reconstruct/piv.hpp"

namespace rheobed::reconstruct {
namespace {

using namespace base::config;  // Document, Table, Key, Range, IntRange, Fail, Presence

// Physical ranges: generous for any laboratory channel, but finite, so that an absurd value (1e300) is
// named here and never overflows the reconstruction into G = -inf.
const Range kLength = Range::left_open(0, 10);  // [m]
const Range kPositive = Range::greater_than(0);

Table<Experiment> camera_table() {
  Table<Experiment> t("camera", "The camera: image scale, frame interval, the row of y = 0.");
  t.number(
       "mm_per_pixel", "mm", "the isotropic image scale [mm/pixel]",
       [](Experiment& e) -> double& { return e.mm_per_pixel; }, Range::left_open(0, 1000))
      .required();
  t.number(
       "frame_interval_s", "s", "the time between consecutive frames",
       [](Experiment& e) -> double& { return e.frame_interval_s; }, Range::left_open(0, 3600))
      .required();
  t.number(
       "y_zero_row", "px", "the image row where y = 0 (the channel bottom; may lie outside the frame)",
       [](Experiment& e) -> double& { return e.y_zero_row; }, Range::closed(-1e9, 1e9))
      .required();
  return t;
}

Table<Experiment> channel_table() {
  Table<Experiment> t("channel", "The channel: height L_y (top wall at y = L_y) and width L_z.");
  t.number(
       "height_m", "m", "the channel height L_y", [](Experiment& e) -> double& { return e.channel_height_m; },
       kLength)
      .required();
  t.number(
       "width_m", "m", "the channel width L_z (q_f,exp = Q_f/L_z)",
       [](Experiment& e) -> double& { return e.channel_width_m; }, kLength)
      .required();
  return t;
}

Table<Experiment> fluid_table() {
  Table<Experiment> t("fluid", "The fluid and the imposed flow rate.");
  t.number(
       "viscosity_pa_s", "Pa s", "the fluid viscosity eta_f",
       [](Experiment& e) -> double& { return e.fluid_viscosity_pa_s; }, Range::left_open(0, 1e6))
      .required();
  t.number(
       "density_kg_m3", "kg/m^3", "the fluid density rho_f",
       [](Experiment& e) -> double& { return e.fluid_density_kg_m3; }, Range::left_open(0, 1e5))
      .required();
  t.number(
       "flow_rate_m3_s", "m^3/s", "the imposed flow rate Q_f",
       [](Experiment& e) -> double& { return e.flow_rate_m3_s; }, Range::closed(0, 1))
      .required();
  t.path(
      "velocity_profile",
      "measured u_f(y) above the bed (CSV y_m,u_f_m_s), relative to the toml: u_f is then not reconstructed",
      [](Experiment& e) -> std::optional<std::filesystem::path>& { return e.velocity_profile; });
  return t;
}

Table<Experiment> particles_table() {
  Table<Experiment> t("particles", "The beads.");
  t.number(
       "diameter_m", "m", "the particle diameter d_p",
       [](Experiment& e) -> double& { return e.particle_diameter_m; }, Range::left_open(0, 1))
      .required();
  t.number(
       "density_kg_m3", "kg/m^3", "the particle density rho_p (above rho_f: a settling bed)",
       [](Experiment& e) -> double& { return e.particle_density_kg_m3; }, Range::left_open(0, 1e5))
      .required();
  t.number(
       "phi_c", "1", "the volume fraction of the immobile bed below h_c",
       [](Experiment& e) -> double& { return e.phi_c; }, Range::open(0, 1))
      .required();
  t.number(
      "phi_c_stderr", "1",
      "standard error of phi_c (its measurement); carried into G's and phi's scale errors",
      [](Experiment& e) -> double& { return e.phi_c_stderr; }, Range::closed(0, 0.2));
  return t;
}

Table<Processing> processing_table() {
  Table<Processing> t("processing", "Image processing; every key has a default (experiment.hpp says why).");
  t.integer<int>(
      "frames_per_average", "frames per burst (PIV pairs are taken within a burst)",
      [](Processing& p) -> int& { return p.frames_per_average; }, IntRange{2, 100000});
  t.number(
      "bin_d_p", "d_p", "profile bin height", [](Processing& p) -> double& { return p.bin_d_p; },
      Range::left_open(0, 100));
  {
    Key<Processing> k;
    k.name = "roi_columns", k.type = "2 integers", k.unit = "px";
    k.doc = "image columns [first, last) that enter the means (default: the whole width)";
    k.bound = "0 <= first < last";
    k.read = [](const toml::node& n, Processing& p, const Fail& fail) {
      const toml::array* a = n.as_array();
      if (!a || a->size() != 2 || !(*a)[0].is_integer() || !(*a)[1].is_integer())
        fail("expected [first, last) as two integers");
      const auto c0 = (*a)[0].as_integer()->get(), c1 = (*a)[1].as_integer()->get();
      if (c0 < 0 || c1 <= c0 || c1 > (1 << 30)) fail("expected 0 <= first < last");
      p.roi_columns = std::array<int, 2>{static_cast<int>(c0), static_cast<int>(c1)};
    };
    k.print = [](const Processing& p) -> std::optional<std::string> {
      if (!p.roi_columns) return std::nullopt;
      return "[" + std::to_string((*p.roi_columns)[0]) + ", " + std::to_string((*p.roi_columns)[1]) + "]";
    };
    k.check = [](const Processing& p, const Fail& fail) {
      if (p.roi_columns && ((*p.roi_columns)[0] < 0 || (*p.roi_columns)[1] <= (*p.roi_columns)[0]))
        fail("expected 0 <= first < last");
    };
    t.custom(k);
  }
  t.path("mask_image", "static mask image (non-zero = usable pixel), relative to the toml",
         [](Processing& p) -> std::optional<std::filesystem::path>& { return p.mask_image; });
  t.path(
      "flat_field_image",
      "clear-fluid reference image (same camera and sheet, no beads): frames divided by its row-normalised "
      "levels",
      [](Processing& p) -> std::optional<std::filesystem::path>& { return p.flat_field_image; });
  t.number(
      "bed_height_m", "m", "impose h_p instead of detecting it (below channel.height_m)",
      [](Processing& p) -> std::optional<double>& { return p.bed_height_m; }, kLength);
  t.number(
      "wall_margin_px", "px", "rows this close to a wall are left out",
      [](Processing& p) -> double& { return p.wall_margin_px; }, Range::closed(0, 1e6));
  t.number(
      "interface_smoothing_d_p", "d_p", "Gaussian smoothing of the grey-level profile",
      [](Processing& p) -> double& { return p.interface_smoothing_d_p; }, Range::closed(0, 100));
  t.number(
      "dark_level", "grey levels", "camera dark offset, subtracted after the response is undone",
      [](Processing& p) -> double& { return p.dark_level; }, Range::at_least(0));
  t.number(
      "camera_gamma", "1", "camera response exponent: pixels linearised as full (I/full)^(1/gamma)",
      [](Processing& p) -> double& { return p.camera_gamma; }, Range::closed(0.2, 5));
  t.number(
      "sensor_full_scale", "grey levels",
      "the sensor's largest level (0: the files' 2^bit_depth - 1); saturation and the response refer to it",
      [](Processing& p) -> double& { return p.sensor_full_scale; }, Range::closed(0, 65535));
  t.number(
      "clear_fluid_margin_d_p", "d_p", "the clear-fluid fit starts this far above h_p",
      [](Processing& p) -> double& { return p.clear_fluid_margin_d_p; }, Range::closed(0, 100));
  t.integer<int>(
      "piv_window_px", "PIV interrogation window width",
      [](Processing& p) -> int& { return p.piv_window_px; }, kPivWindowPx);
  {
    Key<Processing> k;
    k.name = "piv_window_height_px", k.type = "integer", k.unit = "px";
    k.doc = "PIV window height (0: the bin height)";
    k.bound = "0 or " + kPivWindowPx.describe();
    k.read = [](const toml::node& n, Processing& p, const Fail& fail) {
      const std::int64_t v = Table<Processing>::read_integer(n, fail);
      if (v != 0 && !kPivWindowPx.contains(v))
        fail("expected 0 or " + kPivWindowPx.describe() + ", got " + std::to_string(v));
      p.piv_window_height_px = static_cast<int>(v);
    };
    k.print = [](const Processing& p) {
      return std::optional<std::string>(std::to_string(p.piv_window_height_px));
    };
    k.check = [](const Processing& p, const Fail& fail) {
      if (p.piv_window_height_px != 0)
        kPivWindowPx.check(p.piv_window_height_px, fail.source(), fail.field());
    };
    t.custom(k);
  }
  t.number(
      "piv_overlap", "1", "window overlap fraction in x",
      [](Processing& p) -> double& { return p.piv_overlap; }, kPivOverlap);
  t.integer<int>(
      "piv_passes", "PIV passes (later passes offset the windows)",
      [](Processing& p) -> int& { return p.piv_passes; }, kPivPasses);
  t.choice<PivMode>("piv_mode", "ensemble correlation per bin, or per-pair vectors",
                    [](Processing& p) -> PivMode& { return p.piv_mode; },
                    {{"ensemble", PivMode::kEnsemble}, {"instantaneous", PivMode::kInstantaneous}});
  t.boolean("piv_deform",
            "instantaneous mode: iterative image deformation, pass 1 with windows twice the size (needs "
            "piv_passes >= 2)",
            [](Processing& p) -> bool& { return p.piv_deform; });
  t.boolean("piv_segment",
            "PIV on the bead discs cut at half the bead contrast (thick sheets, dark halos) instead of the "
            "grey levels",
            [](Processing& p) -> bool& { return p.piv_segment; });
  t.number(
      "piv_segment_ramp", "1", "piv_segment: the ramp's half-width, as a fraction of the bead contrast",
      [](Processing& p) -> double& { return p.piv_segment_ramp; }, Range::left_open(0, 0.5));
  t.integer<int>(
      "piv_max_lag", "ensemble mode: the largest frame lag of the multi-lag pairs for slow layers (1: none)",
      [](Processing& p) -> int& { return p.piv_max_lag; }, base::config::IntRange{1, 1000});
  t.number(
      "frames_in_memory_mb", "MB",
      "decoded frames kept in memory (as much again for the cut frames of piv_segment); the rest of a run is "
      "streamed from its files at each pass",
      [](Processing& p) -> double& { return p.frames_in_memory_mb; }, Range::closed(0, 1e7));
  t.number(
      "piv_lag_target_px", "px", "multi-lag pairs: a slow bin's lag brings its displacement to this",
      [](Processing& p) -> double& { return p.piv_lag_target_px; }, Range::left_open(0, 100));
  t.number(
      "outlier_threshold", "1", "normalised median test threshold",
      [](Processing& p) -> double& { return p.outlier_threshold; }, kPositive);
  t.number(
      "outlier_epsilon_px", "px", "normalised median test noise level",
      [](Processing& p) -> double& { return p.outlier_epsilon_px; }, Range::at_least(0));
  t.number(
      "h_c_fraction", "1", "h_c where u_p falls below this fraction of u_p,in",
      [](Processing& p) -> double& { return p.h_c_fraction; }, Range::open(0, 1));
  t.number(
      "static_u_px", "px", "the static bed starts below h_c where |u_p| < this displacement per frame",
      [](Processing& p) -> double& { return p.static_u_px; }, Range::open(0, 100));
  t.number(
      "observation_s", "s",
      "the time the bursts span; with it the static bed is where |du_p/dy| observation_s < static_strain",
      [](Processing& p) -> std::optional<double>& { return p.observation_s; }, Range::left_open(0, 1e9));
  t.number(
      "static_strain", "1", "with observation_s: the strain over it below which a bin is static",
      [](Processing& p) -> double& { return p.static_strain; }, Range::open(0, 10));
  t.number(
      "tilt_deg", "degrees",
      "the camera's roll against the channel (counterclockwise, y up); estimated from the mean image when "
      "absent",
      [](Processing& p) -> std::optional<double>& { return p.tilt_deg; }, Range::closed(-5, 5));
  t.number(
      "tilt_correct_above_deg", "degrees", "frames are rotated back by a roll at least this large",
      [](Processing& p) -> double& { return p.tilt_correct_above_deg; }, Range::closed(0, 5));
  t.number(
      "a_c_depth_d_p", "d_p",
      "A_c: mean of A over [h_s - depth, h_s] (h_s: top of the static bed; else, or when the frames cut that "
      "window by more than a quarter, h_c)",
      [](Processing& p) -> double& { return p.a_c_depth_d_p; }, Range::left_open(0, 1000));
  t.boolean("side_wall_correction", "divide the clear-fluid flux by the duct factor (off, as in the paper)",
            [](Processing& p) -> bool& { return p.side_wall_correction; });
  t.choice<FluidModel>(
      "fluid_model",
      "the fluid's reconstruction: the paper's (u_f(h_p) = u_p,in), or coupled to the bed by drag (Brinkman)",
      [](Processing& p) -> FluidModel& { return p.fluid_model; },
      {{"couette-poiseuille", FluidModel::kCouettePoiseuille}, {"drag-coupled", FluidModel::kDragCoupled}});
  t.integer<int>(
      "drag_cells_per_d_p", "fluid_model = drag-coupled: the solver's grid cells per particle diameter",
      [](Processing& p) -> int& { return p.drag_cells_per_d_p; }, base::config::IntRange{2, 10000});
  t.number(
      "gravity_m_s2", "m/s^2", "|g|", [](Processing& p) -> double& { return p.gravity_m_s2; },
      Range::left_open(0, 1000));
  return t;
}

const Document<Experiment>& experiment_document() {
  static const Document<Experiment> doc = [] {
    Document<Experiment> d("experiment");
    d.table(camera_table(), Document<Experiment>::root(), Presence::kRequired);
    d.table(channel_table(), Document<Experiment>::root(), Presence::kRequired);
    d.table(fluid_table(), Document<Experiment>::root(), Presence::kRequired);
    d.table(particles_table(), Document<Experiment>::root(), Presence::kRequired);
    d.table(processing_table(), Document<Experiment>::member(&Experiment::processing));
    d.rule([](const Experiment& e, const Fail& fail) {
      if (!(e.particle_density_kg_m3 > e.fluid_density_kg_m3))
        fail.at("particles.density_kg_m3",
                "expected a density above fluid.density_kg_m3 (a settling bed; p_p needs rho_p > rho_f)");
      if (e.processing.bed_height_m && !(*e.processing.bed_height_m < e.channel_height_m))
        fail.at("processing.bed_height_m", "expected 0 < h_p < channel.height_m");
      if (e.processing.piv_deform && e.processing.piv_mode != PivMode::kInstantaneous)
        fail.at("processing.piv_deform",
                "expected false with piv_mode = \"ensemble\" (image deformation is instantaneous PIV)");
      if (e.processing.piv_deform && e.processing.piv_passes < 2)
        fail.at("processing.piv_deform",
                "expected false with piv_passes = 1 (deformation needs a second pass)");
      if (e.processing.piv_max_lag > 1 && e.processing.piv_mode != PivMode::kEnsemble)
        fail.at("processing.piv_max_lag",
                "expected 1 with piv_mode = \"instantaneous\" (multi-lag pairs are the ensemble's)");
    });
    return d;
  }();
  return doc;
}

}  // namespace

void validate(const Experiment& e, const std::string& source) {
  experiment_document().validate(e, source);
}

Experiment parse_experiment(const std::string& text, const std::string& source) {
  return experiment_document().parse(text, source);
}

std::string experiment_reference() {
  return "# experiment.toml keys of reconstruct-images\n\nGenerated by `reconstruct-images "
         "--experiment-reference` "
         "from the schema tables of reconstruct/src/experiment.cpp (the same tables parse, validate and "
         "print "
         "experiments); do not edit by hand.\n\n" +
         experiment_document().reference();
}

Experiment load_experiment(const std::filesystem::path& path, const std::vector<std::string>& sets) {
  std::string text = base::read_text_file(path, "an experiment.toml");
  if (!sets.empty()) text = base::config::apply_overrides(text, sets, path.string());
  Experiment e = parse_experiment(text, path.string());
  const auto dir = path.parent_path();
  if (e.velocity_profile && e.velocity_profile->is_relative()) e.velocity_profile = dir / *e.velocity_profile;
  if (e.processing.mask_image && e.processing.mask_image->is_relative())
    e.processing.mask_image = dir / *e.processing.mask_image;
  if (e.processing.flat_field_image && e.processing.flat_field_image->is_relative())
    e.processing.flat_field_image = dir / *e.processing.flat_field_image;
  return e;
}

std::string to_toml(const Experiment& e) {
  return experiment_document().to_toml(e);
}

}  // namespace rheobed::reconstruct
