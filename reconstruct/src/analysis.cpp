#include "rheobed/reconstruct/analysis.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <span>
#include <sstream>
#include <stdexcept>

#include "rheobed/base/constants.hpp"
#include "rheobed/base/least_squares.hpp"
#include "rheobed/base/stats.hpp"
#include "rheobed/reconstruct/piv.hpp"
#include "rheobed/reconstruct/tilt.hpp"
#include "rheobed/rheology/drag_coupled.hpp"
#include "rheobed/rheology/interpolation.hpp"
#include "rheobed/rheology/profile_io.hpp"
#include "rheobed/rheology/quantities.hpp"
#include "rheobed/rheology/two_phase.hpp"

namespace rheobed::reconstruct {
namespace {

using rheobed::base::kNaN;
using Clock = std::chrono::steady_clock;

double mean_of(const std::vector<double>& v) {
  double s = 0;
  int n = 0;
  for (double x : v)
    if (std::isfinite(x)) s += x, ++n;
  return n ? s / n : kNaN;
}

// Standard error of the mean of the finite values (NaN with fewer than two).
double stderr_of(const std::vector<double>& v) {
  const double m = mean_of(v);
  double s = 0;
  int n = 0;
  for (double x : v)
    if (std::isfinite(x)) s += (x - m) * (x - m), ++n;
  return n >= 2 ? std::sqrt(s / (n - 1) / n) : kNaN;
}

// 1-D normalised median test over the two neighbours on each side (in place on `valid`).
void median_test_1d(const std::vector<double>& x, std::vector<unsigned char>& valid, double threshold,
                    double eps) {
  // The two bins at each end are not judged: a one-sided neighbourhood of a steep profile (the top of the
  // bed, where u_p doubles within a bin) is no reference.
  std::vector<unsigned char> out = valid;
  std::vector<double> nb, scratch;
  for (std::size_t k = 2; k + 2 < x.size(); ++k) {
    if (!valid[k]) continue;
    nb.clear();
    for (int d = -2; d <= 2; ++d) {
      const long q = static_cast<long>(k) + d;
      if (d == 0 || q < 0 || q >= static_cast<long>(x.size()) || !valid[static_cast<std::size_t>(q)])
        continue;
      nb.push_back(x[static_cast<std::size_t>(q)]);
    }
    if (nb.size() < 2) continue;
    if (base::normalised_median_residual(x[k], nb, scratch, eps) > threshold) out[k] = 0;
  }
  valid = std::move(out);
}

// The PIV window height: as given, or the bin height rounded to an even number of pixels (>= 8).
int piv_window_height(const Experiment& e) {
  if (e.processing.piv_window_height_px > 0) return e.processing.piv_window_height_px;
  const double bin_px = e.processing.bin_d_p * e.d_p_px();
  return std::max(8, 2 * static_cast<int>(std::lround(0.5 * bin_px)));
}

// The median test cannot judge the bin on h_p (one-sided neighbourhood); the flow is driven from above,
// so u_p grows with y: a top bin slower than the bin below it is a failed estimate (the sparse texture of
// the top layer), rejected.
void top_bin_test(const std::vector<double>& x, std::vector<unsigned char>& valid) {
  const std::size_t n = x.size();
  if (n >= 2 && valid[n - 1] && valid[n - 2] && x[n - 1] < x[n - 2]) valid[n - 1] = 0;
}

struct VelocityProfile {
  std::vector<double> u, stderr_, valid, rejected;
  std::vector<int> lag;  // per bin: the frame lag of its pairs (1, or > 1 from processing.piv_max_lag)
  std::vector<double> top_bursts;  // per burst: its ensemble's value on h_p's bin (NaN if rejected)
};

// `excluded`: pixels no window may touch (processing.mask_image: a reflection, a scratch; the corners a
// rotation back from a roll fills from outside the frame), or empty.
VelocityProfile piv_profile(const Experiment& e, BurstSource& frames, const FrameSet& set, const Bins& bins,
                            int col0, int col1, const cv::Mat& excluded) {
  const Processing& p = e.processing;
  PivOptions o;
  o.window_width = p.piv_window_px;
  o.window_height = piv_window_height(e);
  o.overlap = p.piv_overlap;
  o.passes = p.piv_passes;
  o.outlier_threshold = p.outlier_threshold;
  o.outlier_epsilon = p.outlier_epsilon_px;
  o.unbias = true;  // bead images: see PivOptions
  o.subpixel_offset = true;
  if (p.piv_deform) {  // instantaneous mode (experiment.cpp checks it)
    o.deform = true;
    o.first_window_scale = 2;
  }
  const Piv piv(o);
  // The bin centred on h_p has beads only in its lower half: its windows cover just [h_p - bin/2, h_p]
  // (half the height, centred a quarter bin below h_p), so that clear fluid does not dilute the sparse
  // texture of the top layer.
  PivOptions o_top = o;
  o_top.window_height = std::max(8, 2 * static_cast<int>(std::lround(0.25 * bins.height / e.pixel_m())));
  const Piv piv_top(o_top);
  const std::size_t nb = bins.interface + 1;  // bins at and below h_p
  const double to_m_s = e.pixel_m() / e.frame_interval_s;
  VelocityProfile out;
  out.u.assign(bins.y.size(), kNaN), out.stderr_.assign(bins.y.size(), kNaN);
  out.valid.assign(bins.y.size(), 0), out.rejected.assign(bins.y.size(), 0);
  out.lag.assign(bins.y.size(), 1);
  std::vector<std::vector<double>> samples(nb);
  const int F = set.frames_per_burst;
  std::vector<double> pooled(nb, kNaN);
  if (p.piv_mode == PivMode::kEnsemble) {
    // The value of a bin is the ensemble over every pair of every burst (the most robust on the sparse
    // texture at the top of the bed); the per-burst ensembles give its standard error (spread between
    // bursts, which are independent bed configurations) and the valid/rejected counts.
    std::vector<double> rows(nb);
    for (std::size_t k = 0; k < nb; ++k) rows[k] = e.row_of_y(bins.y[k]);
    const double top_row = e.row_of_y(bins.y[nb - 1] - 0.25 * bins.height);
    // Pairs (k, k + lag) of bursts [b0, b1), a burst at a time (frames streamed).
    auto pairs = [&](int b0, int b1, int lag) -> Piv::PairChunks {
      return [&frames, b0, b1, lag, F](const Piv::PairChunk& visit) {
        for (int b = b0; b < b1; ++b) {
          const std::vector<cv::Mat>& burst = frames.burst(b);
          std::vector<const cv::Mat*> fa, fb;
          for (int k = 0; k + lag < F; ++k)
            fa.push_back(&burst[static_cast<std::size_t>(k)]),
                fb.push_back(&burst[static_cast<std::size_t>(k + lag)]);
          visit(fa, fb);
        }
      };
    };
    auto ensemble = [&](const Piv::PairChunks& chunks) {
      RowDisplacement d =
          piv.ensemble_rows(chunks, std::span<const double>(rows).first(nb - 1), col0, col1, &excluded);
      const RowDisplacement t =
          piv_top.ensemble_rows(chunks, std::span<const double>(&top_row, 1), col0, col1, &excluded);
      d.dx.push_back(t.dx[0]), d.dy.push_back(t.dy[0]), d.peak.push_back(t.peak[0]);
      d.peak_ratio.push_back(t.peak_ratio[0]), d.windows.push_back(t.windows[0]);
      d.converged.push_back(t.converged[0]);
      return d;
    };
    // The valid rows of an ensemble: a finite, strong, converged peak that passes the median and top-bin
    // tests. No peak-ratio test: bead images (tens of pixels) give broad peaks whose shoulder is the
    // "secondary" peak (ratio ~1.1-1.4 even when exact); the median test judges instead.
    auto validate = [&](const RowDisplacement& d) {
      std::vector<unsigned char> ok(nb, 0);
      for (std::size_t k = 0; k < nb; ++k)
        ok[k] = std::isfinite(d.dx[k]) && d.peak[k] > 0.05 && d.converged[k] ? 1 : 0;
      median_test_1d(d.dx, ok, o.outlier_threshold, o.outlier_epsilon);
      top_bin_test(d.dx, ok);
      return ok;
    };
    for (int b = 0; set.bursts >= 2 && b < set.bursts; ++b) {
      const RowDisplacement d = ensemble(pairs(b, b + 1, 1));
      const std::vector<unsigned char> ok = validate(d);
      out.top_bursts.push_back(ok[nb - 1] ? d.dx[nb - 1] * to_m_s : kNaN);
      for (std::size_t k = 0; k < nb; ++k) {
        if (d.windows[k] == 0) continue;  // the window leaves the image: no estimate at all
        if (ok[k])
          samples[k].push_back(d.dx[k] * to_m_s), out.valid[k] += 1;
        else
          out.rejected[k] += 1;
      }
    }
    const RowDisplacement d = ensemble(pairs(0, set.bursts, 1));
    const std::vector<unsigned char> ok = validate(d);
    for (std::size_t k = 0; k < nb; ++k) {
      pooled[k] = ok[k] ? d.dx[k] * to_m_s : kNaN;
      if (set.bursts < 2 && d.windows[k] > 0) (ok[k] ? out.valid[k] : out.rejected[k]) += 1;
    }
    if (set.bursts < 2) out.top_bursts.push_back(pooled[nb - 1]);

    // Multi-lag pairs (processing.piv_max_lag): a bin below the top one whose pooled displacement is under
    // piv_lag_target_px per frame is measured again on pairs (k, k + L) within each burst, L = the lag that
    // brings it to the target (at most piv_max_lag and frames_per_burst - 1), and divided by L: PIV's error
    // in pixels stays about the same, so a slow layer's velocity error falls by ~L. A lag-L estimate replaces
    // the lag-1 one where it is valid (a finite, strong, converged peak) and agrees with it within
    // kLagAgreementPx per frame; its per-burst ensembles give the bin's samples and counts instead.
    const int max_lag = std::min(p.piv_max_lag, F - 1);
    if (max_lag > 1) {
      constexpr double kLagAgreementPx = 0.1;
      std::map<int, std::vector<std::size_t>> by_lag;
      for (std::size_t k = 0; k + 1 < nb; ++k) {
        if (!ok[k]) continue;
        const double dx = std::max(std::abs(d.dx[k]), 1e-9);
        const int L = std::clamp(static_cast<int>(std::ceil(p.piv_lag_target_px / dx)), 1, max_lag);
        if (L > 1) by_lag[L].push_back(k);
      }
      for (const auto& [L, ks] : by_lag) {
        std::vector<double> rows_L;
        for (const std::size_t k : ks) rows_L.push_back(e.row_of_y(bins.y[k]));
        auto lagged = [&](int b0, int b1) {  // the lag-L ensemble over bursts [b0, b1)
          return piv.ensemble_rows(pairs(b0, b1, L), rows_L, col0, col1, &excluded);
        };
        auto good = [&](const RowDisplacement& r, std::size_t i, std::size_t k) {
          return std::isfinite(r.dx[i]) && r.peak[i] > 0.05 && r.converged[i] &&
                 std::abs(r.dx[i] / L - d.dx[k]) <= kLagAgreementPx;
        };
        const RowDisplacement all = lagged(0, set.bursts);
        for (std::size_t i = 0; i < ks.size(); ++i) {
          const std::size_t k = ks[i];
          if (!good(all, i, k)) continue;
          pooled[k] = all.dx[i] / L * to_m_s;
          out.lag[k] = L;
        }
        if (set.bursts < 2) continue;
        std::vector<RowDisplacement> per_burst;
        for (int b = 0; b < set.bursts; ++b) per_burst.push_back(lagged(b, b + 1));
        for (std::size_t i = 0; i < ks.size(); ++i) {
          const std::size_t k = ks[i];
          if (out.lag[k] != L) continue;
          samples[k].clear(), out.valid[k] = 0, out.rejected[k] = 0;
          for (const RowDisplacement& r : per_burst) {
            if (r.windows[i] == 0) continue;
            if (good(r, i, k))
              samples[k].push_back(r.dx[i] / L * to_m_s), out.valid[k] += 1;
            else
              out.rejected[k] += 1;
          }
        }
      }
    }
  } else {
    // processing.mask_image: a vector whose window, at the a-frame's (x - d/2) or the b-frame's (x + d/2)
    // position, touches a masked pixel is left out (counted as rejected), as the ensemble leaves such windows
    // out (the window about each end's centre, a pixel wider on each side).
    const ExcludedPixels blocked(excluded.empty() ? cv::Mat() : cv::Mat(excluded.colRange(col0, col1)));
    auto masked = [&](const VectorField& f, std::size_t q) {
      const double hw = 0.5 * o.window_width, hh = 0.5 * o.window_height;
      for (const double side : {-0.5, 0.5})
        if (blocked.touches(f.x[q] + side * f.u[q] - hw, f.y[q] + side * f.v[q] - hh, o.window_width + 1,
                            o.window_height + 1))
          return true;
      return false;
    };
    for (int b = 0; b < set.bursts; ++b) {
      std::vector<cv::Mat> burst;
      for (const cv::Mat& f : frames.burst(b)) burst.push_back(f.colRange(col0, col1));
      const auto fields = piv.sequence(burst);
      for (const auto& f : fields)
        for (std::size_t q = 0; q < f.u.size(); ++q) {
          const double y = e.y_of_row(f.y[q]);
          const double kk = std::round((y - bins.y.front()) / bins.height);
          if (kk < 0 || kk >= static_cast<double>(nb)) continue;
          const std::size_t k = static_cast<std::size_t>(kk);
          if (std::abs(y - bins.y[k]) > 0.5 * bins.height + 1e-12) continue;
          if (f.valid[q] && !masked(f, q))
            samples[k].push_back(f.u[q] * to_m_s), out.valid[k] += 1;
          else
            out.rejected[k] += 1;
        }
    }
  }
  for (std::size_t k = 0; k < nb; ++k) {
    out.u[k] = p.piv_mode == PivMode::kEnsemble && std::isfinite(pooled[k]) ? pooled[k] : mean_of(samples[k]);
    out.stderr_[k] = stderr_of(samples[k]);
  }
  return out;
}

}  // namespace

namespace {

// Prepared bursts kept in memory: the first ones stored, up to `bytes`, and the last one stored beyond that
// (valid until the next store).
class BurstCache {
 public:
  BurstCache(int bursts, double bytes) : budget_(bytes), kept_(static_cast<std::size_t>(bursts)) {}
  const std::vector<cv::Mat>* find(int b) const {
    const auto& k = kept_[static_cast<std::size_t>(b)];
    if (!k.empty()) return &k;
    return b == last_b_ ? &last_ : nullptr;
  }
  const std::vector<cv::Mat>& store(int b, std::vector<cv::Mat> f) {
    double bytes = 0;
    for (const auto& m : f) bytes += static_cast<double>(m.total() * m.elemSize());
    if (used_ + bytes <= budget_) {
      used_ += bytes;
      return kept_[static_cast<std::size_t>(b)] = std::move(f);
    }
    last_ = std::move(f);
    last_b_ = b;
    return last_;
  }
  void clear() {
    for (auto& k : kept_) k.clear();
    used_ = 0, last_b_ = -1, last_.clear();
  }

