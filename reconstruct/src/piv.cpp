#include "rheobed/reconstruct/piv.hpp"

#include <fftw3.h>
#include <omp.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstring>
#include <limits>
#include <mutex>
#include <stdexcept>

#include "rheobed/base/stats.hpp"
#include "rheobed/reconstruct/bspline.hpp"

namespace rheobed::reconstruct {
namespace {

using rheobed::base::kNaN;

std::mutex& planner_mutex() {
  static std::mutex m;  // the FFTW planner is not thread-safe
  return m;
}

struct Peak {
  double dx = kNaN, dy = kNaN, value = kNaN, ratio = kNaN;
};

int wrap(int i, int n) {
  return i < n / 2 ? i : i - n;
}

}  // namespace

double subpixel_peak(double m, double c, double p) {
  if (m > 0 && c > 0 && p > 0) {
    const double lm = std::log(m), lc = std::log(c), lp = std::log(p);
    const double den = 2 * (lm - 2 * lc + lp);
    if (den < 0) return std::clamp((lm - lp) / den, -0.5, 0.5);
  }
  const double den = 2 * (m - 2 * c + p);
  return den < 0 ? std::clamp((m - p) / den, -0.5, 0.5) : 0.0;
}

namespace {
struct Workspace {
  float* real = nullptr;
  fftwf_complex* spec_a = nullptr;
  fftwf_complex* spec_b = nullptr;
  fftwf_complex* prod = nullptr;
  std::size_t n_spec = 0;
  Workspace(int w, int h, int nc) {
    real = fftwf_alloc_real(static_cast<std::size_t>(w * h));
    n_spec = static_cast<std::size_t>(h * nc);
    spec_a = fftwf_alloc_complex(n_spec);
    spec_b = fftwf_alloc_complex(n_spec);
    prod = fftwf_alloc_complex(n_spec);
  }
  ~Workspace() {
    fftwf_free(real);
    fftwf_free(spec_a);
    fftwf_free(spec_b);
    fftwf_free(prod);
  }
  Workspace(const Workspace&) = delete;
  Workspace& operator=(const Workspace&) = delete;
};

}  // namespace

struct Piv::Impl {
  int w, h, nc;  // window width, height, complex columns w/2+1
  fftwf_plan forward = nullptr, inverse = nullptr;

  // Buffers kept between calls (allocating and first-touching tens of MB per pair cost more than the
  // correlations on this machine): per-thread workspaces and the window spectra of two frames, all from
  // fftwf_malloc so that the new-array execute sees the planned alignment. One Piv serves one caller
  // thread at a time.
  mutable std::vector<std::unique_ptr<Workspace>> pool;
  mutable fftwf_complex* spectra[2] = {nullptr, nullptr};
  mutable std::size_t spectra_size = 0;
  mutable cv::Mat warped[2];  // image deformation: both frames warped by the predictor
  mutable cv::Mat dense[2];   // the predictor at every pixel (u, v), and its integral images
  mutable cv::Mat dense_sum[2];

  void ensure(int threads) const {
    while (static_cast<int>(pool.size()) < threads) pool.push_back(std::make_unique<Workspace>(w, h, nc));
  }
  void ensure_spectra(std::size_t n) const {
    if (n <= spectra_size) return;
    for (auto& p : spectra) {
      fftwf_free(p);
      p = fftwf_alloc_complex(n);
      if (!p) throw std::bad_alloc();
    }
    spectra_size = n;
  }

  Impl(int w_, int h_) : w(w_), h(h_), nc(w_ / 2 + 1) {
    std::lock_guard<std::mutex> lock(planner_mutex());
    Workspace ws(w, h, nc);
    forward = fftwf_plan_dft_r2c_2d(h, w, ws.real, ws.spec_a, FFTW_ESTIMATE);
    inverse = fftwf_plan_dft_c2r_2d(h, w, ws.prod, ws.real, FFTW_ESTIMATE);
    if (!forward || !inverse)
      throw std::runtime_error("PIV: FFTW could not plan a " + std::to_string(w) + "x" + std::to_string(h) +
                               " window");
  }
  ~Impl() {
    for (auto& p : spectra) fftwf_free(p);
    std::lock_guard<std::mutex> lock(planner_mutex());
    fftwf_destroy_plan(forward);
    fftwf_destroy_plan(inverse);
  }

  bool inside(const cv::Mat& img, int x0, int y0) const {
    return x0 >= 0 && y0 >= 0 && x0 + w <= img.cols && y0 + h <= img.rows;
  }

  // Mean-free window of img at (x0, y0) -> spectrum; returns the window's energy sum (a - mean)^2. The
  // mean is removed in Fourier space (the DC coefficient set to zero), which is the same and saves a pass.
  double spectrum(Workspace& ws, const cv::Mat& img, int x0, int y0, fftwf_complex* out) const {
    double sum = 0, sum2 = 0;
    for (int r = 0; r < h; ++r) {
      const float* p = img.ptr<float>(y0 + r) + x0;
      float* q = ws.real + r * w;
#pragma omp simd reduction(+ : sum, sum2)
      for (int c = 0; c < w; ++c) {
        q[c] = p[c];
        sum += static_cast<double>(p[c]);
        sum2 += static_cast<double>(p[c]) * static_cast<double>(p[c]);
      }
    }
    fftwf_execute_dft_r2c(forward, ws.real, out);
    out[0][0] = out[0][1] = 0.0f;
    return std::max(0.0, sum2 - sum * sum / (w * h));
  }

