// The camera's roll: estimate and correction (tilt.hpp).
#include "rheobed/reconstruct/tilt.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "rheobed/base/constants.hpp"

namespace rheobed::reconstruct {
namespace {

using base::kNaN;

// profile at fractional row r (linear; NaN outside or next to a NaN).
double sample(const std::vector<double>& p, double r) {
  if (!(r >= 0) || r > static_cast<double>(p.size() - 1)) return kNaN;
  const auto i = static_cast<std::size_t>(std::floor(r));
  if (i + 1 >= p.size()) return p[i];
  const double f = r - static_cast<double>(i);
  return (1 - f) * p[i] + f * p[i + 1];
}

// Mismatch of strip(r + delta) against ref(r) over rows [lo, hi]: 1 - rho^2, rho their correlation, i.e.
// the least-squares misfit after the best gain and offset (a strip under a brighter part of the sheet, or
// seen through the camera's response at another level, has the same edge at another contrast). NaN rows left
// out; NaN when fewer than half of them remain.
double mismatch(const std::vector<double>& strip, const std::vector<double>& ref, int lo, int hi,
                double delta) {
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  int n = 0;
  for (int r = lo; r <= hi; ++r) {
    const double a = sample(strip, r + delta), b = ref[static_cast<std::size_t>(r)];
    if (!std::isfinite(a) || !std::isfinite(b)) continue;
    sa += a, sb += b, saa += a * a, sbb += b * b, sab += a * b;
    ++n;
  }
  if (2 * n < hi - lo + 1) return kNaN;
  const double va = saa - sa * sa / n, vb = sbb - sb * sb / n, cab = sab - sa * sb / n;
  if (!(va > 0 && vb > 0)) return kNaN;
  return 1 - cab * cab / (va * vb);
}

}  // namespace

TiltEstimate estimate_tilt(const cv::Mat& mean, const cv::Mat& mask, int row_lo, int row_hi, int strip_px) {
  CV_Assert(mean.type() == CV_32F && mask.type() == CV_8U && mean.size() == mask.size());
  TiltEstimate out;
  out.stderr_deg = std::numeric_limits<double>::infinity();
  const int H = mean.rows, W = mean.cols;
  // The largest shift a roll of 5 degrees gives at the outermost strip, plus a margin: the rows compared
  // are widened by it, so that they hold the edge of the first, unaligned reference.
  const double max_shift = 0.5 * W * std::tan(5 * std::numbers::pi / 180) + 2;
  row_lo = std::max(row_lo - static_cast<int>(std::ceil(max_shift)), 0);
  row_hi = std::min(row_hi + static_cast<int>(std::ceil(max_shift)), H - 1);
  if (row_hi - row_lo < 4 || strip_px < 2) return out;
  // The usable columns' span.
  int c_first = W, c_last = -1;
  for (int c = 0; c < W; ++c)
    if (cv::countNonZero(mask.col(c)) > 0) c_first = std::min(c_first, c), c_last = c;
  if (c_last < c_first) return out;
  const int strips = (c_last - c_first + 1) / strip_px;
  if (strips < 3) return out;
  std::vector<std::vector<double>> profile(static_cast<std::size_t>(strips));
  std::vector<double> centre(static_cast<std::size_t>(strips));
  for (int s = 0; s < strips; ++s) {
    const int c0 = c_first + s * strip_px;
    centre[s] = c0 + 0.5 * (strip_px - 1);
    std::vector<double>& p = profile[static_cast<std::size_t>(s)];
    p.assign(static_cast<std::size_t>(H), kNaN);
    for (int r = 0; r < H; ++r) {
      const float* v = mean.ptr<float>(r);
      const std::uint8_t* m = mask.ptr<std::uint8_t>(r);
      double sum = 0;
      int n = 0;
      for (int c = c0; c < c0 + strip_px; ++c)
        if (m[c]) sum += static_cast<double>(v[c]), ++n;
      if (2 * n >= strip_px) p[static_cast<std::size_t>(r)] = sum / n;
    }
  }
  const double c_mid = 0.5 * (W - 1);
  double slope = 0;  // rows per column: -tan(theta)
  std::vector<double> shift(static_cast<std::size_t>(strips), kNaN);
  for (int pass = 0; pass < 2; ++pass) {
    // The reference: the strips aligned by the current slope.
    std::vector<double> ref(static_cast<std::size_t>(H), kNaN);
    for (int r = 0; r < H; ++r) {
      double sum = 0;
      int n = 0;
      for (int s = 0; s < strips; ++s) {
        const double v = sample(profile[s], r + slope * (centre[s] - c_mid));
        if (std::isfinite(v)) sum += v, ++n;
      }
      if (2 * n >= strips) ref[static_cast<std::size_t>(r)] = sum / n;
    }
    for (int s = 0; s < strips; ++s) {
      double best = std::numeric_limits<double>::infinity(), at = kNaN;
      const double step = 0.25;
      for (double d = -max_shift; d <= max_shift; d += step) {
        const double m = mismatch(profile[s], ref, row_lo, row_hi, d);
        if (m < best) best = m, at = d;
      }
      if (!std::isfinite(at)) {
        shift[s] = kNaN;
        continue;
      }
      const double m0 = mismatch(profile[s], ref, row_lo, row_hi, at - step);
      const double m2 = mismatch(profile[s], ref, row_lo, row_hi, at + step);
      const double curv = m0 - 2 * best + m2;
      shift[s] = at + (std::isfinite(curv) && curv > 0 ? 0.5 * step * (m0 - m2) / curv : 0.0);
    }
    // Least-squares line through the finite shifts.
    double sx = 0, sy = 0, n = 0;
    for (int s = 0; s < strips; ++s)
      if (std::isfinite(shift[s])) sx += centre[s], sy += shift[s], n += 1;
    if (n < 3) return out;
    const double mx = sx / n, my = sy / n;
    double sxx = 0, sxy = 0;
    for (int s = 0; s < strips; ++s)
      if (std::isfinite(shift[s]))
        sxx += (centre[s] - mx) * (centre[s] - mx), sxy += (centre[s] - mx) * (shift[s] - my);
    slope = sxy / sxx;
    double res = 0;
    for (int s = 0; s < strips; ++s)
      if (std::isfinite(shift[s])) {
        const double e = shift[s] - my - slope * (centre[s] - mx);
        res += e * e;
      }
    out.strips = static_cast<int>(n);
    const double se_slope = n > 2 ? std::sqrt(res / (n - 2) / sxx) : std::numeric_limits<double>::infinity();
    out.stderr_deg = se_slope / (1 + slope * slope) * 180 / std::numbers::pi;
  }
  out.degrees = -std::atan(slope) * 180 / std::numbers::pi;
  return out;
}

cv::Matx23d untilt_map(double degrees, int rows, int cols) {
  const double t = degrees * std::numbers::pi / 180, c = std::cos(t), s = std::sin(t);
  const double c0 = 0.5 * (cols - 1), r0 = 0.5 * (rows - 1);
  // Output (column x, row y) of the level channel -> (x', y') in the tilted frame: the roll's rotation,
  // counterclockwise with y up: x' = c0 + c (x - c0) + s (y - r0), y' = r0 - s (x - c0) + c (y - r0).
  return {c, s, c0 - c * c0 - s * r0, -s, c, r0 + s * c0 - c * r0};
}

std::vector<cv::Mat> untilt_frames(const std::vector<cv::Mat>& frames, double degrees) {
  std::vector<cv::Mat> out;
  if (frames.empty()) return out;
  const int H = frames.front().rows, W = frames.front().cols;
  const cv::Matx23d M = untilt_map(degrees, H, W);
  out.resize(frames.size());
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < frames.size(); ++i) {
    cv::Mat f;
    frames[i].convertTo(f, CV_32F);
    cv::warpAffine(f, out[i], cv::Mat(M), f.size(), cv::INTER_CUBIC | cv::WARP_INVERSE_MAP,
                   cv::BORDER_REFLECT_101);
  }
  return out;
}

cv::Mat untilt_inside(double degrees, int H, int W) {
  const cv::Matx23d M = untilt_map(degrees, H, W);
  cv::Mat inside(H, W, CV_8U);
  for (int r = 0; r < H; ++r) {
    std::uint8_t* m = inside.ptr<std::uint8_t>(r);
    for (int c = 0; c < W; ++c) {
      const double x = M(0, 0) * c + M(0, 1) * r + M(0, 2), y = M(1, 0) * c + M(1, 1) * r + M(1, 2);
      m[c] = x >= 2 && x <= W - 3 && y >= 2 && y <= H - 3 ? 1 : 0;
    }
  }
  return inside;
}

}  // namespace rheobed::reconstruct