 private:
  double budget_, used_ = 0;
  std::vector<std::vector<cv::Mat>> kept_;
  std::vector<cv::Mat> last_;
  int last_b_ = -1;
};

// The analysis's view of the camera's frames, a BurstSource over the raw one: linearised
// (processing.camera_gamma, dark_level) and rotated back by the roll once it is known (set_tilt), a burst
// at a time on demand. Up to `cache_bytes` of prepared bursts are kept (the first ones asked for); the others
// are prepared again at every visit (from a FramesOnDisk source: read again). Frames already in memory that
// need no preparation are handed through.
class PreparedFrames : public BurstSource {
 public:
  PreparedFrames(BurstSource& raw, bool raw_in_memory, const Processing* linearise, int bit_depth,
                 cv::Mat flat_gain, double cache_bytes)
      : raw_(raw),
        in_memory_(raw_in_memory),
        linearise_(linearise),
        bit_depth_(bit_depth),
        gain_(std::move(flat_gain)),
        cache_(raw.bursts(), cache_bytes) {}
  int bursts() const override { return raw_.bursts(); }
  int frames_per_burst() const override { return raw_.frames_per_burst(); }
  // Rotate the frames back by a roll of `degrees` from now on (the cache is dropped).
  void set_tilt(double degrees) {
    tilt_ = degrees;
    cache_.clear();
  }
  const std::vector<cv::Mat>& burst(int b) override {
    if (in_memory_ && !linearise_ && gain_.empty() && tilt_ == 0) return raw_.burst(b);
    if (const auto* kept = cache_.find(b)) return *kept;
    std::vector<cv::Mat> f = raw_.burst(b);
    if (linearise_) f = linearise_frames(*linearise_, bit_depth_, f);
    if (!gain_.empty()) {
      std::vector<cv::Mat> flat(f.size());
      for (std::size_t k = 0; k < f.size(); ++k) cv::multiply(f[k], gain_, flat[k], 1.0, CV_32F);
      f = std::move(flat);
    }
    if (tilt_ != 0) f = untilt_frames(f, tilt_);
    return cache_.store(b, std::move(f));
  }