  // The window whose top-left corner is at the fractional position (x0, y0), by bilinear interpolation
  // (used for the sub-pixel window offset), -> spectrum; returns its energy about the mean.
  double spectrum_at(Workspace& ws, const cv::Mat& img, double x0, double y0, fftwf_complex* out) const {
    const int ix = static_cast<int>(std::floor(x0)), iy = static_cast<int>(std::floor(y0));
    const float fx = static_cast<float>(x0 - ix), fy = static_cast<float>(y0 - iy);
    const float w00 = (1 - fx) * (1 - fy), w01 = fx * (1 - fy), w10 = (1 - fx) * fy, w11 = fx * fy;
    double sum = 0, sum2 = 0;
    for (int r = 0; r < h; ++r) {
      const float* p0 = img.ptr<float>(iy + r) + ix;
      const float* p1 = img.ptr<float>(iy + r + 1) + ix;
      float* q = ws.real + r * w;
#pragma omp simd reduction(+ : sum, sum2)
      for (int c = 0; c < w; ++c) {
        const float v = w00 * p0[c] + w01 * p0[c + 1] + w10 * p1[c] + w11 * p1[c + 1];
        q[c] = v;
        sum += static_cast<double>(v);
        sum2 += static_cast<double>(v) * static_cast<double>(v);
      }
    }
    fftwf_execute_dft_r2c(forward, ws.real, out);
    out[0][0] = out[0][1] = 0.0f;
    return std::max(0.0, sum2 - sum * sum / (w * h));
  }
  bool inside_at(const cv::Mat& img, double x0, double y0) const {
    return x0 >= 0 && y0 >= 0 && std::floor(x0) + w + 1 <= img.cols && std::floor(y0) + h + 1 <= img.rows;
  }

  // prod (+)= conj(a) * b
  void cross(const fftwf_complex* a, const fftwf_complex* b, fftwf_complex* prod, bool accumulate) const {
    const int n = h * nc;
    const float* fa = &a[0][0];
    const float* fb = &b[0][0];
    float* fp = &prod[0][0];
    if (accumulate) {
#pragma omp simd
      for (int i = 0; i < n; ++i) {
        fp[2 * i] += fa[2 * i] * fb[2 * i] + fa[2 * i + 1] * fb[2 * i + 1];
        fp[2 * i + 1] += fa[2 * i] * fb[2 * i + 1] - fa[2 * i + 1] * fb[2 * i];
      }
    } else {
#pragma omp simd
      for (int i = 0; i < n; ++i) {
        fp[2 * i] = fa[2 * i] * fb[2 * i] + fa[2 * i + 1] * fb[2 * i + 1];
        fp[2 * i + 1] = fa[2 * i] * fb[2 * i + 1] - fa[2 * i + 1] * fb[2 * i];
      }
    }
  }

