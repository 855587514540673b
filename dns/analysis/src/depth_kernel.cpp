#include "rheobed/dns/analysis/depth_kernel.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "rheobed/base/roma_delta.hpp"

namespace rheobed::dns::analysis {
namespace {

// Gauss-Legendre, 8 points on [-1, 1].
constexpr std::array<double, 8> kNodes = {-0.9602898564975363, -0.7966664774136267, -0.5255324099163290,
                                          -0.1834346424956498, 0.1834346424956498,  0.5255324099163290,
                                          0.7966664774136267,  0.9602898564975363};
constexpr std::array<double, 8> kWeights = {0.1012285362903763, 0.2223810344533745, 0.3137066458778873,
                                            0.3626837833783620, 0.3626837833783620, 0.3137066458778873,
                                            0.2223810344533745, 0.1012285362903763};

}  // namespace

DepthKernel::DepthKernel(double half_width, double length) : h_(half_width / 1.5), length_(length) {
  if (!(half_width > 0) || !(length > 0) || !(half_width < 0.5 * length))
    throw std::invalid_argument("DepthKernel: need 0 < half_width < length/2");
}

double DepthKernel::weight(double y, double s) const {
  using base::roma_delta;
  return (roma_delta((y - s) / h_) + roma_delta((y + s) / h_) + roma_delta((2 * length_ - y - s) / h_)) / h_;
}

double DepthKernel::above(double y, double s) const {
  // integral_y^L of W(t - s) + W(t + s) + W(2L - t - s) dt, each term from the cdf.
  using base::roma_delta_cdf;
  const double L = length_;
  return roma_delta_cdf((L + s) / h_) - roma_delta_cdf((y - s) / h_) - roma_delta_cdf((y + s) / h_) +
         roma_delta_cdf((2 * L - y - s) / h_);
}

double DepthKernel::above_slope(double y, double s) const {
  using base::roma_delta;
  const double L = length_;
  return (roma_delta((L + s) / h_) + roma_delta((y - s) / h_) - roma_delta((y + s) / h_) -
          roma_delta((2 * L - y - s) / h_)) /
         h_;
}

double DepthKernel::above_curvature(double y, double s) const {
  using base::roma_delta_derivative;
  const double L = length_;
  return (roma_delta_derivative((L + s) / h_) - roma_delta_derivative((y - s) / h_) -
          roma_delta_derivative((y + s) / h_) + roma_delta_derivative((2 * L - y - s) / h_)) /
         (h_ * h_);
}

double DepthKernel::slice_term(double c, double R) const {
  const double w = 1.5 * h_;
  const double lo = std::max(-R, c - w), hi = std::min(R, c + w);
  if (!(hi > lo)) return 0.0;
  std::array<double, 4> cuts = {lo, hi, 0.0, 0.0};
  int n = 2;
  for (double b : {c - 0.5 * h_, c + 0.5 * h_})
    if (b > lo && b < hi) cuts[n++] = b;
  std::sort(cuts.begin(), cuts.begin() + n);
  double sum = 0;
  for (int piece = 0; piece + 1 < n; ++piece) {
    const double a = cuts[piece], b = cuts[piece + 1], mid = 0.5 * (a + b), half = 0.5 * (b - a);
    double part = 0;
    for (int q = 0; q < 8; ++q) {
      const double t = mid + half * kNodes[q];
      part += kWeights[q] * (R * R - t * t) * base::roma_delta((t - c) / h_);
    }
    sum += half * part;
  }
  return std::numbers::pi * sum / h_;
}

double DepthKernel::slice(double y, double s, double R) const {
  // W(y - s - t) = delta((t - (y - s))/h)/h; the images: delta((t + y + s)/h), delta((t - (2L - y - s))/h).
  return slice_term(y - s, R) + slice_term(-(y + s), R) + slice_term(2 * length_ - y - s, R);
}

std::vector<double> depth_grid(double length, double dy) {
  if (!(length > 0) || !(dy > 0)) throw std::invalid_argument("depth_grid: need length > 0 and dy > 0");
  const long n = std::max(1L, std::lround(length / dy));
  std::vector<double> y(static_cast<std::size_t>(n));
  for (long i = 0; i < n; ++i)
    y[static_cast<std::size_t>(i)] = (static_cast<double>(i) + 0.5) * length / static_cast<double>(n);
  return y;
}

}  // namespace rheobed::dns::analysis
