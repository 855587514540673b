#include "rheobed/reconstruct/bspline.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace rheobed::reconstruct {
namespace {

// The prefilter's poles and gain (Unser 1999, Table I): cubic z = sqrt(3) - 2, gain 6; quintic two poles,
// gain 120 = prod (1 - z)(1 - 1/z).
struct Poles {
  double z[2];
  int count;
  double gain;
};
Poles poles(int degree) {
  if (degree == 3) return {{-0.2679491924311228, 0}, 1, 6.0};
  if (degree == 5) return {{-0.4305753470999737, -0.04309628820326465}, 2, 120.0};
  throw std::invalid_argument("B-spline interpolation: expected degree 3 or 5, got " +
                              std::to_string(degree));
}

// The causal start's length: |z|^k < 1e-7 beyond it (single precision).
int horizon(int n, double z) {
  return std::min(n, static_cast<int>(std::ceil(std::log(1e-7) / std::log(std::abs(z)))) + 1);
}

// In place, the causal and anti-causal recursions of one pole along a row of n samples (mirror boundaries:
// the causal start is the mirrored signal's sum truncated where |z|^k < 1e-7, the anti-causal start its
// closed form).
void pole_row(float* s, int n, float z) {
  if (n < 2) return;
  const int h = horizon(n, z);
  float sum = s[0], zk = z;
  for (int k = 1; k < h; ++k, zk *= z) sum += zk * s[k];
  s[0] = sum;
  for (int k = 1; k < n; ++k) s[k] += z * s[k - 1];
  s[n - 1] = (z / (z * z - 1)) * (s[n - 1] + z * s[n - 2]);
  for (int k = n - 2; k >= 0; --k) s[k] = z * (s[k + 1] - s[k]);
}

// The same down the columns [j0, j1), a row at a time (vectorised across the columns).
void pole_columns(cv::Mat& c, float z, int j0, int j1) {
  const int rows = c.rows;
  if (rows < 2) return;
  const int h = horizon(rows, z);
  float* first = c.ptr<float>(0);
  float zk = z;
  for (int k = 1; k < h; ++k, zk *= z) {
    const float* row = c.ptr<float>(k);
#pragma omp simd
    for (int j = j0; j < j1; ++j) first[j] += zk * row[j];
  }
  for (int k = 1; k < rows; ++k) {
    float* row = c.ptr<float>(k);
    const float* prev = c.ptr<float>(k - 1);
#pragma omp simd
    for (int j = j0; j < j1; ++j) row[j] += z * prev[j];
  }
  float* last = c.ptr<float>(rows - 1);
  const float* before = c.ptr<float>(rows - 2);
  const float end = z / (z * z - 1);
  for (int j = j0; j < j1; ++j) last[j] = end * (last[j] + z * before[j]);
  for (int k = rows - 2; k >= 0; --k) {
    float* row = c.ptr<float>(k);
    const float* next = c.ptr<float>(k + 1);
#pragma omp simd
    for (int j = j0; j < j1; ++j) row[j] = z * (next[j] - row[j]);
  }
}

// B-spline weights of the samples at floor(x) - 1 ... floor(x) + 2 (cubic) or floor(x) - 2 ... floor(x) + 3
// (quintic) for t = x - floor(x).
inline void cubic_weights(float t, float w[4]) {
  const float t2 = t * t, t3 = t2 * t, u = 1 - t;
  w[0] = u * u * u * (1.0f / 6);
  w[1] = (3 * t3 - 6 * t2 + 4) * (1.0f / 6);
  w[2] = (-3 * t3 + 3 * t2 + 3 * t + 1) * (1.0f / 6);
  w[3] = t3 * (1.0f / 6);
}
inline void quintic_weights(float t, float w[6]) {
  const float t2 = t * t, t3 = t2 * t, t4 = t3 * t, t5 = t4 * t, u = 1 - t;
  const float u2 = u * u;
  w[0] = u2 * u2 * u * (1.0f / 120);
  w[1] = (26 - 50 * t + 20 * t2 + 20 * t3 - 20 * t4 + 5 * t5) * (1.0f / 120);
  w[2] = (66 - 60 * t2 + 30 * t4 - 10 * t5) * (1.0f / 120);
  w[3] = (26 + 50 * t + 20 * t2 - 20 * t3 - 20 * t4 + 10 * t5) * (1.0f / 120);
  w[4] = (1 + 5 * t + 10 * t2 + 10 * t3 + 5 * t4 - 5 * t5) * (1.0f / 120);
  w[5] = t5 * (1.0f / 120);
}

}  // namespace

