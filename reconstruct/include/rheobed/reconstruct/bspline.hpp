// B-spline interpolation of images (Unser, "Splines: a perfect fit for signal and image processing", IEEE
// Signal Processing Magazine 1999; Thevenaz, Blu & Unser, "Interpolation revisited", IEEE TMI 2000): the
// image is first turned into B-spline coefficients by the recursive prefilter (mirror boundaries), so that
// the spline passes through every pixel; sampling at a fractional position is then a sum over
// (degree + 1)^2 coefficients with the B-spline weights. It is the interpolator PIV image deformation
// needs (Astarita & Cardone 2005: B-splines of degree >= 3 and sinc keep the bias of deformed-window PIV at
// thousandths of a pixel, where bilinear interpolation leaves several hundredths). cv::remap cannot serve:
// it quantises positions to 1/32 px (INTER_TAB_SIZE) even with float maps. Pixel (column c, row r) is at
// x = c, y = r. Degrees 3 (cubic) and 5 (quintic).
#pragma once

#include <opencv2/core.hpp>

namespace rheobed::reconstruct {

// The coefficients of a CV_32F image for the given degree, padded by kSplinePad pixels on every side
// (mirrored, so that a sample anywhere in [-1, cols] x [-1, rows] needs no bounds checks). OpenMP threads
// (0: all).
inline constexpr int kSplinePad = 4;
cv::Mat bspline_coefficients(const cv::Mat& image, int degree = 3, int threads = 0);

// The spline of `degree` (that of the coefficients) at (x, y) [px]; positions are clamped into
// [-1, cols] x [-1, rows] of the image.
float bspline_sample(const cv::Mat& coefficients, double x, double y, int degree = 3);

// The same at n positions (x[k], y[k]) into out[k]: the weights of a block of positions first (a loop the
// compiler vectorises), then the sums; equal to bspline_sample to float round-off.
void bspline_sample(const cv::Mat& coefficients, const float* x, const float* y, int n, float* out,
                    int degree = 3);

}  // namespace rheobed::reconstruct
