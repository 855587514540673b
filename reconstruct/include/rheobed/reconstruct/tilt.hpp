// The camera's roll against the channel (issue 15 §2): estimated from the mean image and undone by
// rotating the frames back, before the grey levels and PIV (analysis.hpp).
//
// Convention (as render-frames --tilt-deg): a roll of theta degrees shows the channel rotated
// counterclockwise (y up) about the frame's centre pixel ((W - 1)/2, (H - 1)/2), so a level interface
// rises to the right: at column c it sits at row r_i - tan(theta) (c - c0).
#pragma once

#include <opencv2/core.hpp>

#include <vector>

namespace rheobed::reconstruct {

struct TiltEstimate {
  double degrees = 0;     // the roll
  double stderr_deg = 0;  // standard error from the strips' scatter about their line
  int strips = 0;         // column strips that entered the fit
};

// The roll from `mean` (CV_32F, the mean of all frames) over the usable pixels of `mask` (CV_8U, non-zero
// = usable). The usable columns are cut into strips of strip_px; each strip's row profile (mean over its
// usable pixels) is shifted to best match (the largest correlation over rows [row_lo, row_hi], i.e. least
// squares after a gain and an offset per strip; linear interpolation, a scan at 1/4 px refined by a
// parabola) the mean of the strips aligned by the current
// estimate; a straight line through the shifts against the strips' centre columns gives -tan(theta). Two
// alignment passes. Rows [row_lo, row_hi] should hold a straight edge (the top wall's, the interface's);
// they are widened by the largest shift a 5-degree roll gives across the frame.
// Fewer than 3 strips with finite profiles give degrees = 0, stderr_deg = inf.
TiltEstimate estimate_tilt(const cv::Mat& mean, const cv::Mat& mask, int row_lo, int row_hi, int strip_px);

// The affine map of the frame rotated back by a roll of `degrees` (for cv::warpAffine with
// cv::WARP_INVERSE_MAP: output pixel -> position in the tilted frame).
cv::Matx23d untilt_map(double degrees, int rows, int cols);

// Frames rotated back by a roll of `degrees` about the centre pixel (bicubic, CV_32F; the corners whose
// source lies outside the frame filled by reflection).
std::vector<cv::Mat> untilt_frames(const std::vector<cv::Mat>& frames, double degrees);
// The pixels of the rotated frames whose source lies at least 2 px inside the frame, so that their
// bicubic stencil is real data (CV_8U: 1, else 0).
cv::Mat untilt_inside(double degrees, int rows, int cols);

}  // namespace rheobed::reconstruct