cv::Mat bspline_coefficients(const cv::Mat& image, int degree, int threads) {
  if (image.type() != CV_32F || image.empty())
    throw std::invalid_argument("bspline_coefficients: expected a non-empty CV_32F image");
  const Poles p = poles(degree);
  if (threads <= 0) threads = omp_get_max_threads();
  // Single precision: the recursions are stable (|z| < 1), and their round-off (~1e-7 of the level) is far
  // below a 16-bit camera's quantisation.
  cv::Mat c = image.clone();
  const int rows = c.rows, cols = c.cols;
  constexpr int kBlock = 256;  // columns per task of the column pass
  const int blocks = (cols + kBlock - 1) / kBlock;
  for (int k = 0; k < p.count; ++k) {
    const auto z = static_cast<float>(p.z[k]);
#pragma omp parallel for num_threads(threads) schedule(static)
    for (int r = 0; r < rows; ++r) pole_row(c.ptr<float>(r), cols, z);
#pragma omp parallel for num_threads(threads) schedule(static)
    for (int b = 0; b < blocks; ++b) pole_columns(c, z, b * kBlock, std::min(cols, (b + 1) * kBlock));
  }
  cv::Mat padded;
  // Mirror (the prefilter's boundary condition: s[-k] = s[k]); the gain once per axis.
  cv::copyMakeBorder(c * (p.gain * p.gain), padded, kSplinePad, kSplinePad, kSplinePad, kSplinePad,
                     cv::BORDER_REFLECT_101);
  return padded;
}

float bspline_sample(const cv::Mat& c, double x, double y, int degree) {
  const int cols = c.cols - 2 * kSplinePad, rows = c.rows - 2 * kSplinePad;
  x = std::clamp(x, -1.0, static_cast<double>(cols));
  y = std::clamp(y, -1.0, static_cast<double>(rows));
  const double fx = std::floor(x), fy = std::floor(y);
  const float tx = static_cast<float>(x - fx), ty = static_cast<float>(y - fy);
  float v = 0;
  if (degree == 5) {
    float wx[6], wy[6];
    quintic_weights(tx, wx);
    quintic_weights(ty, wy);
    const int ix = static_cast<int>(fx) - 2 + kSplinePad, iy = static_cast<int>(fy) - 2 + kSplinePad;
    for (int r = 0; r < 6; ++r) {
      const float* q = c.ptr<float>(iy + r) + ix;
      v += wy[r] * (wx[0] * q[0] + wx[1] * q[1] + wx[2] * q[2] + wx[3] * q[3] + wx[4] * q[4] + wx[5] * q[5]);
    }
    return v;
  }
  float wx[4], wy[4];
  cubic_weights(tx, wx);
  cubic_weights(ty, wy);
  const int ix = static_cast<int>(fx) - 1 + kSplinePad, iy = static_cast<int>(fy) - 1 + kSplinePad;
  for (int r = 0; r < 4; ++r) {
    const float* q = c.ptr<float>(iy + r) + ix;
    v += wy[r] * (wx[0] * q[0] + wx[1] * q[1] + wx[2] * q[2] + wx[3] * q[3]);
  }
  return v;
}

namespace {
template <int kDegree>
void sample_block(const cv::Mat& c, const float* x, const float* y, int n, float* out) {
  constexpr int kTaps = kDegree + 1, kBlock = 64;
  constexpr int kBack = kDegree == 5 ? 2 : 1;  // taps before floor(x)
  const float hi_x = static_cast<float>(c.cols - 2 * kSplinePad),
              hi_y = static_cast<float>(c.rows - 2 * kSplinePad);
  alignas(64) float wx[kTaps][kBlock], wy[kTaps][kBlock];
  alignas(64) int ix[kBlock], iy[kBlock];
  for (int k0 = 0; k0 < n; k0 += kBlock) {
    const int m = std::min(kBlock, n - k0);
#pragma omp simd
    for (int k = 0; k < m; ++k) {
      const float px = std::min(std::max(x[k0 + k], -1.0f), hi_x),
                  py = std::min(std::max(y[k0 + k], -1.0f), hi_y);
      // floor for px >= -1: truncation of px + 8, less 8
      const int fx = static_cast<int>(px + 8.0f) - 8, fy = static_cast<int>(py + 8.0f) - 8;
      const float tx = px - static_cast<float>(fx), ty = py - static_cast<float>(fy);
      ix[k] = fx - kBack + kSplinePad, iy[k] = fy - kBack + kSplinePad;
      float a[kTaps], b[kTaps];
      if constexpr (kDegree == 5) {
        quintic_weights(tx, a);
        quintic_weights(ty, b);
      } else {
        cubic_weights(tx, a);
        cubic_weights(ty, b);
      }
      for (int q = 0; q < kTaps; ++q) wx[q][k] = a[q], wy[q][k] = b[q];
    }
    for (int k = 0; k < m; ++k) {
      float v = 0;
      for (int r = 0; r < kTaps; ++r) {
        const float* p = c.ptr<float>(iy[k] + r) + ix[k];
        float s = 0;
        for (int q = 0; q < kTaps; ++q) s += wx[q][k] * p[q];
        v += wy[r][k] * s;
      }
      out[k0 + k] = v;
    }
  }
}
}  // namespace

void bspline_sample(const cv::Mat& c, const float* x, const float* y, int n, float* out, int degree) {
  if (degree == 5)
    sample_block<5>(c, x, y, n, out);
  else if (degree == 3)
    sample_block<3>(c, x, y, n, out);
  else
    throw std::invalid_argument("B-spline interpolation: expected degree 3 or 5, got " +
                                std::to_string(degree));
}

}  // namespace rheobed::reconstruct