 private:
  BurstSource& raw_;
  bool in_memory_;
  const Processing* linearise_;
  int bit_depth_;
  cv::Mat gain_;  // the flat field's (empty: none)
  double tilt_ = 0;
  BurstCache cache_;
};

// processing.piv_segment: the prepared frames as PIV sees them, each divided by its burst's clear-fluid
// laser line (row by row) and passed through segment_ramp (analysis.hpp), a burst at a time. The ramp keeps
// the sub-pixel position of an edge that a hard threshold would lose to the pixel grid. A row where the
// fitted line gives no light (extrapolated to <= 0) is fluid. Up to `cache_bytes` of segmented bursts are
// kept besides the prepared ones (processing.frames_in_memory_mb bounds each: up to twice it in all).
class SegmentedFrames : public BurstSource {
 public:
  SegmentedFrames(BurstSource& source, const Experiment& e, const std::vector<LaserFit>& laser,
                  double threshold, double half_width, double cache_bytes)
      : source_(source),
        e_(e),
        laser_(laser),
        threshold_(static_cast<float>(threshold)),
        half_width_(static_cast<float>(half_width)),
        cache_(source.bursts(), cache_bytes) {}
  int bursts() const override { return source_.bursts(); }
  int frames_per_burst() const override { return source_.frames_per_burst(); }
  const std::vector<cv::Mat>& burst(int b) override {
    if (const auto* kept = cache_.find(b)) return *kept;
    const std::vector<cv::Mat>& f = source_.burst(b);
    const LaserFit& laser = laser_[static_cast<std::size_t>(b)];
    std::vector<cv::Mat> s(f.size());
    for (std::size_t k = 0; k < f.size(); ++k) {
      cv::Mat out(f[k].size(), CV_32F);
      for (int r = 0; r < f[k].rows; ++r) {
        const double level = laser.at(e_.y_of_row(r));
        float* o = out.ptr<float>(r);
        if (!(level > 0) || !std::isfinite(level)) {  // the laser line extrapolated to no light: no texture
          std::fill(o, o + f[k].cols, 1.0f);
          continue;
        }
        const auto inv = static_cast<float>(1 / level);
        const float* in = f[k].ptr<float>(r);
        for (int x = 0; x < f[k].cols; ++x) o[x] = segment_ramp(in[x] * inv, threshold_, half_width_);
      }
      s[k] = out;
    }
    return cache_.store(b, std::move(s));
  }

