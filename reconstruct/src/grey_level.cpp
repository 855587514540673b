#include "rheobed/reconstruct/grey_level.hpp"

#include "rheobed/reconstruct/frames.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "rheobed/base/constants.hpp"
#include "rheobed/base/least_squares.hpp"
#include "rheobed/base/stats.hpp"

namespace rheobed::reconstruct {
namespace {
using rheobed::base::kNaN;
// The departure below the clear-fluid line that marks the bed: 1 % (beads covering ~1.2 % of a row, where
// the truth of rendered frames puts the visible interface), or 6 sigma of the profile noise if larger.
constexpr double kInterfaceDarkening = 0.01;

// Row means of `image` over the usable pixels.
std::vector<double> row_means(const cv::Mat& image, const cv::Mat& mask) {
  std::vector<double> out(static_cast<std::size_t>(image.rows), kNaN);
  for (int r = 0; r < image.rows; ++r) {
    const float* p = image.ptr<float>(r);
    const unsigned char* m = mask.ptr<unsigned char>(r);
    double s = 0;
    int n = 0;
    for (int c = 0; c < image.cols; ++c)
      if (m[c]) s += static_cast<double>(p[c]), ++n;
    if (n > 0) out[static_cast<std::size_t>(r)] = s / n;
  }
  return out;
}

// y = a + b x (the laser fit's P_I = a + b y, DESIGN.md §4).
struct Line {
  double a = 0, b = 0;
};
Line weighted_line(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& w) {
  const base::LineFit f = base::weighted_line(x, y, w);
  return {f.intercept, f.slope};
}

}  // namespace

GreyLevels grey_levels(const std::vector<cv::Mat>& frames, int frames_per_burst, const cv::Mat& mask,
                       const Experiment& e) {
  FramesInMemory source(frames, frames_per_burst);
  return grey_levels(source, mask, e);
}

GreyLevels grey_levels(BurstSource& frames, const cv::Mat& mask, const Experiment& e) {
  GreyLevels g;
  const int rows = mask.rows;
  g.y.resize(static_cast<std::size_t>(rows));
  g.usable.resize(static_cast<std::size_t>(rows));
  for (int r = 0; r < rows; ++r) {
    g.y[static_cast<std::size_t>(r)] = e.y_of_row(r);
    g.usable[static_cast<std::size_t>(r)] = cv::countNonZero(mask.row(r));
  }
  for (int r = 0; r < rows; ++r)
    if (g.usable[static_cast<std::size_t>(r)] > 0) {
      if (g.first_row < 0) g.first_row = r;
      g.last_row = r;
    }
  // Rows are usable as one block between the walls; a mask hole that empties whole rows splits it, and we
  // keep the block from the top (the clear fluid and the interface are there).
  for (int r = g.first_row; r <= g.last_row; ++r)
    if (g.usable[static_cast<std::size_t>(r)] == 0) {
      g.last_row = r - 1;
      break;
    }
  const int bursts = frames.bursts(), frames_per_burst = frames.frames_per_burst();
  g.mean_image = cv::Mat::zeros(mask.size(), CV_32F);
  for (int b = 0; b < bursts; ++b) {
    const std::vector<cv::Mat>& burst = frames.burst(b);
    cv::Mat sum = cv::Mat::zeros(mask.size(), CV_32F);
    for (int k = 0; k < frames_per_burst; ++k) sum += burst[static_cast<std::size_t>(k)];
    g.mean_image += sum;
    sum /= static_cast<double>(frames_per_burst);
    g.burst.push_back(row_means(sum, mask));
  }
  g.mean_image /= static_cast<double>(bursts * frames_per_burst);
  g.mean = row_means(g.mean_image, mask);
  return g;
}

std::vector<double> smooth_rows(const std::vector<double>& v, int first, int last, double sigma) {
  std::vector<double> out(v.size(), kNaN);
  if (sigma <= 0) {
    for (int r = first; r <= last; ++r) out[static_cast<std::size_t>(r)] = v[static_cast<std::size_t>(r)];
    return out;
  }
  const int half = static_cast<int>(std::ceil(3 * sigma));
  std::vector<double> w(static_cast<std::size_t>(2 * half + 1));
  for (int k = -half; k <= half; ++k)
    w[static_cast<std::size_t>(k + half)] = std::exp(-0.5 * k * k / (sigma * sigma));
  for (int r = first; r <= last; ++r) {
    double s = 0, sw = 0;
    for (int k = std::max(-half, first - r); k <= std::min(half, last - r); ++k) {
      const double x = v[static_cast<std::size_t>(r + k)];
      if (!std::isfinite(x)) continue;
      s += w[static_cast<std::size_t>(k + half)] * x;
      sw += w[static_cast<std::size_t>(k + half)];
    }
    out[static_cast<std::size_t>(r)] = sw > 0 ? s / sw : kNaN;
  }
  return out;
}

InterfaceEstimate detect_interface(const std::vector<double>& profile, const GreyLevels& g,
                                   const Experiment& e, const std::string& source) {
  const double d = e.d_p_px();
  const int t = g.first_row, bottom = g.last_row;
  const int n = bottom - t + 1;
  const int top_len = static_cast<int>(std::max(10.0, std::round(0.75 * d)));
  const int gap = static_cast<int>(std::max(3.0, std::round(0.5 * d)));
  if (t < 0 || n < top_len + gap + 5)
    throw ExperimentError(source, "interface",
                          "a frame with at least " + std::to_string(top_len + gap + 5) +
                              " usable rows between the walls to find the interface");
  InterfaceEstimate est;
  est.smoothed = smooth_rows(profile, t, bottom, e.processing.interface_smoothing_d_p * d);
  const auto& s = est.smoothed;

  // Least squares over rows [t, last] from prefix sums of (row, s).
  std::vector<double> c0(static_cast<std::size_t>(n + 1)), c1 = c0, c2 = c0, c3 = c0;
  for (int i = 0; i < n; ++i) {
    const double x = i, y = s[static_cast<std::size_t>(t + i)];
    c0[i + 1] = c0[i] + 1, c1[i + 1] = c1[i] + x, c2[i + 1] = c2[i] + x * x, c3[i + 1] = c3[i] + x * y;
  }
  std::vector<double> cy(static_cast<std::size_t>(n + 1));
  for (int i = 0; i < n; ++i) cy[i + 1] = cy[i] + s[static_cast<std::size_t>(t + i)];
  auto fit = [&](int last) {  // rows t .. t + last
    const base::LineFit f =
        base::line_from_sums(c0[last + 1], c1[last + 1], cy[last + 1], c2[last + 1], c3[last + 1]);
    return Line{f.intercept, f.slope};
  };
  // The top segment must be clear fluid: smooth and bright.
  const Line top = fit(top_len - 1);
  double rr = 0;
  for (int i = 0; i < top_len; ++i) {
    const double line = top.a + top.b * i;
    rr += std::pow((s[static_cast<std::size_t>(t + i)] - line) / line, 2);
  }
  est.clear_fluid_noise = std::sqrt(rr / top_len);
  if (!(top.a > 0) || est.clear_fluid_noise > 0.015)
    throw ExperimentError(source, "interface",
                          "clear fluid below the top wall (the top " + std::to_string(top_len) +
                              " usable rows are not a smooth bright profile: the bed fills the frame?)");
  const double threshold = std::max(6 * est.clear_fluid_noise, kInterfaceDarkening);
  const int run = static_cast<int>(std::max(3.0, std::round(0.1 * d)));
  int count = 0, departure = -1;
  std::vector<double> rel(static_cast<std::size_t>(n), kNaN);  // [i] the departure below the line
  for (int i = top_len; i < n; ++i) {
    const Line l = fit(std::max(top_len - 1, i - gap));
    const double line = l.a + l.b * i;
    rel[static_cast<std::size_t>(i)] = (s[static_cast<std::size_t>(t + i)] - line) / line;
    count = rel[static_cast<std::size_t>(i)] < -threshold ? count + 1 : 0;
    if (count >= run) {
      departure = t + i - run + 1;
      break;
    }
  }
  if (departure < 0)
    throw ExperimentError(
        source, "interface",
        "a darker bed below the clear fluid (the grey-level profile follows the clear-fluid line "
        "down to the bottom of the usable rows: no bed in the frame?)");
  est.departure_row = departure;
  est.kink.assign(profile.size(), kNaN);
  for (int r = t + 1; r < bottom; ++r)
    est.kink[static_cast<std::size_t>(r)] =
        -(s[static_cast<std::size_t>(r - 1)] - 2 * s[static_cast<std::size_t>(r)] +
          s[static_cast<std::size_t>(r + 1)]);
  const int lo = std::max(t + 1, static_cast<int>(std::floor(departure - 0.25 * d)));
  const int hi = std::min(bottom - 1, static_cast<int>(std::ceil(departure + 0.1 * d)));
  // The largest local maximum of the change of slope in the window. A maximum at the window's edge that is
  // not a local one is the flank of a kink outside the window: a top layer pooled over bursts can have two
  // humps, a weak one at the onset and the layering's stronger one ~0.2 d_p below it, and the window's
  // lower edge on the second's flank read h_p 0.1 d_p low (run 12, seed 1004: docs/reconstruct.md "The
  // kink on the window's edge"). Without a local maximum in the window, the onset (below).
  auto k = [&](int r) { return est.kink[static_cast<std::size_t>(r)]; };
  int best = -1;
  for (int r = std::max(lo, t + 2); r <= std::min(hi, bottom - 2); ++r)
    if (k(r) >= k(r - 1) && k(r) > k(r + 1) && (best < 0 || k(r) > k(best))) best = r;
  double row = best;
  if (best < 0) {
    // No kink in the window: the change of slope rises through it to the layering's below (a broad plateau
    // from the onset down; run 12, seed 1005). h_p is then the other mark of the interface, the onset: the
    // row where the departure crosses the threshold, interpolated between the rows either side.
    const int i = departure - t;
    const double above = rel[static_cast<std::size_t>(i - 1)], below = rel[static_cast<std::size_t>(i)];
    row =
        departure - 1 + (std::isfinite(above) && above > below ? (above + threshold) / (above - below) : 1.0);
  } else {  // a local maximum, so in [t + 2, bottom - 2]: both neighbours exist
    const double km = k(best - 1), k0 = k(best), kp = k(best + 1);
    const double den = km - 2 * k0 + kp;
    if (den < 0) row += std::clamp(0.5 * (km - kp) / den, -0.5, 0.5);
  }
  est.row = row;
  est.h_p_m = e.y_of_row(row);
  return est;
}

LaserFit fit_clear_fluid(const std::vector<double>& profile, const GreyLevels& g, double y_from, double y_to,
                         const std::string& source) {
  std::vector<double> x, y;
  for (int r = g.first_row; r <= g.last_row && r >= 0; ++r) {
    const double yy = g.y[static_cast<std::size_t>(r)];
    const double p = profile[static_cast<std::size_t>(r)];
    if (yy >= y_from && yy <= y_to && std::isfinite(p)) x.push_back(yy), y.push_back(p);
  }
  if (x.size() < 8)
    throw ExperimentError(source, "clear fluid",
                          "at least 8 usable rows of clear fluid above h_p for the laser fit, found " +
                              std::to_string(x.size()) + " (bed too close to the top wall?)");
  std::vector<double> w(x.size(), 1.0), res(x.size());
  Line l = weighted_line(x, y, w);
  for (int it = 0; it < 20; ++it) {
    for (std::size_t i = 0; i < x.size(); ++i) res[i] = y[i] - (l.a + l.b * x[i]);
    std::vector<double> absr(res.size());
    std::transform(res.begin(), res.end(), absr.begin(), [](double v) { return std::abs(v); });
    const double sigma = std::max(1.4826 * base::median(absr), 1e-12);
    const double k = 1.345 * sigma;
    for (std::size_t i = 0; i < x.size(); ++i) w[i] = std::abs(res[i]) <= k ? 1.0 : k / std::abs(res[i]);
    const Line next = weighted_line(x, y, w);
    const bool done = std::abs(next.a - l.a) <= 1e-12 * std::abs(l.a) &&
                      std::abs(next.b - l.b) <= 1e-9 * std::abs(l.b) + 1e-12;
    l = next;
    if (done) break;
  }
  LaserFit f;
  f.a = l.a;
  f.b = l.b;
  f.rows = static_cast<int>(x.size());
  double ss = 0;
  for (std::size_t i = 0; i < x.size(); ++i) ss += std::pow(y[i] - f.at(x[i]), 2);
  f.rms = std::sqrt(ss / static_cast<double>(x.size()));
  if (!(f.a > 0))
    throw ExperimentError(source, "clear fluid",
                          "a positive clear-fluid grey level (P0l > 0) from the laser fit");
  return f;
}

Bins make_bins(double h_p, double height, double y_lo, double y_hi) {
  Bins b;
  b.height = height;
  const int k_lo = static_cast<int>(std::ceil((y_lo + 0.5 * height - h_p) / height - 1e-9));
  const int k_hi = static_cast<int>(std::floor((y_hi - 0.5 * height - h_p) / height + 1e-9));
  for (int k = k_lo; k <= k_hi; ++k) {
    if (k == 0) b.interface = b.y.size();
    b.y.push_back(h_p + k * height);
  }
  if (k_lo > 0 || k_hi < 0) b.interface = b.y.size();  // h_p not covered
  return b;
}

std::vector<double> bin_mean(const std::vector<double>& v, const std::vector<double>& row_y,
                             const Bins& bins) {
  std::vector<double> sum(bins.y.size(), 0.0), cnt(bins.y.size(), 0.0);
  if (bins.y.empty()) return {};
  const double lo = bins.y.front() - 0.5 * bins.height;
  for (std::size_t r = 0; r < v.size(); ++r) {
    if (!std::isfinite(v[r])) continue;
    const double k = std::floor((row_y[r] - lo) / bins.height);
    if (k < 0 || k >= static_cast<double>(bins.y.size())) continue;
    sum[static_cast<std::size_t>(k)] += v[r];
    cnt[static_cast<std::size_t>(k)] += 1;
  }
  for (std::size_t k = 0; k < sum.size(); ++k) sum[k] = cnt[k] > 0 ? sum[k] / cnt[k] : kNaN;
  return sum;
}

}  // namespace rheobed::reconstruct
