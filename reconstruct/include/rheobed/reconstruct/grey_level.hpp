// The grey-level method of the paper's §2 (DESIGN.md §4 "Image method"): the row profile P_I(y), the
// interface h_p at the maximum change of slope, the clear-fluid laser fit P_I = a + b y per burst, and the
// volume fraction phi = phi_c (A - 1)/(A_c - 1) with A = P_I/(a + b y) = P_I/(P0l (1 - y/y0)).
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "rheobed/reconstruct/experiment.hpp"

namespace rheobed::reconstruct {

// Row means over the usable pixels. Index = image row (row 0 at the top, y decreasing with the index).
struct GreyLevels {
  std::vector<double> y;                   // y of each row [m]
  std::vector<int> usable;                 // usable pixels per row (0: the row never enters a mean)
  std::vector<std::vector<double>> burst;  // [burst][row]: mean over the burst's frames (NaN: unusable)
  std::vector<double> mean;                // [row]: mean over all frames
  cv::Mat mean_image;                      // CV_32F mean of all frames (for the figure)
  int first_row = -1, last_row = -1;       // the contiguous block of usable rows (top, bottom)
};
GreyLevels grey_levels(const std::vector<cv::Mat>& frames, int frames_per_burst, const cv::Mat& mask,
                       const Experiment& experiment);
// The same over frames streamed a burst at a time (frames.hpp).
class BurstSource;
GreyLevels grey_levels(BurstSource& frames, const cv::Mat& mask, const Experiment& experiment);

struct InterfaceEstimate {
  double h_p_m = 0;              // the interface height [m]
  double row = 0;                // its sub-pixel image row
  double departure_row = 0;      // where the profile first leaves the clear-fluid line (going down)
  double clear_fluid_noise = 0;  // relative RMS scatter of the smoothed profile about the top line
  std::vector<double> smoothed;  // [row] smoothed profile (NaN outside the usable rows)
  std::vector<double> kink;      // [row] -d2P/drow2 of the smoothed profile (the change of slope)
};
// The interface of a row profile: from the top of the channel down, the first sustained departure of the
// smoothed profile below the clear-fluid line fitted above it, then the largest local maximum of the change
// of slope within [departure - 0.25 d_p, departure + 0.1 d_p] (the kink nearest the onset of darkening:
// further down the profile of a sparse top layer has several, from the layering), refined to sub-pixel by a
// parabola; where the window holds no local maximum (the change of slope rises through it), the onset
// itself, where the departure crosses the threshold (docs/reconstruct.md "The kink on the window's edge").
// Errors (naming `source`, field "interface"): no clear fluid at the top, no departure (no bed), too few
// rows.
InterfaceEstimate detect_interface(const std::vector<double>& profile, const GreyLevels& levels,
                                   const Experiment& experiment, const std::string& source);

struct LaserFit {
  double a = 0, b = 0;  // P_I = a + b y (y in m)
  double rms = 0;       // RMS residual of the rows kept [grey levels]
  int rows = 0;         // rows in the fit
  double P0l() const { return a; }
  double y0() const { return b == 0 ? HUGE_VAL : -a / b; }  // +inf when the profile is flat
  double at(double y) const { return a + b * y; }
};
// Robust (Huber, k = 1.345 sigma_MAD, iteratively reweighted) straight-line fit of profile(y) over the
// usable rows with y_from <= y <= y_to. Throws ExperimentError (field "clear fluid") with < 8 rows.
LaserFit fit_clear_fluid(const std::vector<double>& profile, const GreyLevels& levels, double y_from,
                         double y_to, const std::string& source);

// Profile bins of height `height` centred on h_p + k height, wholly inside [y_lo, y_hi]; y ascending.
struct Bins {
  std::vector<double> y;
  double height = 0;
  std::size_t interface = 0;  // the index of the bin centred on h_p (bins above it are clear fluid)
};
Bins make_bins(double h_p, double height, double y_lo, double y_hi);

// Mean of the finite row values whose row centre lies in [y_k - h/2, y_k + h/2) for each bin (NaN if none).
std::vector<double> bin_mean(const std::vector<double>& row_values, const std::vector<double>& row_y,
                             const Bins& bins);

// Gaussian smoothing (sigma in rows) of values[first..last] with renormalised edges; NaN outside.
std::vector<double> smooth_rows(const std::vector<double>& values, int first, int last, double sigma);

}  // namespace rheobed::reconstruct