  // Inverse transform of prod (destroyed) into ws.real and the normalised peak.
  Peak peak(Workspace& ws, double norm, bool want_ratio, bool unbias = false) const {
    fftwf_execute_dft_c2r(inverse, ws.prod, ws.real);
    float* c = ws.real;
    if (unbias) {
      // Circular correlation pairs only (W - |dx|)(H - |dy|) of the W H pixels at lag d; dividing by that
      // fraction removes the bias towards zero displacement (Westerweel 1997), which is large when the
      // particle images are comparable to the window (the beads of a laser-sheet bed image).
      for (int i = 0; i < h; ++i) {
        const float wy = 1.0f - static_cast<float>(std::abs(wrap(i, h))) / static_cast<float>(h);
        for (int j = 0; j < w; ++j) {
          const float wx = 1.0f - static_cast<float>(std::abs(wrap(j, w))) / static_cast<float>(w);
          c[i * w + j] /= wx * wy;
        }
      }
    }
    int best = 0;
    if (unbias) {
      // The division amplifies the noise of large lags: search |d| <= a quarter of the window (the usual
      // one-quarter rule), where it is at most 1/(3/4)^2.
      best = -1;
      for (int i = 0; i < h; ++i) {
        if (4 * std::abs(wrap(i, h)) > h) continue;
        for (int j = 0; j < w; ++j) {
          if (4 * std::abs(wrap(j, w)) > w) continue;
          if (best < 0 || c[i * w + j] > c[best]) best = i * w + j;
        }
      }
    } else {
      float top = c[0];
#pragma omp simd reduction(max : top)
      for (int i = 1; i < w * h; ++i) top = std::max(top, c[i]);
      while (c[best] != top) ++best;
    }
    const int bi = best / w, bj = best % w;
    auto at = [&](int i, int j) { return static_cast<double>(c[((i + h) % h) * w + (j + w) % w]); };
    Peak p;
    const double c0 = at(bi, bj);
    if (!(c0 > 0) || !(norm > 0)) return p;
    p.dy = wrap(bi, h) + subpixel_peak(at(bi - 1, bj), c0, at(bi + 1, bj));
    p.dx = wrap(bj, w) + subpixel_peak(at(bi, bj - 1), c0, at(bi, bj + 1));
    const double scale = 1.0 / (static_cast<double>(w) * h * norm);
    p.value = c0 * scale;
    if (want_ratio) {
      double second = -HUGE_VAL;
      for (int i = 0; i < h; ++i) {
        int di = std::abs(i - bi);
        di = std::min(di, h - di);
        for (int j = 0; j < w; ++j) {
          int dj = std::abs(j - bj);
          dj = std::min(dj, w - dj);
          if (di <= 2 && dj <= 2) continue;
          second = std::max(second, static_cast<double>(c[i * w + j]));
        }
      }
      p.ratio = second > 0 ? c0 / second : HUGE_VAL;
    }
    return p;
  }
};

ExcludedPixels::ExcludedPixels(const cv::Mat& mask) {
  if (mask.empty()) return;
  cv::Mat ones = mask != 0;
  ones.setTo(1, ones);
  cv::integral(ones, sum_, CV_32S);
}

bool ExcludedPixels::touches(double x, double y, int w, int h) const {
  if (sum_.empty()) return false;
  const int x0 = std::max(0, static_cast<int>(std::floor(x))),
            y0 = std::max(0, static_cast<int>(std::floor(y)));
  const int x1 = std::min(sum_.cols - 1, static_cast<int>(std::ceil(x)) + w);
  const int y1 = std::min(sum_.rows - 1, static_cast<int>(std::ceil(y)) + h);
  if (x1 <= x0 || y1 <= y0) return false;
  return sum_.at<int>(y1, x1) - sum_.at<int>(y0, x1) - sum_.at<int>(y1, x0) + sum_.at<int>(y0, x0) > 0;
}

int VectorField::rejected() const {
  return static_cast<int>(std::count(valid.begin(), valid.end(), 0));
}

void validate(const PivOptions& o, const std::string& source) {
  kPivWindowPx.check(o.window_width, source, "piv.window_width");
  kPivWindowPx.check(o.window_height, source, "piv.window_height");
  kPivOverlap.check(o.overlap, source, "piv.overlap");
  kPivPasses.check(o.passes, source, "piv.passes");
  kPivFirstWindowScale.check(o.first_window_scale, source, "piv.first_window_scale");
  if (o.first_window_scale > 1 && !o.deform)
    throw base::InputError(
        source, "piv.first_window_scale",
        "expected 1 without piv.deform (larger first-pass windows need image deformation)");
  if (o.first_window_scale > 1 && o.passes < 2)
    throw base::InputError(source, "piv.first_window_scale",
                           "expected 1 with a single pass (the first pass's windows would be the result)");
  base::config::Range::greater_than(0).check(o.outlier_threshold, source, "piv.outlier_threshold");
  base::config::Range::at_least(0).check(o.outlier_epsilon, source, "piv.outlier_epsilon");
}

Piv::Piv(const PivOptions& options) : options_(options) {
  validate(options);
  impl_ = std::make_unique<Impl>(options.window_width, options.window_height);
  if (options.first_window_scale > 1)
    first_ = std::make_unique<Impl>(options.window_width * options.first_window_scale,
                                    options.window_height * options.first_window_scale);
}

Piv::~Piv() = default;

namespace {

int step_of(int window, double overlap) {
  return std::max(1, static_cast<int>(std::lround(window * (1 - overlap))));
}

VectorField make_grid(int cols, int rows, const PivOptions& o) {
  VectorField f;
  const int sx = step_of(o.window_width, o.overlap), sy = step_of(o.window_height, o.overlap);
  if (cols < o.window_width || rows < o.window_height)
    throw std::invalid_argument("PIV: image smaller than a window");
  f.nx = (cols - o.window_width) / sx + 1;
  f.ny = (rows - o.window_height) / sy + 1;
  const std::size_t n = static_cast<std::size_t>(f.nx) * f.ny;
  f.x.resize(n), f.y.resize(n), f.u.assign(n, kNaN), f.v.assign(n, kNaN), f.peak.assign(n, kNaN),
      f.valid.assign(n, 0);
  for (int j = 0; j < f.ny; ++j)
    for (int i = 0; i < f.nx; ++i) {
      f.x[static_cast<std::size_t>(j * f.nx + i)] = i * sx + 0.5 * (o.window_width - 1);
      f.y[static_cast<std::size_t>(j * f.nx + i)] = j * sy + 0.5 * (o.window_height - 1);
    }
  return f;
}

}  // namespace

int normalised_median_test(VectorField& f, double threshold, double epsilon) {
  std::vector<unsigned char> out = f.valid;
  int rejected = 0;
  std::vector<double> nu, nv, scratch;
  for (int j = 0; j < f.ny; ++j)
    for (int i = 0; i < f.nx; ++i) {
      const std::size_t k = static_cast<std::size_t>(j * f.nx + i);
      if (!f.valid[k]) continue;
      nu.clear(), nv.clear();
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          if (!di && !dj) continue;
          const int ii = i + di, jj = j + dj;
          if (ii < 0 || jj < 0 || ii >= f.nx || jj >= f.ny) continue;
          const std::size_t q = static_cast<std::size_t>(jj * f.nx + ii);
          if (f.valid[q]) nu.push_back(f.u[q]), nv.push_back(f.v[q]);
        }
      if (nu.size() < 2) continue;  // too isolated to judge
      const double tu = base::normalised_median_residual(f.u[k], nu, scratch, epsilon);
      const double tv = base::normalised_median_residual(f.v[k], nv, scratch, epsilon);
      if (tu > threshold || tv > threshold) out[k] = 0, ++rejected;
    }
  f.valid = std::move(out);
  return rejected;
}