 private:
  BurstSource& source_;
  const Experiment& e_;
  const std::vector<LaserFit>& laser_;
  float threshold_, half_width_;
  BurstCache cache_;
};

// Otsu's threshold of values in [0, 1.5] (256 classes) with the two classes' means: the bed's normalised
// levels are bimodal, beads near their contrast level and fluid near 1.
// Values outside [0, 1.5] count in the end classes; non-finite ones are left out. separability: the
// between-class share of the variance (Otsu's eta; 2/pi for one Gaussian class).
struct Otsu {
  double threshold, dark, bright, separability;
};
std::optional<Otsu> otsu(const std::vector<float>& v) {
  constexpr int kBins = 256;
  constexpr double kTop = 1.5;
  std::array<double, kBins> n{};
  for (float x : v)
    if (std::isfinite(x))
      n[static_cast<std::size_t>(std::clamp(static_cast<double>(x) / kTop * kBins, 0.0, kBins - 1.0))] += 1;
  auto centre = [&](int i) { return (i + 0.5) * kTop / kBins; };
  double total = 0, sum = 0;
  for (int i = 0; i < kBins; ++i) total += n[i], sum += n[i] * centre(i);
  double w0 = 0, s0 = 0, best = -1;
  std::optional<Otsu> o;
  for (int i = 0; i + 1 < kBins; ++i) {
    w0 += n[i], s0 += n[i] * centre(i);
    const double w1 = total - w0;
    if (w0 == 0 || w1 == 0) continue;
    const double m0 = s0 / w0, m1 = (sum - s0) / w1;
    const double between = w0 * w1 * (m0 - m1) * (m0 - m1);
    if (between > best) best = between, o = {(i + 1) * kTop / kBins, m0, m1, 0};
  }
  if (o) {
    double var = 0;
    for (int i = 0; i < kBins; ++i) var += n[i] * std::pow(centre(i) - sum / total, 2);
    o->separability = best / (total * var);
  }
  return o;  // none: every value in one class
}

ImageAnalysis analyse(const Experiment& e, BurstSource& raw, bool raw_in_memory, FrameSet set,
                      const std::string& source, double cache_bytes) {
  const auto t0 = Clock::now();
  const Processing& p = e.processing;
  // The camera: linear levels (processing.camera_gamma, dark_level).
  const bool linear = p.dark_level != 0 || p.camera_gamma != 1;
  if (linear && set.bit_depth != 8 && set.bit_depth != 16)
    throw ExperimentError(source, "frames",
                          "a bit depth of 8 or 16 to undo processing.camera_gamma and dark_level");
  const cv::Mat& first_frame = raw.burst(0).front();
  set.rows = first_frame.rows, set.cols = first_frame.cols;
  set.bursts = raw.bursts();
  ImageAnalysis a;
  a.frames = set;
  cv::Mat mask = usable_mask(e, set.rows, set.cols);
  if (p.flat_field_image && set.bit_depth != 8 && set.bit_depth != 16)
    throw ExperimentError(source, "frames", "a bit depth of 8 or 16 to use processing.flat_field_image");
  PreparedFrames frames(raw, raw_in_memory, linear ? &p : nullptr, set.bit_depth,
                        flat_field_gain(e, set.rows, set.cols, set.bit_depth, mask), cache_bytes);
  cv::Mat excluded = mask_image_exclusion(e, set.rows, set.cols);
  const double d = e.particle_diameter_m;

  // The camera's roll (tilt.hpp): given, or estimated from the mean image over a straight edge, in strips
  // one d_p wide: the top wall's, when it lies in the frame (the channel's own level, sharp), else the
  // interface's (1 d_p of clear fluid above a first detection to 1.5 d_p of bed below it; the sparse top
  // layer makes it the noisier: docs/reconstruct.md). The frames are rotated back by it when it reaches
  // processing.tilt_correct_above_deg; the pixels whose source lies outside the frame (filled by
  // reflection) leave the grey levels but not the PIV windows: excluding them costs each row of the
  // frame's upper and lower parts a window at each side, which measured worse (u_p RMS 8.5 % against 6.0 %
  // at -1.5 degrees, seed 108; a few reflected pixels at a window's edge barely move its peak).
  if (p.tilt_deg) {
    a.tilt_deg = *p.tilt_deg;
  } else {
    const int strip = std::max(16, static_cast<int>(std::lround(e.d_p_px())));
    const double wall_row = e.row_of_y(e.channel_height_m);
    const GreyLevels first = grey_levels(frames, mask, e);
    TiltEstimate t;
    if (wall_row >= 2 && wall_row <= set.rows - 3) {
      // The wall's rows are not usable pixels: every column the roi and the mask image keep.
      cv::Mat columns = cv::Mat::zeros(set.rows, set.cols, CV_8U);
      const int c0 = p.roi_columns ? (*p.roi_columns)[0] : 0;
      const int c1 = p.roi_columns ? std::min((*p.roi_columns)[1], set.cols) : set.cols;
      columns.colRange(c0, c1).setTo(1);
      if (!excluded.empty()) columns.setTo(0, excluded);
      const int r = static_cast<int>(std::lround(wall_row));
      t = estimate_tilt(first.mean_image, columns, r - 3, r + 3, strip);
      a.tilt_from_wall = true;
    } else {
      const double h0 =
          p.bed_height_m ? *p.bed_height_m : detect_interface(first.mean, first, e, source).h_p_m;
      const double row = e.row_of_y(h0), d_px = e.d_p_px();
      t = estimate_tilt(first.mean_image, mask, static_cast<int>(std::floor(row - d_px)),
                        static_cast<int>(std::ceil(row + 1.5 * d_px)), strip);
    }
    a.tilt_deg = t.degrees;
    a.tilt_stderr_deg = t.stderr_deg;
    a.tilt_estimated = true;
  }
  // An estimate is applied only when it is also 3 standard errors from 0 (the interface's edge, with its
  // sparse top beads, can give a roll of a few degrees +- as much).
  if (a.tilt_deg != 0 && std::abs(a.tilt_deg) >= p.tilt_correct_above_deg &&
      std::abs(a.tilt_deg) >= 3 * a.tilt_stderr_deg) {
    const cv::Mat inside = untilt_inside(a.tilt_deg, set.rows, set.cols);
    // processing.mask_image is in the camera's frame: it turns with the frames.
    cv::Mat moved = cv::Mat::zeros(set.rows, set.cols, CV_8U);
    if (!excluded.empty())
      cv::warpAffine(excluded, moved, cv::Mat(untilt_map(a.tilt_deg, set.rows, set.cols)), moved.size(),
                     cv::INTER_NEAREST | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT, cv::Scalar(0));
    Experiment walls = e;  // the walls and roi_columns are level in the rotated frames
    walls.processing.mask_image.reset();
    mask = usable_mask(walls, set.rows, set.cols);
    mask.setTo(0, moved);
    mask.setTo(0, inside == 0);
    excluded = moved;
    a.tilt_corrected = true;
  }
  if (a.tilt_corrected) frames.set_tilt(a.tilt_deg);
  a.grey = grey_levels(frames, mask, e);

  // Interface: from the all-frame profile; the spread of per-burst detections gives its standard error.
  if (p.bed_height_m) {
    a.h_p = *p.bed_height_m;
    a.interface_given = true;
  } else {
    a.interface = detect_interface(a.grey.mean, a.grey, e, source);
    a.h_p = a.interface.h_p_m;
    a.h_p_definition = std::abs(e.y_of_row(a.interface.departure_row) - a.h_p);
    for (const auto& burst : a.grey.burst) {
      try {
        a.h_p_bursts.push_back(detect_interface(burst, a.grey, e, source).h_p_m);
      } catch (const ExperimentError&) {
        a.h_p_bursts.push_back(kNaN);  // a burst too noisy on its own: it still counts in the mean profile
      }
    }
    a.h_p_stderr = stderr_of(a.h_p_bursts);
    if (!std::isfinite(a.h_p_stderr)) a.h_p_stderr = 0;
  }
  const double y_top = a.grey.y[static_cast<std::size_t>(a.grey.first_row)];
  const double y_bottom = a.grey.y[static_cast<std::size_t>(a.grey.last_row)];
  if (!(a.h_p > y_bottom && a.h_p < y_top))
    throw ExperimentError(source, p.bed_height_m ? "processing.bed_height_m" : "interface",
                          "an interface inside the usable rows of the frames");

  // Laser fit per burst over the clear fluid, then A = P_I / (a + b y) per row and burst.
  std::vector<std::vector<double>> A_burst;
  for (const auto& burst : a.grey.burst) {
    a.laser.push_back(fit_clear_fluid(burst, a.grey, a.h_p + p.clear_fluid_margin_d_p * d, y_top, source));
    std::vector<double> A(burst.size(), kNaN);
    for (std::size_t r = 0; r < burst.size(); ++r)
      if (std::isfinite(burst[r])) A[r] = burst[r] / a.laser.back().at(a.grey.y[r]);
    A_burst.push_back(std::move(A));
  }
  a.A_row.assign(a.grey.y.size(), kNaN);
  for (std::size_t r = 0; r < a.A_row.size(); ++r) {
    std::vector<double> v;
    for (const auto& A : A_burst) v.push_back(A[r]);
    a.A_row[r] = mean_of(v);
  }

  // Bins: centred on h_p, wholly inside the usable rows and, for PIV, inside the frame by half a window.
  const int wh = piv_window_height(e);
  const double half_window_m = 0.5 * wh * e.pixel_m();
  const double lo = std::max(y_bottom, e.y_of_row(set.rows - 1) + half_window_m);
  a.bins = make_bins(a.h_p, p.bin_d_p * d, lo, y_top);
  if (a.bins.interface >= a.bins.y.size() || a.bins.interface < 3)
    throw ExperimentError(
        source, "frames",
        "at least 3 bins of bed below h_p inside the frame (the frame ends too close below the interface)");
  const std::size_t nbins = a.bins.y.size();
  a.A = bin_mean(a.A_row, a.grey.y, a.bins);

  // PIV within the usable columns.
  int col0 = 0, col1 = set.cols;
  if (p.roi_columns) col0 = (*p.roi_columns)[0], col1 = std::min((*p.roi_columns)[1], set.cols);
  std::optional<SegmentedFrames> segmented;
  if (p.piv_segment) {
    // Otsu's threshold of the first frame's normalised levels in the bed (from the lowest usable row to
    // 1 d_p below h_p, where beads and pores both fill the rows), within the usable mask.
    const std::vector<cv::Mat>& f0 = frames.burst(0);
    std::vector<float> levels;
    for (std::size_t r = static_cast<std::size_t>(a.grey.first_row);
         r <= static_cast<std::size_t>(a.grey.last_row); ++r) {
      const double y = a.grey.y[r];
      if (!(y <= a.h_p - d)) continue;
      const double level = a.laser.front().at(y);
      const float* row = f0.front().ptr<float>(static_cast<int>(r));
      const unsigned char* usable = mask.ptr<unsigned char>(static_cast<int>(r));
      for (int c = col0; c < col1; ++c)
        if (usable[c]) levels.push_back(static_cast<float>(static_cast<double>(row[c]) / level));
    }
    if (levels.empty())
      throw ExperimentError(source, "processing.piv_segment", "usable rows of bed more than 1 d_p below h_p");
    // A split must explain more of the variance than one Gaussian class's 2/pi = 0.637, or the ramp would
    // cut the noise of a bed without beads in view. Measured: 0.93 (thin sheet, both presets), 0.75-0.78
    // (a sheet 0.5 d_p thick, with every optic).
    constexpr double kMinSeparability = 0.68;
    const std::optional<Otsu> split = otsu(levels);
    if (!split || split->separability < kMinSeparability)
      throw ExperimentError(source, "processing.piv_segment",
                            "bed rows with two distinct levels, beads and fluid, over the laser line (Otsu's "
                            "separability >= 0.68)");
    const Otsu& t = *split;
    a.segment_threshold = t.threshold, a.segment_dark = t.dark, a.segment_separability = t.separability;
    segmented.emplace(frames, e, a.laser, t.threshold, p.piv_segment_ramp * (t.bright - t.dark), cache_bytes);
  }
  const VelocityProfile v = piv_profile(e, segmented ? static_cast<BurstSource&>(*segmented) : frames, set,
                                        a.bins, col0, col1, excluded);
  a.u_p = v.u, a.u_p_stderr = v.stderr_;
  a.u_p_valid.assign(v.valid.begin(), v.valid.end());
  a.u_p_rejected.assign(v.rejected.begin(), v.rejected.end());
  a.u_p_lag = v.lag;
  a.u_p_in_bursts = v.top_bursts;
  const std::size_t top = a.bins.interface;
  a.u_p_in = a.u_p[top];
  if (!std::isfinite(a.u_p_in)) {
    // No valid estimate on h_p: linear extrapolation from the two highest valid bins below (the paper
    // interpolates the profile linearly to h_p), flagged in the summary.
    std::vector<std::size_t> below;
    for (std::size_t k = top; k-- > 0 && below.size() < 2;)
      if (std::isfinite(a.u_p[k])) below.push_back(k);
    if (below.size() == 2) {
      const std::size_t k1 = below[0], k2 = below[1];
      a.u_p_in = a.u_p[k1] + (a.u_p[k1] - a.u_p[k2]) * (a.h_p - a.bins.y[k1]) / (a.bins.y[k1] - a.bins.y[k2]);
      a.u_p_in_extrapolated = true;
    }
  }
  if (!std::isfinite(a.u_p_in) || !(a.u_p_in > 0))
    throw ExperimentError(source, "u_p",
                          "a positive particle velocity at the interface from PIV (no valid estimate on h_p "
                          "nor two below it to "
                          "extrapolate from: too little texture at the top of the bed; average more bursts)");

  // h_c: where u_p falls below h_c_fraction u_p,in (linear between bins), searching down from h_p.
  a.h_c = a.bins.y.front();
  a.h_c_reached = false;
  const double target = p.h_c_fraction * a.u_p_in;
  std::size_t above = top;
  for (std::size_t k = top; k-- > 0;) {
    if (!std::isfinite(a.u_p[k])) continue;
    if (a.u_p[k] < target) {
      const double ua = a.u_p[above], ub = a.u_p[k];
      const double f = ua > ub ? (ua - target) / (ua - ub) : 0.0;
      a.h_c = a.bins.y[above] + f * (a.bins.y[k] - a.bins.y[above]);
      a.h_c_reached = true;
      break;
    }
    above = k;
  }
  // h_s: from h_c down, the first bin whose |u_p| is under the noise floor processing.static_u_px. (Tried:
  // the larger of that and 3 standard errors between bursts; with 4 bursts a creeping bin's spread can
  // exceed its mean, and the bundled run 1 then put h_s 1.5 d_p too high.)
  const double floor_m_s = p.static_u_px * e.pixel_m() / e.frame_interval_s;
  a.h_s = a.bins.y.front();
  a.h_s_found = false;
  if (p.observation_s) {
    // The strain over the observation, from the deepest bin up (processing.observation_s): a bin is static
    // while |du_p/dy| T < static_strain, du_p/dy the profile's finite differences (rheology::shear_rate); a
    // bin without a valid u_p, or a neighbour without one, has no rate and ends the static bed. Bins centred
    // within 1 d_p of the bottom wall are the layer on the floor (a DNS bed's fixed spheres), whose PIV
    // reads the wall's rows, not the bed's strain: the search starts above them. (Measured on the reduced
    // DNS bed's frames, docs/closed-loop.md: with h_p 0.26 mm higher than before 2026-12-25 the bins moved
    // and the lowest, at 0.64 mm, read 0.047 px per frame against 0.003 above it; its strain 1.1 % ended the
    // static bed at the floor and h_s was lost.)
    const std::vector<double> rate = rheology::shear_rate(std::span(a.bins.y).first(top + 1),
                                                          std::span<const double>(a.u_p).first(top + 1));
    std::size_t first = 0;
    while (first + 1 < top && a.bins.y[first] < d) ++first;
    for (std::size_t k = first; k + 1 < top && a.bins.y[k] <= a.h_c; ++k) {
      if (!std::isfinite(a.u_p[k]) || !(std::abs(rate[k]) * *p.observation_s < p.static_strain)) break;
      a.h_s = a.bins.y[k];
      a.h_s_found = true;
    }
  } else {
    for (std::size_t k = top; k-- > 0;) {
      if (a.bins.y[k] > a.h_c || !std::isfinite(a.u_p[k])) continue;
      if (std::abs(a.u_p[k]) < floor_m_s) {
        a.h_s = a.bins.y[k];
        a.h_s_found = true;
        break;
      }
    }
  }
  // A_c: mean of A over [h_s - a_c_depth d_p, h_s] (the static bed), or below h_c when none is in view.
  // A static bed whose window the frames cut by more than a quarter of its depth (h_s within 1.5 d_p of the
  // floor, or a mask) is mostly the layer at the wall, whose coverage is not the bed's at phi_c: A_c then
  // comes from below h_c too (a_c_static_bed = 0). Measured on frames rendered from DNS beds
  // (docs/closed-loop.md): the reduced bed with 4 bursts read its floor's bin static, the window was cut to
  // 0.10-0.74 mm and A_c = 0.81 against 0.53 in the bed (phi 0.9 too high); the narrowed bed's windows were
  // cut to 0.19-1.2 mm (A_c 0.74-0.76 against 0.52-0.57 below h_c; phi +0.54 at J < 0.01, +0.02 now).
  const double depth = p.a_c_depth_d_p * d;
  auto in_window = [&](std::size_t r, double top_y) {
    return a.grey.y[r] >= top_y - depth && a.grey.y[r] <= top_y;
  };
  // The window's usable rows' A, and their span in a.a_c_bottom, a.a_c_top (fmin/fmax skip the NaN start).
  auto window = [&](double top_y) {
    std::vector<double> rows;
    a.a_c_bottom = kNaN, a.a_c_top = kNaN;
    for (std::size_t r = 0; r < a.A_row.size(); ++r)
      if (in_window(r, top_y) && std::isfinite(a.A_row[r])) {
        rows.push_back(a.A_row[r]);
        a.a_c_bottom = std::fmin(a.a_c_bottom, a.grey.y[r]);
        a.a_c_top = std::fmax(a.a_c_top, a.grey.y[r]);
      }
    return rows;
  };
  // Below h_c the window stays clear of the bottom wall's layer (y < 1.5 d_p above y = 0, the wall: the
  // fixed spheres and the wall's ordering, whose coverage is not the bed's): shifted up to start there.
  // Measured on the narrowed DNS bed's Re33 (docs/closed-loop.md), which creeps to the floor with h_c at
  // 2.3 mm: the window [0.3, 2.3] mm gave phi 0.09-0.13 too high above J = 0.01.
  const double wall_layer = 1.5 * d;
  auto below_h_c = [&] { return std::max(a.h_c, wall_layer + depth); };
  double a_c_top = a.h_s_found ? a.h_s : below_h_c();
  std::vector<double> ac = window(a_c_top);
  a.a_c_static = a.h_s_found;
  if (a.h_s_found && !(a.a_c_bottom <= a_c_top - 0.75 * depth)) {
    a_c_top = below_h_c();
    ac = window(a_c_top);
    a.a_c_static = false;
  }
  const double rows_expected = p.a_c_depth_d_p * e.d_p_px();
  if (static_cast<double>(ac.size()) < 0.25 * rows_expected)
    throw ExperimentError(
        source, "frames",
        "usable rows down to processing.a_c_depth_d_p particle diameters below h_s (or h_c) "
        "for A_c "
        "(found " +
            std::to_string(ac.size()) + " rows)");
  a.A_c = mean_of(ac);
  {  // its standard error from the bursts' own A_c over the same rows
    std::vector<double> per_burst;
    for (const auto& A : A_burst) {
      std::vector<double> rows;
      for (std::size_t r = 0; r < A.size(); ++r)
        if (in_window(r, a_c_top) && std::isfinite(A[r])) rows.push_back(A[r]);
      if (!rows.empty()) per_burst.push_back(mean_of(rows));
    }
    a.A_c_stderr = per_burst.size() >= 2 ? stderr_of(per_burst) : 0.0;
  }
  if (!(a.A_c < 0.999))
    throw ExperimentError(
        source, "A_c", "a bed darker than the clear fluid (A_c < 1), found A_c = " + std::to_string(a.A_c));

  // phi per bin; its standard error from the spread between bursts.
  a.phi.assign(nbins, kNaN), a.phi_stderr.assign(nbins, kNaN);
  std::vector<std::vector<double>> phi_b;
  for (const auto& A : A_burst) phi_b.push_back(bin_mean(A, a.grey.y, a.bins));
  for (std::size_t k = 0; k < nbins; ++k) {
    a.phi[k] = e.phi_c * (a.A[k] - 1) / (a.A_c - 1);
    std::vector<double> s;
    for (const auto& pb : phi_b) s.push_back(e.phi_c * (pb[k] - 1) / (a.A_c - 1));
    a.phi_stderr[k] = stderr_of(s);
  }
  a.phi_in = a.phi[top];
  a.seconds_compute = std::chrono::duration<double>(Clock::now() - t0).count();
  return a;
}

}  // namespace

ImageAnalysis analyse_frames(const Experiment& e, const std::vector<cv::Mat>& raw_frames, FrameSet set,
                             const std::string& source) {
  if (raw_frames.empty()) throw ExperimentError(source, "frames", "at least one burst of frames");
  if (set.frames_per_burst <= 0) set.frames_per_burst = e.processing.frames_per_average;
  if (static_cast<int>(raw_frames.size()) / set.frames_per_burst < 1)
    throw ExperimentError(
        source, "frames",
        "at least processing.frames_per_average = " + std::to_string(set.frames_per_burst) + " frames");
  FramesInMemory memory(raw_frames, set.frames_per_burst);
  return analyse(e, memory, true, set, source, HUGE_VAL);  // in memory already: prepare each burst once
}

ImageAnalysis analyse_frames(const Experiment& e, const std::filesystem::path& dir) {
  FrameSet set = list_frames(dir, e.processing.frames_per_average, reference_images(e));
  set.full_scale = e.processing.sensor_full_scale;
  FramesOnDisk disk(set);  // reads and checks the first burst
  ImageAnalysis a = analyse(e, disk, false, set, dir.string(), e.processing.frames_in_memory_mb * 1e6);
  a.seconds_io = disk.seconds_io();
  a.frames_decoded = disk.reads();
  // Frames are checked as they are read: a run that fits in memory is read once, and every frame is read
  // at least once by the grey levels, so a bad frame is always found.
  return a;
}

namespace {

// Least-squares parabola u = c0 + c1 y + c2 y^2 through the measured clear-fluid points above h_p.
std::array<double, 3> fit_parabola(const std::vector<double>& y, const std::vector<double>& u,
                                   const std::string& file) {
  if (y.size() < 4) throw ExperimentError(file, "u_f_m_s", "at least 4 measured points above h_p");
  const std::vector<double> c = base::polynomial_fit(y, u, 2);
  return {c[0], c[1], c[2]};
}

}  // namespace

rheology::FluidReconstruction reconstruct_fluid_of_model(const Experiment& e, std::span<const double> y,
                                                         std::span<const double> phi,
                                                         std::span<const double> u_p,
                                                         const rheology::ChannelFlow& channel,
                                                         rheology::DragCoupledFluid* drag_out) {
  if (e.processing.fluid_model != FluidModel::kDragCoupled)
    return rheology::reconstruct_fluid(y, phi, u_p, channel);
  // The drag needs 0 <= phi < 1: an image's phi can stray below 0 by noise in the top bin, and a random
  // packing never exceeds 0.74, so the solve sees phi clamped to [0, 0.74].
  std::vector<double> f(phi.begin(), phi.end());
  for (double& v : f) v = std::clamp(v, 0.0, 0.74);
  rheology::DragCoupledFluid dc;
  try {
    dc = rheology::reconstruct_fluid_drag_coupled(y, f, u_p, channel,
                                                  {e.particle_diameter_m, e.processing.drag_cells_per_d_p});
  } catch (const std::invalid_argument& ex) {  // frames whose deepest bin shows no bed, say
    throw ExperimentError("frames", "processing.fluid_model",
                          std::string("a profile the drag-coupled fluid can be solved on (") + ex.what() +
                              "); or fluid_model = \"couette-poiseuille\"");
  }
  rheology::FluidReconstruction r = dc.reconstruction;
  if (drag_out) *drag_out = std::move(dc);
  return r;
}

rheology::Profile build_profile(const Experiment& e, const ImageAnalysis& a) {
  namespace rh = rheobed::rheology;
  const Processing& p = e.processing;
  const std::size_t n = a.bins.y.size(), top = a.bins.interface;
  const std::vector<double> y_bed(a.bins.y.begin(), a.bins.y.begin() + static_cast<std::ptrdiff_t>(top + 1));
  std::vector<double> phi_bed(a.phi.begin(), a.phi.begin() + static_cast<std::ptrdiff_t>(top + 1));
  std::vector<double> u_bed(a.u_p.begin(), a.u_p.begin() + static_cast<std::ptrdiff_t>(top + 1));
  u_bed[top] = a.u_p_in;  // measured, or extrapolated when the bin on h_p has no valid estimate
  // Bins without a valid PIV estimate inside the bed: interpolate linearly from their neighbours (the
  // immobile bed below h_c carries u_p ~ 0 either way); the count is reported.
  int filled = 0;
  for (std::size_t k = 0; k <= top; ++k) {
    if (std::isfinite(u_bed[k])) continue;
    std::size_t lo = k, hi = k;
    while (lo > 0 && !std::isfinite(u_bed[lo])) --lo;
    while (hi < top && !std::isfinite(u_bed[hi])) ++hi;
    const bool lo_ok = std::isfinite(u_bed[lo]), hi_ok = std::isfinite(u_bed[hi]);
    if (lo_ok && hi_ok)
      u_bed[k] = u_bed[lo] + (u_bed[hi] - u_bed[lo]) * (y_bed[k] - y_bed[lo]) / (y_bed[hi] - y_bed[lo]);
    else
      u_bed[k] = lo_ok ? u_bed[lo] : u_bed[hi];
    ++filled;
  }
  for (double& f : phi_bed)
    if (!std::isfinite(f)) f = 0;  // cannot happen for bins inside the usable rows; kept finite for p_p

  const double q_exp = e.flow_rate_m3_s / e.channel_width_m;
  // The fluid reconstruction for h_p = h, u_p,in = u_in and every phi scaled by phi_scale (the main path:
  // the measured values and 1; the error propagation below perturbs them), with the side-wall correction
  // when asked: the duct carries side_wall_flux_factor of the 2-D flux at the same G, so the 2-D-equivalent
  // clear-fluid flux is q_f / factor (DESIGN.md §4). G_2d_out: G before that correction.
  // With the drag-coupled fluid the same steps solve Brinkman's equation instead (drag_out: its solution);
  // the side-wall correction then scales its clear-fluid flux the same way, at its u_f(h_p).
  const bool drag_coupled = p.fluid_model == FluidModel::kDragCoupled;
  auto reconstruct_at = [&](double h, double u_in, double phi_scale, double* G_2d_out = nullptr,
                            rh::DragCoupledFluid* drag_out = nullptr) {
    std::vector<double> u = u_bed, f = phi_bed;
    u[top] = u_in;
    for (double& v : f) v *= phi_scale;
    rh::FluidReconstruction r = reconstruct_fluid_of_model(
        e, y_bed, f, u, {h, e.channel_height_m, q_exp, e.fluid_viscosity_pa_s}, drag_out);
    if (G_2d_out) *G_2d_out = r.flow.pressure_gradient;
    if (p.side_wall_correction) {
      r.flow = rh::CouettePoiseuille::from_flux(
          r.clear_fluid_flux / rh::side_wall_flux_factor(e.channel_height_m - h, e.channel_width_m),
          r.interface_velocity, h, e.channel_height_m, e.fluid_viscosity_pa_s);
      r.interface_stress = r.flow.interface_stress();
    }
    return r;
  };
  double G_2d = 0;
  rh::DragCoupledFluid drag_fluid;
  const rh::FluidReconstruction rec = reconstruct_at(a.h_p, a.u_p_in, 1.0, &G_2d, &drag_fluid);
  const double h_f = e.channel_height_m - a.h_p;
  const double side_factor = p.side_wall_correction ? rh::side_wall_flux_factor(h_f, e.channel_width_m) : 1.0;
  double G = rec.flow.pressure_gradient, tau_f = rec.interface_stress;
  bool measured_fluid = false;
  std::array<double, 3> parabola{};
  if (e.velocity_profile) {
    const std::string file = e.velocity_profile->string();
    rh::ValidationOptions vo;
    vo.required = {"y_m", "u_f_m_s"};
    const rh::Profile fluid = rh::read_profile_csv(*e.velocity_profile, vo);
    std::vector<double> yy, uu;
    const auto fy = fluid.column("y_m"), fu = fluid.column("u_f_m_s");
    for (std::size_t i = 0; i < fy.size(); ++i)
      if (fy[i] > a.h_p && fy[i] <= e.channel_height_m && std::isfinite(fu[i]))
        yy.push_back(fy[i]), uu.push_back(fu[i]);
    parabola = fit_parabola(yy, uu, file);
    G = 2 * e.fluid_viscosity_pa_s * parabola[2];
    tau_f = e.fluid_viscosity_pa_s * (parabola[1] + 2 * parabola[2] * a.h_p);
    measured_fluid = true;
  }
  // G's error budget (analysis.hpp). h_p's errors move the clear fluid's boundary at a fixed flux and
  // u_p,in (DESIGN.md §4: dG/G ~ 3 dh_p/h_f); phi's scale errors move the bed's flux. With a measured fluid
  // G comes from its parabola, and none of these apply.
  const double phi_scale_rel =
      std::hypot(a.A_c_stderr / (1 - a.A_c), e.phi_c > 0 ? e.phi_c_stderr / e.phi_c : 0.0);
  double G_stderr = 0, G_err_definition = 0, G_err_A_c = 0, G_err_phi_c = 0;
  if (!measured_fluid) {
    auto G_at = [&](double h) {
      return rh::CouettePoiseuille::from_flux(rec.clear_fluid_flux / side_factor, rec.interface_velocity, h,
                                              e.channel_height_m, e.fluid_viscosity_pa_s)
          .pressure_gradient;
    };
    auto G_of_h = [&](double dh) {
      return dh > 0 ? 0.5 * std::abs(G_at(a.h_p + dh) - G_at(a.h_p - dh)) : 0.0;
    };
    auto G_of_scale = [&](double rel) {
      if (!(rel > 0)) return 0.0;
      return 0.5 * std::abs(reconstruct_at(a.h_p, a.u_p_in, 1 + rel).flow.pressure_gradient -
                            reconstruct_at(a.h_p, a.u_p_in, 1 - rel).flow.pressure_gradient);
    };
    G_stderr = G_of_h(a.h_p_stderr);
    G_err_definition = G_of_h(a.h_p_definition);
    G_err_A_c = G_of_scale(a.A_c_stderr / (1 - a.A_c));
    G_err_phi_c = G_of_scale(e.phi_c > 0 ? e.phi_c_stderr / e.phi_c : 0.0);
  }
  const double G_err_total = std::sqrt(G_stderr * G_stderr + G_err_definition * G_err_definition +
                                       G_err_A_c * G_err_A_c + G_err_phi_c * G_err_phi_c);

  std::vector<double> u_f(n), gdot(n), pp(n, 0.0), u_p_col(n, kNaN), phi_col = a.phi;
  std::optional<rh::LinearInterpolant> drag_u_f;  // the drag-coupled fluid in the bed, when it is the fluid
  if (drag_coupled && !measured_fluid) drag_u_f.emplace(drag_fluid.y, drag_fluid.u_f);
  const std::vector<double> gdot_bed = rh::shear_rate(y_bed, u_bed);
  const std::vector<double> pp_bed = rh::particle_pressure(
      y_bed, phi_bed, e.particle_density_kg_m3 - e.fluid_density_kg_m3, p.gravity_m_s2, a.h_p);
  for (std::size_t k = 0; k < n; ++k) {
    const double y = a.bins.y[k];
    if (k <= top) {
      u_p_col[k] = a.u_p[k];
      // The fluid moves with the particles inside the bed (paper §2), or the drag-coupled solution.
      u_f[k] = drag_u_f ? (*drag_u_f)(y) : u_bed[k];
      gdot[k] = gdot_bed[k];
      pp[k] = pp_bed[k];
    } else if (measured_fluid) {
      u_f[k] = parabola[0] + parabola[1] * y + parabola[2] * y * y;
      gdot[k] = parabola[1] + 2 * parabola[2] * y;
    } else {
      u_f[k] = rec.flow.velocity(y);
      gdot[k] = rec.flow.shear_rate(y);
    }
  }
  const std::vector<double> tau = rh::mixture_shear_stress(a.bins.y, tau_f, G, a.h_p);
  const rh::RheologyColumns q = rh::rheology_columns(tau, gdot, pp, e.fluid_viscosity_pa_s);

  // Standard errors of the derived columns (first-order propagation, independent bins; docs/reconstruct.md):
  //  - gamma_dot and p_p are linear in u_p and phi: their errors are those of the finite differences and
  //    of the integral applied to the bins' standard errors (a bin without one, filled by interpolation, gets
  //    the largest of the bed's);
  //  - tau (and the clear fluid's gamma_dot) from h_p's and u_p,in's errors, each by a symmetric
  //    difference of the whole reconstruction (the fluid above and the stress continuity at h_p);
  //  - J = eta_f gamma_dot/p_p and mu = tau/p_p in quadrature (gamma_dot and tau are independent of p_p's
  //    phi errors to first order).
  const std::size_t nbed = top + 1;
  auto bed_errors = [&](const std::vector<double>& raw) {
    std::vector<double> sd(raw.begin(), raw.begin() + static_cast<std::ptrdiff_t>(nbed));
    double worst = 0;
    for (double v : sd)
      if (std::isfinite(v)) worst = std::max(worst, v);
    for (double& v : sd)
      if (!std::isfinite(v)) v = worst;
    return sd;
  };
  // sqrt(sum_j (df_k/dx_j)^2 sd_j^2) for a linear map f of the bed bins, column by column of its Jacobian.
  auto linear_stderr = [&](const std::function<std::vector<double>(const std::vector<double>&)>& f,
                           const std::vector<double>& sd) {
    std::vector<double> var(nbed, 0.0), unit(nbed, 0.0);
    for (std::size_t j = 0; j < nbed; ++j) {
      if (!(sd[j] > 0)) continue;
      unit[j] = 1.0;
      const std::vector<double> col = f(unit);
      unit[j] = 0.0;
      for (std::size_t k = 0; k < nbed; ++k) var[k] += col[k] * col[k] * sd[j] * sd[j];
    }
    for (double& v : var) v = std::sqrt(v);
    return var;
  };
  std::vector<double> u_sd = bed_errors(a.u_p_stderr);
  {  // u_p,in: the spread of the per-burst estimates when there are several, else the bin's own
    std::vector<double> finite;
    for (double v : a.u_p_in_bursts)
      if (std::isfinite(v)) finite.push_back(v);
    if (finite.size() >= 2) u_sd[top] = stderr_of(finite);
  }
  const std::vector<double> phi_sd = bed_errors(a.phi_stderr);
  const std::vector<double> gdot_sd_bed =
      linear_stderr([&](const std::vector<double>& u) { return rh::shear_rate(y_bed, u); }, u_sd);
  const std::vector<double> pp_sd_bed = linear_stderr(
      [&](const std::vector<double>& f) {
        return rh::particle_pressure(y_bed, f, e.particle_density_kg_m3 - e.fluid_density_kg_m3,
                                     p.gravity_m_s2, a.h_p);
      },
      phi_sd);
  // tau and the fluid's gamma_dot for a perturbed h_p or u_p,in (the same steps as above).
  auto fluid_at = [&](double h, double u_in, std::vector<double>& tau_out, std::vector<double>& gdot_out) {
    if (measured_fluid) {  // the fitted parabola stays; h_p moves the bed's stress line
      tau_out = rh::mixture_shear_stress(a.bins.y, tau_f, G, h);
      gdot_out = gdot;
      return;
    }
    const rh::FluidReconstruction r = reconstruct_at(h, u_in, 1.0);
    tau_out = rh::mixture_shear_stress(a.bins.y, r.interface_stress, r.flow.pressure_gradient, h);
    gdot_out = gdot;
    for (std::size_t k = top + 1; k < n; ++k) gdot_out[k] = r.flow.shear_rate(a.bins.y[k]);
  };
  std::vector<double> tau_sd(n, 0.0), gdot_fluid_sd(n, 0.0);
  for (const auto& [dh, du] : {std::pair{a.h_p_stderr, 0.0}, std::pair{0.0, u_sd[top]}}) {
    if (!(dh > 0 || du > 0)) continue;
    // h_p +- dh, kept inside the bed's bins (the reconstruction needs h_p within them): a one-sided
    // difference when h_p + dh would pass the top bin's centre, scaled to the step.
    const double h_hi = std::min(a.h_p + dh, y_bed.back()), h_lo = std::max(h_hi - 2 * dh, y_bed.front());
    const double scale = dh > 0 ? (2 * dh) / (h_hi - h_lo) : 1.0;
    std::vector<double> t_hi, t_lo, g_hi, g_lo;
    fluid_at(dh > 0 ? h_hi : a.h_p, a.u_p_in + du, t_hi, g_hi);
    fluid_at(dh > 0 ? h_lo : a.h_p, a.u_p_in - du, t_lo, g_lo);
    for (std::size_t k = 0; k < n; ++k) {
      tau_sd[k] += std::pow(0.5 * scale * (t_hi[k] - t_lo[k]), 2);
      gdot_fluid_sd[k] += std::pow(0.5 * scale * (g_hi[k] - g_lo[k]), 2);
    }
  }
  std::vector<double> gdot_sd(n, kNaN), pp_sd(n, kNaN), J_sd(n, kNaN), mu_sd(n, kNaN);
  for (std::size_t k = 0; k < n; ++k) {
    tau_sd[k] = std::sqrt(tau_sd[k]);
    gdot_sd[k] = k <= top ? gdot_sd_bed[k] : std::sqrt(gdot_fluid_sd[k]);
    if (k > top) continue;
    pp_sd[k] = pp_sd_bed[k];
    if (!(pp[k] > 0)) continue;  // J and mu are undefined where p_p = 0 (at h_p)
    const double rp = pp_sd[k] / pp[k];
    if (std::isfinite(q.J[k]))
      J_sd[k] = std::abs(q.J[k]) * std::hypot(gdot[k] != 0 ? gdot_sd[k] / gdot[k] : 0.0, rp);
    if (std::isfinite(q.mu[k])) mu_sd[k] = std::hypot(tau_sd[k] / pp[k], q.mu[k] * rp);
  }

  rh::Profile prof;
  prof.set_column("y_m", a.bins.y);
  prof.set_column("phi", phi_col);
  prof.set_column("u_p_m_s", u_p_col);
  prof.set_column("u_f_m_s", u_f);
  prof.set_column("gamma_dot_1_s", gdot);
  prof.set_column("tau_pa", tau);
  prof.set_column("p_p_pa", pp);
  prof.set_column("J", q.J);
  prof.set_column("mu", q.mu);
  prof.set_column("eta_s", q.eta_s);
  prof.set_column("eta_n", q.eta_n);
  prof.set_column("phi_std", a.phi_stderr);
  std::vector<double> ustd(n, kNaN);
  for (std::size_t k = 0; k <= top; ++k) ustd[k] = a.u_p_stderr[k];
  prof.set_column("u_p_std_m_s", ustd);
  prof.set_column("gamma_dot_std_1_s", gdot_sd);
  prof.set_column("tau_std_pa", tau_sd);
  prof.set_column("p_p_std_pa", pp_sd);
  prof.set_column("J_std", J_sd);
  prof.set_column("mu_std", mu_sd);
  prof.set_column("A", a.A, std::string("1"));
  prof.set_column("u_p_valid", std::vector<double>(a.u_p_valid.begin(), a.u_p_valid.end()), std::string("1"));
  prof.set_column("u_p_rejected", std::vector<double>(a.u_p_rejected.begin(), a.u_p_rejected.end()),
                  std::string("1"));
  std::vector<double> still(n, 0.0);
  for (std::size_t k = 0; k <= top; ++k) still[k] = a.h_s_found && a.bins.y[k] <= a.h_s ? 1.0 : 0.0;
  prof.set_column("static_bed", still);
  if (p.piv_max_lag > 1)
    prof.set_column("u_p_lag", std::vector<double>(a.u_p_lag.begin(), a.u_p_lag.end()), std::string("1"));

  double P0l = 0, y0 = 0;
  for (const auto& l : a.laser) P0l += l.P0l(), y0 += l.y0();
  P0l /= static_cast<double>(a.laser.size()), y0 /= static_cast<double>(a.laser.size());
  auto& s = prof.scalars;
  s["h_p_m"] = a.h_p;
  s["h_c_m"] = a.h_c;
  s["u_p_in_m_s"] = drag_coupled ? a.u_p_in : rec.interface_velocity;  // the particles' at h_p
  // The fluid's velocity at h_p: the reconstructed flow's, or the measured parabola's.
  s["u_f_in_m_s"] = measured_fluid ? parabola[0] + parabola[1] * a.h_p + parabola[2] * a.h_p * a.h_p
                                   : rec.flow.interface_velocity;
  s["fluid_drag_coupled"] = drag_coupled && !measured_fluid ? 1.0 : 0.0;  // a measured fluid comes first
  s["phi_in"] = rec.interface_phi;
  s["q_f_m2_s"] = rec.clear_fluid_flux;
  s["dpdx_pa_m"] = G;
  s["tau_f_hp_pa"] = tau_f;
  s["P0l"] = P0l;
  s["y0_m"] = y0;
  s["A_c"] = a.A_c;
  s["h_p_stderr_m"] = a.h_p_stderr;
  s["dpdx_stderr_pa_m"] = G_stderr;
  s["h_p_definition_m"] = a.h_p_definition;
  s["A_c_stderr"] = a.A_c_stderr;
  s["phi_scale_rel_err"] = phi_scale_rel;
  s["dpdx_err_h_p_definition_pa_m"] = G_err_definition;
  s["dpdx_err_A_c_pa_m"] = G_err_A_c;
  s["dpdx_err_phi_c_pa_m"] = G_err_phi_c;
  s["dpdx_err_total_pa_m"] = G_err_total;
  s["q_bed_m2_s"] = rec.bed_flux;
  s["q_f_exp_m2_s"] = q_exp;
  s["h_f_m"] = h_f;
  s["side_wall_factor"] = side_factor;
  s["dpdx_2d_pa_m"] = G_2d;
  s["measured_fluid_profile"] = measured_fluid ? 1.0 : 0.0;
  s["h_c_reached"] = a.h_c_reached ? 1.0 : 0.0;
  s["h_s_m"] = a.h_s_found ? a.h_s : kNaN;  // NaN (null in the JSON summary) when no static bin is in view
  s["a_c_static_bed"] = a.a_c_static ? 1.0 : 0.0;
  s["a_c_bottom_m"] = a.a_c_bottom;
  s["a_c_top_m"] = a.a_c_top;
  s["tilt_deg"] = a.tilt_deg;
  s["tilt_stderr_deg"] = a.tilt_stderr_deg;
  s["tilt_estimated"] = a.tilt_estimated ? 1.0 : 0.0;
  s["tilt_corrected"] = a.tilt_corrected ? 1.0 : 0.0;
  s["tilt_from_wall"] = a.tilt_from_wall ? 1.0 : 0.0;
  // processing.piv_segment's ramp centre and bead level over the laser line (NaN: PIV on the grey levels).
  s["piv_segment_threshold"] = a.segment_threshold;
  s["piv_segment_bead_level"] = a.segment_dark;
  s["bursts"] = a.frames.bursts;
  s["frames_per_average"] = a.frames.frames_per_burst;
  s["frames_unused"] = a.frames.unused;
  s["u_p_bins_filled"] = filled;
  s["u_p_in_extrapolated"] = a.u_p_in_extrapolated ? 1.0 : 0.0;
  s["d_p_m"] = e.particle_diameter_m;
  s["phi_c"] = e.phi_c;
  s["fluid_viscosity_pa_s"] = e.fluid_viscosity_pa_s;
  return prof;
}

}  // namespace rheobed::reconstruct
