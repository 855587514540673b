// The image method end to end (paper §2; DESIGN.md §4): frames -> (the camera's roll undone) -> grey levels
// -> h_p -> laser fit per burst -> A(y) -> PIV u_p(y) -> h_c, A_c -> phi(y) -> Couette-Poiseuille
// reconstruction -> Profile.
//
// Bins of processing.bin_d_p d_p are centred on h_p and h_p -/+ k bin (so u_p,in and phi_in are the values
// of the bin centred on the interface, which the paper's linear interpolation to h_p then reproduces).
// Bins above h_p are clear fluid: u_p is NaN there, u_f comes from the reconstruction.
#pragma once

#include <algorithm>
#include <filesystem>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "rheobed/reconstruct/experiment.hpp"
#include "rheobed/reconstruct/frames.hpp"
#include "rheobed/reconstruct/grey_level.hpp"
#include "rheobed/rheology/drag_coupled.hpp"
#include "rheobed/rheology/profile.hpp"

namespace rheobed::reconstruct {

// processing.piv_segment's ramp of a level over the laser line a: 0 at threshold - half_width, 1 at
// threshold + half_width, linear between (beads dark, fluid bright).
inline float segment_ramp(float a, float threshold, float half_width) {
  return std::clamp((a - (threshold - half_width)) / (2 * half_width), 0.0f, 1.0f);
}

struct ImageAnalysis {
  FrameSet frames;
  GreyLevels grey;
  InterfaceEstimate interface;  // of the all-frame mean profile (unset when bed_height_m is given)
  bool interface_given = false;
  double h_p = 0;         // [m]
  double h_p_stderr = 0;  // standard error from the spread of per-burst detections [m]
  std::vector<double> h_p_bursts;
  // Per burst, the ensemble PIV value on h_p's bin [m/s] (NaN where it failed its tests; empty in the
  // instantaneous mode): with h_p_bursts, the run as a time series (a bed erodes during a run).
  std::vector<double> u_p_in_bursts;
  std::vector<LaserFit> laser;  // per burst
  Bins bins;
  std::vector<double> A_row;                 // [row] A averaged over bursts (NaN: unusable row)
  std::vector<double> A, phi, phi_stderr;    // per bin
  std::vector<double> u_p, u_p_stderr;       // per bin [m/s]; NaN above h_p or without valid vectors
  std::vector<int> u_p_valid, u_p_rejected;  // vectors (ensemble: per-burst row estimates) per bin
  std::vector<int> u_p_lag;                  // the frame lag of each bin's pairs (processing.piv_max_lag)
  double u_p_in = 0, phi_in = 0, h_c = 0, A_c = 0;
  double A_c_stderr = 0;      // from the spread of the per-burst A_c (0 with one burst)
  double h_p_definition = 0;  // [m] |onset - kink|: how far the interface's two marks lie apart (0 if given)
  bool u_p_in_extrapolated = false;  // the bin on h_p had no valid PIV estimate: u_p,in extrapolated
  bool h_c_reached = true;           // false: u_p never fell below the fraction; h_c = the lowest bin
  // h_s: the top of the static bed [m] (processing.static_u_px), the lowest bin when none is found (the
  // summary's h_s_m is then NaN); h_s_found false: no static bin in view, and A_c comes from below h_c.
  double h_s = 0;
  bool h_s_found = false;
  // The rows A_c was averaged over [m]: [h_s - a_c_depth_d_p d_p, h_s] (or below h_c) as far as the frames
  // have usable rows there. A bottom above the window's (the channel's floor, a mask) says the static bed in
  // view is thinner than the window: A_c then leans on the layer at the wall (docs/closed-loop.md).
  double a_c_bottom = 0, a_c_top = 0;
  bool a_c_static = false;  // A_c from the static bed (false: from below h_c; see analysis.cpp)
  // The camera's roll [degrees] (tilt.hpp; processing.tilt_deg or estimated), its standard error (0 when
  // given), whether it was estimated from the top wall's edge (else the interface's), and whether the
  // frames were rotated back by it before everything else.
  double tilt_deg = 0, tilt_stderr_deg = 0;
  // processing.piv_segment: the ramp's centre and the bead class's mean, in levels over the laser line (NaN:
  // off).
  double segment_threshold = std::numeric_limits<double>::quiet_NaN(),
         segment_dark = std::numeric_limits<double>::quiet_NaN(),
         segment_separability = std::numeric_limits<double>::quiet_NaN();  // Otsu's eta of the bed's levels
  bool tilt_estimated = false, tilt_from_wall = false, tilt_corrected = false;
  double seconds_io = 0, seconds_compute = 0;
  long long frames_decoded = 0;  // from files: frames read (more than the run's when it is streamed)
};

// Reads the frames of `dir` and analyses them, streaming them a burst at a time (frames.hpp FramesOnDisk):
// up to processing.frames_in_memory_mb of prepared bursts stay in memory, the others are read again at
// every pass over the frames (the grey levels, each PIV pass), so that memory does not grow with the run.
// The profile is the same as from the frames in memory. ExperimentError on any bad input.
ImageAnalysis analyse_frames(const Experiment& experiment, const std::filesystem::path& dir);
// The same on frames already in memory (CV_32F, bursts of frames_per_average); `source` names them.
// set.bit_depth (8 or 16) is needed when processing.camera_gamma or dark_level are set.
ImageAnalysis analyse_frames(const Experiment& experiment, const std::vector<cv::Mat>& frames, FrameSet set,
                             const std::string& source);

// The rheology profile of an analysed run (every column of DESIGN.md §3 plus phi_std and u_p_std_m_s as
// standard errors of the bin means, and A, u_p_valid, u_p_rejected), with the summary scalars.
// Provenance is left for the caller to fill.
//
// G's error budget (summary, Pa/m, each a symmetric difference of the reconstruction): dpdx_stderr_pa_m
// from h_p's standard error; dpdx_err_h_p_definition_pa_m from h_p_definition (the interface's onset
// against its kink: what "the interface" means, not noise); dpdx_err_A_c_pa_m and dpdx_err_phi_c_pa_m from
// the scale errors of phi, A_c_stderr/(1 - A_c) and phi_c_stderr/phi_c (phi = phi_c (A - 1)/(A_c - 1): both
// scale every phi, so the bed's flux); dpdx_err_total_pa_m, all four in quadrature. phi_scale_rel_err is
// that scale error of phi, and so of p_p, J and mu (fully correlated across the bins: not in the _std
// columns).
rheology::Profile build_profile(const Experiment& experiment, const ImageAnalysis& analysis);

// The clear fluid and G by the experiment's processing.fluid_model from a bed profile y, phi, u_p (bins up
// to h_p): the paper's Couette-Poiseuille reconstruction, or the drag-coupled fluid (its solution in
// *drag_out when given); ExperimentError naming processing.fluid_model for a profile it cannot solve on.
// build_profile's and compare_with_truth's fluid.
rheology::FluidReconstruction reconstruct_fluid_of_model(const Experiment& experiment,
                                                         std::span<const double> y,
                                                         std::span<const double> phi,
                                                         std::span<const double> u_p,
                                                         const rheology::ChannelFlow& channel,
                                                         rheology::DragCoupledFluid* drag_out = nullptr);

}  // namespace rheobed::reconstruct