void replace_outliers(VectorField& f) {
  std::vector<double> u = f.u, v = f.v, nu, nv;
  for (int j = 0; j < f.ny; ++j)
    for (int i = 0; i < f.nx; ++i) {
      const std::size_t k = static_cast<std::size_t>(j * f.nx + i);
      if (f.valid[k]) continue;
      nu.clear(), nv.clear();
      for (int radius = 1; radius <= 3 && nu.empty(); ++radius)
        for (int dj = -radius; dj <= radius; ++dj)
          for (int di = -radius; di <= radius; ++di) {
            const int ii = i + di, jj = j + dj;
            if (ii < 0 || jj < 0 || ii >= f.nx || jj >= f.ny) continue;
            const std::size_t q = static_cast<std::size_t>(jj * f.nx + ii);
            if (f.valid[q]) nu.push_back(f.u[q]), nv.push_back(f.v[q]);
          }
      if (!nu.empty()) u[k] = base::median_in_place(nu), v[k] = base::median_in_place(nv);
    }
  f.u = std::move(u), f.v = std::move(v);
}

namespace {

int thread_count(const PivOptions& o) {
  return o.threads > 0 ? o.threads : omp_get_max_threads();
}

}  // namespace

std::vector<VectorField> Piv::sequence(std::span<const cv::Mat> frames) const {
  const Impl& im = *impl_;
  const PivOptions& o = options_;
  if (frames.size() < 2) return {};
  for (const auto& f : frames)
    if (f.type() != CV_32F || f.size() != frames[0].size())
      throw std::invalid_argument("PIV: frames must be CV_32F of one size");
  if (o.deform) {  // every pair on its own (the warped frames differ pair by pair)
    std::vector<VectorField> out;
    for (std::size_t f = 1; f < frames.size(); ++f) out.push_back(deformed_pair(frames[f - 1], frames[f]));
    return out;
  }
  const int threads = thread_count(o);
  im.ensure(threads);
  auto& pool = im.pool;
  const VectorField grid = make_grid(frames[0].cols, frames[0].rows, o);
  const std::size_t n = grid.x.size(), ns = static_cast<std::size_t>(im.h * im.nc);
  const int sx = step_of(o.window_width, o.overlap), sy = step_of(o.window_height, o.overlap);
  // Pass-1 spectra of the previous and the current frame, one block per window.
  im.ensure_spectra(n * ns);
  fftwf_complex* spec_prev = im.spectra[0];
  fftwf_complex* spec_cur = im.spectra[1];
  std::vector<double> energy_prev(n), energy_cur(n);
  auto window_spectra = [&](const cv::Mat& img, fftwf_complex* spec, std::vector<double>& energy) {
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::size_t k = 0; k < n; ++k) {
      auto& ws = *pool[static_cast<std::size_t>(omp_get_thread_num())];
      const int i = static_cast<int>(k) % grid.nx, j = static_cast<int>(k) / grid.nx;
      energy[k] = im.spectrum(ws, img, i * sx, j * sy, spec + k * ns);
    }
  };
  window_spectra(frames[0], spec_prev, energy_prev);
  std::vector<VectorField> out;
  for (std::size_t f = 1; f < frames.size(); ++f) {
    window_spectra(frames[f], spec_cur, energy_cur);
    VectorField field = grid;
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::size_t k = 0; k < n; ++k) {
      auto& ws = *pool[static_cast<std::size_t>(omp_get_thread_num())];
      im.cross(spec_prev + k * ns, spec_cur + k * ns, ws.prod, false);
      const Peak p = im.peak(ws, std::sqrt(energy_prev[k] * energy_cur[k]), false, o.unbias);
      field.u[k] = p.dx, field.v[k] = p.dy, field.peak[k] = p.value;
      field.valid[k] = std::isfinite(p.dx) ? 1 : 0;
    }
    for (int pass = 2; pass <= o.passes; ++pass) {
      VectorField predictor = field;
      normalised_median_test(predictor, o.outlier_threshold, o.outlier_epsilon);
      replace_outliers(predictor);
      const cv::Mat& a = frames[f - 1];
      const cv::Mat& b = frames[f];
#pragma omp parallel for num_threads(threads) schedule(static)
      for (std::size_t k = 0; k < n; ++k) {
        if (!std::isfinite(predictor.u[k])) continue;
        auto& ws = *pool[static_cast<std::size_t>(omp_get_thread_num())];
        const int i = static_cast<int>(k) % grid.nx, j = static_cast<int>(k) / grid.nx;
        if (o.subpixel_offset) {
          const double ox = predictor.u[k], oy = predictor.v[k];
          const double ax = i * sx - 0.5 * ox, ay = j * sy - 0.5 * oy, bx = i * sx + 0.5 * ox,
                       by = j * sy + 0.5 * oy;
          if (!im.inside_at(a, ax, ay) || !im.inside_at(b, bx, by)) continue;  // keep the previous pass
          const double ea = im.spectrum_at(ws, a, ax, ay, ws.spec_a);
          const double eb = im.spectrum_at(ws, b, bx, by, ws.spec_b);
          im.cross(ws.spec_a, ws.spec_b, ws.prod, false);
          const Peak p = im.peak(ws, std::sqrt(ea * eb), false, o.unbias);
          if (!std::isfinite(p.dx)) continue;
          field.u[k] = ox + p.dx, field.v[k] = oy + p.dy, field.peak[k] = p.value, field.valid[k] = 1;
          continue;
        }
        const int nu = static_cast<int>(std::lround(predictor.u[k])),
                  nv = static_cast<int>(std::lround(predictor.v[k]));
        const int ha = nu / 2, hb = nu - ha, va = nv / 2, vb = nv - va;
        const int ax = i * sx - ha, ay = j * sy - va, bx = i * sx + hb, by = j * sy + vb;
        if (!im.inside(a, ax, ay) || !im.inside(b, bx, by)) continue;  // keep the previous pass
        const double ea = im.spectrum(ws, a, ax, ay, ws.spec_a);
        const double eb = im.spectrum(ws, b, bx, by, ws.spec_b);
        im.cross(ws.spec_a, ws.spec_b, ws.prod, false);
        const Peak p = im.peak(ws, std::sqrt(ea * eb), false, o.unbias);
        if (!std::isfinite(p.dx)) continue;
        field.u[k] = nu + p.dx, field.v[k] = nv + p.dy, field.peak[k] = p.value, field.valid[k] = 1;
      }
    }
    normalised_median_test(field, o.outlier_threshold, o.outlier_epsilon);
    out.push_back(std::move(field));
    std::swap(spec_prev, spec_cur);
    std::swap(energy_prev, energy_cur);
  }
  return out;
}

