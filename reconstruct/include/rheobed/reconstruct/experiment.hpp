// experiment.toml: the description of one run of the channel experiment (DESIGN.md §3).
//
// Tables [camera], [channel], [fluid], [particles] are required with every key below except
// fluid.velocity_profile; [processing] is optional and every key has the default written here. Every key
// is declared once, in the schema tables of experiment.cpp (base/config.hpp): type, unit, bound, default
// and meaning parse, validate, print (to_toml) and document it (experiment_reference(),
// docs/experiment-keys.md). Unknown tables or keys are errors (with a "did you mean" hint); so are
// non-physical values. Errors are ExperimentError (base::InputError) naming the file, the field
// ("fluid.viscosity_pa_s") and what was expected.
//
// Conventions: image row 0 is the top of the image; pixel centres sit at integer row coordinates, and
// y = (camera.y_zero_row - row) * mm_per_pixel * 1e-3 [m], so y grows upward (towards row 0) from the
// channel bottom. Columns are x, streamwise, growing to the right.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "rheobed/base/error.hpp"

namespace rheobed::reconstruct {

using ExperimentError = base::InputError;

enum class PivMode { kEnsemble, kInstantaneous };
// The fluid the stresses are reconstructed from (rheology/two_phase.hpp, rheology/drag_coupled.hpp).
enum class FluidModel { kCouettePoiseuille, kDragCoupled };

struct Processing {
  // Frames per burst; PIV pairs are taken within a burst only (>= 2).
  int frames_per_average = 10;
  // Height of the profile bins in particle diameters (the paper: d_p/2); bins are centred on h_p and
  // on h_p -/+ k * bin.
  double bin_d_p = 0.5;
  // Image columns [first, last) that enter the means; the whole width by default.
  std::optional<std::array<int, 2>> roi_columns;
  // Optional static mask image (same size as the frames; non-zero = usable pixel), relative to the
  // experiment.toml's directory.
  std::optional<std::filesystem::path> mask_image;
  // Optional flat field (issue 15 §2): an image of the channel filled with dyed fluid and no beads, taken
  // with the same camera and sheet (same size and depth; relative to the toml's directory). Every frame is
  // divided, after the camera's linearisation, by the flat's linear levels normalised by their mean over
  // each row's usable pixels (frames.hpp flat_field_gain): the sheet's unevenness across the frame and the
  // sensor's fixed pattern go, its decay along y (which the laser fit models) stays.
  std::optional<std::filesystem::path> flat_field_image;
  // The camera (issue 15 §2): before anything else every pixel is linearised as
  // full (I/full)^(1/camera_gamma) - dark_level, full = sensor_full_scale (below): a camera response
  // I = full (v/full)^gamma of the linear level v, and a dark offset in v. Defaults: linear, no offset.
  double dark_level = 0;
  double camera_gamma = 1;
  // The sensor's full scale [grey levels] (0: 2^bit_depth - 1 of the files): a 12-bit sensor in 16-bit
  // files saturates at 4095. Frames with more than 5 % of their pixels at or above it are refused as
  // saturated, and the camera response is relative to it.
  double sensor_full_scale = 0;
  // Rows within this many pixels of a wall (y = 0, y = L_y) are excluded (the wall's blurred edge).
  double wall_margin_px = 4.0;
  // Gaussian smoothing of the grey-level profile before the interface search [d_p].
  double interface_smoothing_d_p = 0.08;
  // The clear-fluid fit starts this far above h_p [d_p].
  double clear_fluid_margin_d_p = 0.5;
  // A given bed height [m] replaces the detection (e.g. to separate interface and model errors).
  std::optional<double> bed_height_m;
  // PIV: interrogation window width and height [px] (height 0: the bin height, so each bin's velocity
  // comes from its own rows), overlap fraction in x, passes (later passes offset the windows by the
  // previous displacement), mode. The defaults suit beads of ~40 px: windows wider than a bead, as tall
  // as a bin (measured on rendered run-1 frames: bench/reconstruct-study).
  int piv_window_px = 64;
  int piv_window_height_px = 0;
  double piv_overlap = 0.5;
  int piv_passes = 4;
  PivMode piv_mode = PivMode::kEnsemble;
  // Instantaneous mode only: iterative image deformation (PivOptions::deform) from windows twice the size
  // in pass 1 (windef 64 -> 32 at 32-px windows).
  bool piv_deform = false;
  // PIV on the beads the sheet cuts near their equators (analysis.cpp, SegmentedFrames): every frame is
  // divided by its burst's clear-fluid laser line and passed through a ramp centred on half the bead
  // contrast (Otsu's threshold of the bed's normalised levels, piv_segment_ramp of the contrast each side).
  // A thick sheet lights beads off its mid-plane partially and a bead whose equator lies inside it in
  // full; at half contrast the lit region is close to the disc the mid-plane cuts, so the bins see the
  // beads a thin sheet would (docs/reconstruct.md "PIV on the cut discs"). Off by default: the paper's
  // method correlates the grey levels as they are.
  bool piv_segment = false;
  double piv_segment_ramp = 0.15;
  // Ensemble mode: multi-lag pairs for slow layers (analysis.cpp, piv_profile). A bin whose lag-1
  // displacement is under piv_lag_target_px per frame is measured on pairs L frames apart, L = the lag that
  // brings it to the target, at most piv_max_lag (and frames_per_average - 1). 1: consecutive pairs only.
  int piv_max_lag = 1;
  // Frames read from files are streamed a burst at a time (analysis.hpp); this many MB of prepared bursts
  // (CV_32F, 4 bytes a pixel) stay in memory and the others are read again at every pass over the frames
  // (about 2 + 2 x piv_passes of them in the ensemble mode).
  double frames_in_memory_mb = 2048;
  double piv_lag_target_px = 2.0;
  // Normalised median test (Westerweel & Scarano 2005): threshold and noise level [px].
  double outlier_threshold = 2.0;
  double outlier_epsilon_px = 0.1;
  // h_c: where u_p falls below this fraction of u_p,in.
  double h_c_fraction = 0.05;
  // The static bed: from h_c down, the first bin whose |u_p| is below static_u_px pixels per frame (PIV's
  // noise floor on a bed at rest) is its top h_s; it and every bin below it are flagged static_bed, and
  // fit-rheology leaves them out by default (their gamma_dot is noise, and their tau/p_p is a bed at rest's,
  // below yield). Measured on the bundled frames: |u_p| of 1e-4 to 6e-4 px per frame in the static
  // bed, 4.5e-3 where the bed still creeps.
  double static_u_px = 0.001;
  // The time the bursts span [s] (from the first burst's first frame to the last burst's last): with it, the
  // static bed is instead where the particles strain less than static_strain over that time, |du_p/dy|
  // observation_s < static_strain, from the deepest bin up and not above h_c (dns-profiles' criterion,
  // --static-strain): a base that creeps 0.01 px a frame but strains < 1 % over a run is at rest.
  std::optional<double> observation_s;
  double static_strain = 0.01;
  // The camera's roll against the channel [degrees, counterclockwise with y up, as render-frames
  // --tilt-deg] (tilt.hpp): given, or estimated from the mean image around the interface when absent. The
  // frames are rotated back by it when |tilt| >= tilt_correct_above_deg and, for an estimate, >= 3 of its
  // standard errors; a smaller estimate is reported and left (at 0.1 degrees a row's y spreads by 0.28 px
  // over 320 columns, below what the bins resolve).
  std::optional<double> tilt_deg;
  double tilt_correct_above_deg = 0.1;
  // A_c: mean of A over [h_s - a_c_depth_d_p d_p, h_s], where the bed is static and phi = phi_c holds (or
  // [h_c - a_c_depth_d_p d_p, h_c] when no static bin is in view, flagged a_c_static_bed = 0): a bed still
  // creeping below h_c is dilated, and taking A_c there scales every phi up.
  double a_c_depth_d_p = 2.0;
  // Side-wall correction of the clear-fluid flux (DESIGN.md §4; off, as in the paper).
  bool side_wall_correction = false;
  // The fluid: the paper's Couette-Poiseuille reconstruction (u_f(h_p) = u_p,in, the fluid moving with the
  // particles inside the bed), or the drag-coupled fluid (rheology/drag_coupled.hpp: Brinkman's equation
  // with the van der Hoef et al. drag of the measured phi, u_p), which lets the fluid stream through the
  // dilute top layer faster than the top beads. The default stays the paper's; docs/reconstruct.md
  // measures both against frames whose fluid is known.
  FluidModel fluid_model = FluidModel::kCouettePoiseuille;
  int drag_cells_per_d_p = 40;  // the drag-coupled solver's grid (its accuracy knob)
  double gravity_m_s2 = 9.81;
};

struct Experiment {
  // [camera]
  double mm_per_pixel = 0;
  double frame_interval_s = 0;
  double y_zero_row = 0;
  // [channel]
  double channel_height_m = 0;  // L_y
  double channel_width_m = 0;   // L_z
  // [fluid]
  double fluid_viscosity_pa_s = 0;
  double fluid_density_kg_m3 = 0;
  double flow_rate_m3_s = 0;
  // Measured u_f(y) above the bed (CSV with columns y_m, u_f_m_s), relative to the toml's directory:
  // then u_f, G and tau_f(h_p) come from it and are not reconstructed.
  std::optional<std::filesystem::path> velocity_profile;
  // [particles]
  double particle_diameter_m = 0;
  double particle_density_kg_m3 = 0;
  double phi_c = 0;
  double phi_c_stderr = 0;  // its standard error (0: exact), a scale error of every phi (analysis.hpp)

  Processing processing;

  // Image row -> y [m] and back (see the file comment).
  double y_of_row(double row) const { return (y_zero_row - row) * mm_per_pixel * 1e-3; }
  double row_of_y(double y) const { return y_zero_row - y / (mm_per_pixel * 1e-3); }
  double pixel_m() const { return mm_per_pixel * 1e-3; }
  double d_p_px() const { return particle_diameter_m / pixel_m(); }
};

// Parses and validates; `source` names the file in errors. Relative paths stay as written.
Experiment parse_experiment(const std::string& text, const std::string& source);
// Reads `path`; relative paths in it are resolved against its directory. `sets`: "table.key=value"
// overrides (reconstruct-images --set) applied to the text before it is parsed and validated.
Experiment load_experiment(const std::filesystem::path& path, const std::vector<std::string>& sets = {});
// TOML text that parse_experiment() reads back to the same values (every processing key written).
std::string to_toml(const Experiment& experiment);
// The bounds of every key and the rules across them, on an experiment however it was built.
void validate(const Experiment& experiment, const std::string& source);
// Markdown reference of every table and key: type, unit, default, bound, meaning.
std::string experiment_reference();

}  // namespace rheobed::reconstruct