namespace {

// Bilinear interpolation of a vector grid's field between its window centres (constant beyond the outer
// centres; NaN vectors count as zero): per image column the left grid column and weight, per row the same.
struct GridInterpolation {
  std::vector<int> i0, j0;
  std::vector<float> fx, fy;
  GridInterpolation(const VectorField& f, int cols, int rows) {
    auto axis = [](int n, int count, const std::vector<double>& centres, std::size_t stride,
                   std::vector<int>& index, std::vector<float>& weight) {
      index.resize(static_cast<std::size_t>(n)), weight.resize(static_cast<std::size_t>(n));
      const double first = centres[0];
      const double step = count > 1 ? centres[stride] - first : 1.0;
      for (int p = 0; p < n; ++p) {
        const double t = count > 1 ? std::clamp((p - first) / step, 0.0, count - 1.0) : 0.0;
        const int i = std::min(static_cast<int>(t), std::max(0, count - 2));
        index[static_cast<std::size_t>(p)] = i;
        weight[static_cast<std::size_t>(p)] = count > 1 ? static_cast<float>(t - i) : 0.0f;
      }
    };
    axis(cols, f.nx, f.x, 1, i0, fx);
    axis(rows, f.ny, f.y, static_cast<std::size_t>(f.nx), j0, fy);
  }
};

}  // namespace

VectorField Piv::deformed_pair(const cv::Mat& a, const cv::Mat& b) const {
  const PivOptions& o = options_;
  const Impl& fine = *impl_;
  const Impl& coarse = first_ ? *first_ : *impl_;
  const int threads = thread_count(o);
  fine.ensure(threads);
  coarse.ensure(threads);
  // Pass 1: plain correlation of the (larger) windows.
  PivOptions o1 = o;
  o1.window_width *= o.first_window_scale;
  o1.window_height *= o.first_window_scale;
  VectorField field = make_grid(a.cols, a.rows, o1);
  {
    const int sx = step_of(o1.window_width, o1.overlap), sy = step_of(o1.window_height, o1.overlap);
    const std::size_t n = field.x.size();
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::size_t k = 0; k < n; ++k) {
      auto& ws = *coarse.pool[static_cast<std::size_t>(omp_get_thread_num())];
      const int i = static_cast<int>(k) % field.nx, j = static_cast<int>(k) / field.nx;
      const double ea = coarse.spectrum(ws, a, i * sx, j * sy, ws.spec_a);
      const double eb = coarse.spectrum(ws, b, i * sx, j * sy, ws.spec_b);
      coarse.cross(ws.spec_a, ws.spec_b, ws.prod, false);
      const Peak p = coarse.peak(ws, std::sqrt(ea * eb), false, o.unbias);
      field.u[k] = p.dx, field.v[k] = p.dy, field.peak[k] = p.value;
      field.valid[k] = std::isfinite(p.dx) ? 1 : 0;
    }
  }
  if (o.passes < 2) {
    normalised_median_test(field, o.outlier_threshold, o.outlier_epsilon);
    return field;
  }
  // Quintic: on bench-piv's images (dots 3 px across) the cubic spline leaves 0.0087 px (64 -> 32), the
  // quintic 0.0037 px, for 1.3 x the time of the deformation passes.
  constexpr int degree = 5;
  const cv::Mat ca = bspline_coefficients(a, degree, threads), cb = bspline_coefficients(b, degree, threads);
  const VectorField grid = make_grid(a.cols, a.rows, o);
  const int sx = step_of(o.window_width, o.overlap), sy = step_of(o.window_height, o.overlap);
  const std::size_t n = grid.x.size();
  cv::Mat& wa = fine.warped[0];
  cv::Mat& wb = fine.warped[1];
  wa.create(a.rows, a.cols, CV_32F);
  wb.create(a.rows, a.cols, CV_32F);
  cv::Mat& du = fine.dense[0];
  cv::Mat& dv = fine.dense[1];
  du.create(a.rows, a.cols, CV_32F);
  dv.create(a.rows, a.cols, CV_32F);
  for (int pass = 2; pass <= o.passes; ++pass) {
    VectorField predictor = std::move(field);
    normalised_median_test(predictor, o.outlier_threshold, o.outlier_epsilon);
    replace_outliers(predictor);
    // Both frames warped by half the predictor each way: wa(x) = a(x - d/2), wb(x) = b(x + d/2), so that a
    // displacement equal to the predictor leaves identical windows.
    const GridInterpolation g(predictor, a.cols, a.rows);
    const std::size_t gx = static_cast<std::size_t>(predictor.nx);
    std::vector<double> gu(predictor.u), gv(predictor.v);  // vectors still missing count as zero
    for (std::size_t k = 0; k < gu.size(); ++k)
      if (!std::isfinite(gu[k]) || !std::isfinite(gv[k])) gu[k] = gv[k] = 0.0;
#pragma omp parallel num_threads(threads)
    {
      std::vector<double> row_u(gx), row_v(gx);  // the predictor between the two grid rows about r
      std::vector<float> xa(static_cast<std::size_t>(a.cols)), ya(xa.size()), xb(xa.size()), yb(xa.size());
#pragma omp for schedule(static)
      for (int r = 0; r < a.rows; ++r) {
        const std::size_t j = static_cast<std::size_t>(g.j0[static_cast<std::size_t>(r)]);
        const std::size_t j1 = std::min(j + 1, static_cast<std::size_t>(predictor.ny - 1));
        const double wy = g.fy[static_cast<std::size_t>(r)];
        for (std::size_t i = 0; i < gx; ++i) {
          row_u[i] = (1 - wy) * gu[j * gx + i] + wy * gu[j1 * gx + i];
          row_v[i] = (1 - wy) * gv[j * gx + i] + wy * gv[j1 * gx + i];
        }
        float* wa_row = wa.ptr<float>(r);
        float* wb_row = wb.ptr<float>(r);
        float* du_row = du.ptr<float>(r);
        float* dv_row = dv.ptr<float>(r);
        for (int c = 0; c < a.cols; ++c) {
          const std::size_t i = static_cast<std::size_t>(g.i0[static_cast<std::size_t>(c)]);
          const std::size_t i1 = std::min(i + 1, gx - 1);
          const double wx = g.fx[static_cast<std::size_t>(c)];
          const double u = (1 - wx) * row_u[i] + wx * row_u[i1], v = (1 - wx) * row_v[i] + wx * row_v[i1];
          du_row[c] = static_cast<float>(u), dv_row[c] = static_cast<float>(v);
          const std::size_t cc = static_cast<std::size_t>(c);
          xa[cc] = static_cast<float>(c - 0.5 * u), ya[cc] = static_cast<float>(r - 0.5 * v);
          xb[cc] = static_cast<float>(c + 0.5 * u), yb[cc] = static_cast<float>(r + 0.5 * v);
        }
        bspline_sample(ca, xa.data(), ya.data(), a.cols, wa_row, degree);
        bspline_sample(cb, xb.data(), yb.data(), a.cols, wb_row, degree);
      }
    }
    // The correlation measures the residual averaged over the window, so the window's mean warp is what it
    // is added to (the predictor at the centre would leave the difference between the two: with
    // uncorrelated predictor errors, half of them stay; measured 0.0245 px against 0.009 at 1024^2).
    cv::integral(du, fine.dense_sum[0], CV_64F);
    cv::integral(dv, fine.dense_sum[1], CV_64F);
    const double cells = static_cast<double>(o.window_width) * o.window_height;
    auto window_mean = [&](const cv::Mat& sum, int x0, int y0) {
      const int x1 = x0 + o.window_width, y1 = y0 + o.window_height;
      return (sum.at<double>(y1, x1) - sum.at<double>(y0, x1) - sum.at<double>(y1, x0) +
              sum.at<double>(y0, x0)) /
             cells;
    };
    field = grid;
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::size_t k = 0; k < n; ++k) {
      auto& ws = *fine.pool[static_cast<std::size_t>(omp_get_thread_num())];
      const int i = static_cast<int>(k) % grid.nx, j = static_cast<int>(k) / grid.nx;
      const double pu = window_mean(fine.dense_sum[0], i * sx, j * sy),
                   pv = window_mean(fine.dense_sum[1], i * sx, j * sy);
      const double ea = fine.spectrum(ws, wa, i * sx, j * sy, ws.spec_a);
      const double eb = fine.spectrum(ws, wb, i * sx, j * sy, ws.spec_b);
      fine.cross(ws.spec_a, ws.spec_b, ws.prod, false);
      const Peak p = fine.peak(ws, std::sqrt(ea * eb), false, o.unbias);
      if (!std::isfinite(p.dx)) {
        field.u[k] = pu, field.v[k] = pv, field.valid[k] = 0;  // no peak: the predictor, flagged
        continue;
      }
      field.u[k] = pu + p.dx, field.v[k] = pv + p.dy, field.peak[k] = p.value, field.valid[k] = 1;
    }
  }
  normalised_median_test(field, o.outlier_threshold, o.outlier_epsilon);
  return field;
}

VectorField Piv::pair(const cv::Mat& a, const cv::Mat& b) const {
  if (options_.deform) {
    if (a.type() != CV_32F || b.type() != CV_32F || a.size() != b.size())
      throw std::invalid_argument("PIV: frames must be CV_32F of one size");
    return deformed_pair(a, b);
  }
  const cv::Mat frames[2] = {a, b};
  auto out = sequence(std::span<const cv::Mat>(frames, 2));
  return std::move(out.front());
}

RowDisplacement Piv::ensemble_rows(std::span<const cv::Mat* const> a, std::span<const cv::Mat* const> b,
                                   std::span<const double> row_centres, int col0, int col1,
                                   const cv::Mat* excluded) const {
  if (a.size() != b.size() || a.empty())
    throw std::invalid_argument("PIV: ensemble needs matching, non-empty pair lists");
  return ensemble_rows([&](const PairChunk& visit) { visit(a, b); }, row_centres, col0, col1, excluded);
}

RowDisplacement Piv::ensemble_rows(const PairChunks& chunks, std::span<const double> row_centres, int col0,
                                   int col1, const cv::Mat* excluded) const {
  const Impl& im = *impl_;
  const PivOptions& o = options_;
  const std::size_t nr = row_centres.size();
  RowDisplacement out;
  out.dx.assign(nr, kNaN), out.dy.assign(nr, kNaN), out.peak.assign(nr, kNaN),
      out.peak_ratio.assign(nr, kNaN);
  out.windows.assign(nr, 0);
  out.converged.assign(nr, 1);
  std::vector<double> last_correction(nr, HUGE_VAL);
  const int sx = step_of(o.window_width, o.overlap);
  std::vector<int> x0s;
  for (int x0 = col0; x0 + im.w <= col1; x0 += sx) x0s.push_back(x0);
  const ExcludedPixels blocked = excluded ? ExcludedPixels(*excluded) : ExcludedPixels();
  auto touches = [&](double x, double y) { return blocked.touches(x, y, im.w, im.h); };
  const int threads = thread_count(o);
  im.ensure(threads);
  auto& pool = im.pool;
  // Each row's summed cross-spectrum, normalisation and window count over the chunks of a pass (the same
  // order of summation as one list of all pairs: pairs in chunk order, windows left to right).
  const std::size_t n_spec = pool.front()->n_spec;
  std::vector<fftwf_complex*> prod(nr, nullptr);
  for (auto& q : prod) q = fftwf_alloc_complex(n_spec);
  struct Freed {
    std::vector<fftwf_complex*>& v;
    ~Freed() {
      for (auto* q : v) fftwf_free(q);
    }
  } freed{prod};
  std::vector<double> norm(nr), ox(nr), oy(nr), hax(nr), hay(nr);
  std::vector<int> count(nr);
  std::vector<unsigned char> active(nr);
  bool any_pair = false, size_checked = false;
  for (int pass = 1; pass <= o.passes; ++pass) {
    for (std::size_t r = 0; r < nr; ++r) {
      active[r] = !(pass > 1 && (!std::isfinite(out.dx[r]) || !out.converged[r] || last_correction[r] < 0));
      norm[r] = 0, count[r] = 0;
      // Pass 1 without offset; later passes shift the windows of a and b by -/+ half the previous
      // displacement, by whole pixels or (subpixel_offset) exactly, by bilinear interpolation.
      ox[r] = pass > 1 ? out.dx[r] : 0.0, oy[r] = pass > 1 ? out.dy[r] : 0.0;
      if (!o.subpixel_offset) ox[r] = std::round(ox[r]), oy[r] = std::round(oy[r]);
      hax[r] = o.subpixel_offset ? 0.5 * ox[r] : static_cast<double>(static_cast<int>(ox[r]) / 2);
      hay[r] = o.subpixel_offset ? 0.5 * oy[r] : static_cast<double>(static_cast<int>(oy[r]) / 2);
    }
    chunks([&](std::span<const cv::Mat* const> a, std::span<const cv::Mat* const> b) {
      if (a.size() != b.size()) throw std::invalid_argument("PIV: ensemble needs matching pair lists");
      if (a.empty()) return;
      any_pair = true;
      if (!size_checked && excluded && !excluded->empty() &&
          (excluded->size() != a.front()->size() || excluded->type() != CV_8U))
        throw std::invalid_argument("PIV: the excluded-pixel mask must be CV_8U of the images' size");
      size_checked = true;
#pragma omp parallel for num_threads(threads) schedule(dynamic)
      for (std::size_t r = 0; r < nr; ++r) {
        if (!active[r]) continue;
        auto& ws = *pool[static_cast<std::size_t>(omp_get_thread_num())];
        const int y0 = static_cast<int>(std::lround(row_centres[r] - 0.5 * (im.h - 1)));
        const double hbx = ox[r] - hax[r], hby = oy[r] - hay[r];
        for (std::size_t q = 0; q < a.size(); ++q)
          for (int x0 : x0s) {
            const double ax = x0 - hax[r], ay = y0 - hay[r], bx = x0 + hbx, by = y0 + hby;
            if (!im.inside_at(*a[q], ax, ay) || !im.inside_at(*b[q], bx, by)) continue;
            if (touches(ax, ay) || touches(bx, by)) continue;
            const double ea = im.spectrum_at(ws, *a[q], ax, ay, ws.spec_a);
            const double eb = im.spectrum_at(ws, *b[q], bx, by, ws.spec_b);
            im.cross(ws.spec_a, ws.spec_b, prod[r], count[r] > 0);
            norm[r] += std::sqrt(ea * eb);
            ++count[r];
          }
      }
    });
    if (!any_pair) throw std::invalid_argument("PIV: ensemble needs matching, non-empty pair lists");
#pragma omp parallel for num_threads(threads) schedule(dynamic)
    for (std::size_t r = 0; r < nr; ++r) {
      if (!active[r]) continue;
      if (count[r] == 0) {
        out.dx[r] = out.dy[r] = kNaN;
        continue;
      }
      auto& ws = *pool[static_cast<std::size_t>(omp_get_thread_num())];
      std::memcpy(ws.prod, prod[r], n_spec * sizeof(fftwf_complex));
      const Peak p = im.peak(ws, norm[r], true, o.unbias);
      // A pass whose offset makes the match collapse (peak below half the previous one) has been led off
      // by a poor predictor: keep the previous pass and stop iterating this row (flagged).
      if (pass > 1 && !(p.value >= 0.5 * out.peak[r])) {
        out.converged[r] = 0;
        continue;
      }
      // A correction larger than the previous one means the iteration diverges (a broad, ambiguous
      // peak): keep the previous pass and stop iterating this row, which stays valid.
      const double correction = std::hypot(p.dx, p.dy);
      if (pass > 2 && !(correction <= last_correction[r])) {
        last_correction[r] = -1;  // stop
        continue;
      }
      if (pass > 1) last_correction[r] = correction;
      out.windows[r] = count[r];
      out.peak[r] = p.value;
      out.peak_ratio[r] = p.ratio;
      out.dx[r] = std::isfinite(p.dx) ? ox[r] + p.dx : kNaN;
      out.dy[r] = std::isfinite(p.dy) ? oy[r] + p.dy : kNaN;
    }
  }
  return out;
}

}  // namespace rheobed::reconstruct

#include <array>
#include <random>

#include "rheobed/base/constants.hpp"

namespace rheobed::reconstruct {

namespace {
DotImages dots(int cols, int rows, const std::function<std::array<double, 2>(double)>& disp, double max_disp,
               double density, double diameter, double level, unsigned long long seed) {
  std::mt19937_64 rng(seed);
  const double margin = 8 + max_disp;
  std::uniform_real_distribution<double> ux(-margin, cols + margin), uy(-margin, rows + margin);
  const auto n = static_cast<std::size_t>(std::lround(density * (cols + 2 * margin) * (rows + 2 * margin)));
  const double sigma = diameter / 4.0, s2 = std::sqrt(2.0) * sigma;
  const int reach = static_cast<int>(std::ceil(3 * sigma)) + 1;
  // Pixel (c, r) covers [c - 1/2, c + 1/2] x [r - 1/2, r + 1/2]; the integral of the unit-peak Gaussian over
  // it is (pi sigma^2 / 2) (erf(..) - erf(..)) (erf(..) - erf(..)) / (2 pi sigma^2) * 2 pi sigma^2.
  auto paint = [&](cv::Mat& img, double px, double py) {
    const int c0 = static_cast<int>(std::floor(px)) - reach, r0 = static_cast<int>(std::floor(py)) - reach;
    for (int r = std::max(0, r0); r <= std::min(rows - 1, r0 + 2 * reach); ++r) {
      const double fy = 0.5 * (std::erf((r + 0.5 - py) / s2) - std::erf((r - 0.5 - py) / s2));
      float* row = img.ptr<float>(r);
      for (int c = std::max(0, c0); c <= std::min(cols - 1, c0 + 2 * reach); ++c) {
        const double fx = 0.5 * (std::erf((c + 0.5 - px) / s2) - std::erf((c - 0.5 - px) / s2));
        row[c] += static_cast<float>(level * 2 * M_PI * sigma * sigma * fx * fy);
      }
    }
  };
  DotImages out{cv::Mat::zeros(rows, cols, CV_32F), cv::Mat::zeros(rows, cols, CV_32F)};
  for (std::size_t i = 0; i < n; ++i) {
    const double x = ux(rng), y = uy(rng);
    const auto d = disp(y);
    paint(out.a, x, y);
    paint(out.b, x + d[0], y + d[1]);
  }
  return out;
}
}  // namespace

DotImages gaussian_dots(int cols, int rows, double dx, double dy, double density, double diameter,
                        double level, unsigned long long seed) {
  return dots(
      cols, rows,
      [&](double) {
        return std::array<double, 2>{dx, dy};
      },
      std::abs(dx) + std::abs(dy), density, diameter, level, seed);
}

DotImages gaussian_dots(int cols, int rows, const std::function<double(double)>& dx_of_y, double density,
                        double diameter, double level, unsigned long long seed) {
  double top = 0;
  for (int r = 0; r < rows; ++r) top = std::max(top, std::abs(dx_of_y(r)));
  return dots(
      cols, rows,
      [&](double y) {
        return std::array<double, 2>{dx_of_y(y), 0.0};
      },
      top + 2, density, diameter, level, seed);
}

}  // namespace rheobed::reconstruct
