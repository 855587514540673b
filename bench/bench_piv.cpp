// bench-piv: PIV throughput and accuracy against OpenPIV's settings (the benchmark), and frame
// decoding reported separately.
//
//   bench-piv [--repeat N] [--threads T]
// For 1024x1024 and 2048x2048 16-bit frames of Gaussian particle images (density 0.05 px^-1, e^-2
// diameter 3 px, uniform sub-pixel shifts): 32-px windows, 50 % overlap (63x63 vectors at 1024^2);
//  - single pass (OpenPIV's extended_search_area_piv with the same window, overlap and Gaussian peak fit),
//    independent pairs and consecutive pairs of a sequence (which reuse each frame's window spectra);
//  - accuracy mode: a second pass with the windows offset by the first pass's displacement;
//  - RMS error of the valid vectors against the exact shift, rejected vectors;
//  - decoding of the same frame as 16-bit TIFF and PNG (cv::imread), which is not in the PIV figures.
// Medians over --repeat runs. Last line: `piv pairs_per_s_1024=... pairs_per_s_1024_accuracy=...
// rms_px_single=... rms_px_accuracy=... pairs_per_s_2048=... threads=...`.
#include <omp.h>
#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "rheobed/base/stats.hpp"
#include "rheobed/reconstruct/piv.hpp"

namespace rc = rheobed::reconstruct;
using Clock = std::chrono::steady_clock;

namespace {

using rheobed::base::median;

// 16-bit quantisation of a float image (what a camera file holds).
cv::Mat quantise16(const cv::Mat& f) {
  cv::Mat q;
  f.convertTo(q, CV_16U);
  cv::Mat back;
  q.convertTo(back, CV_32F);
  return back;
}

// The four uniform sub-pixel shifts and their 16-bit frame pairs (offset 200, peak 4000).
constexpr double shifts[][2] = {{1.3, -0.4}, {2.71, 0.55}, {-0.62, 1.93}, {0.18, -2.37}};
void uniform_pairs(int size, std::vector<cv::Mat>& a, std::vector<cv::Mat>& b) {
  for (int s = 0; s < 4; ++s) {
    const auto im = rc::gaussian_dots(size, size, shifts[s][0], shifts[s][1], 0.05, 3.0, 4000, 100 + s);
    a.push_back(quantise16(im.a + 200.0f));
    b.push_back(quantise16(im.b + 200.0f));
  }
}

struct Result {
  double s_pair = 0, s_pair_sequence = 0, s_pair_accuracy = 0, rms_single = 0, rms_accuracy = 0;
  int vectors = 0, rejected_single = 0, rejected_accuracy = 0;
};

// Image deformation (PivOptions::deform; OpenPIV's windef 64 -> 32 with the same grid): uniform shifts
// and a shear layer (u = 4 px tanh((y - H/2)/(H/8)): at 1024^2 a gradient of up to 0.031 px/px, 1 px of
// displacement change across a 32-px window) on the 1024^2 frames; the error of the valid vectors against
// the exact displacement (for the shear layer: its mean over the window's rows).
struct DeformResult {
  double s_pair = 0, rms_uniform = 0, rms_shear = 0, rms_shear_single = 0;
  int rejected = 0;
};

DeformResult measure_deform(int size, int repeat, int threads, int passes, int scale) {
  std::vector<cv::Mat> a, b;
  uniform_pairs(size, a, b);
  const double h = size;
  auto shear = [h](double y) { return 4.0 * std::tanh((y - 0.5 * h) / (h / 8)); };
  const auto sh = rc::gaussian_dots(size, size, shear, 0.05, 3.0, 4000, 77);
  const cv::Mat sa = quantise16(sh.a + 200.0f), sb = quantise16(sh.b + 200.0f);
  rc::PivOptions o;
  o.deform = true;
  o.passes = passes;
  o.first_window_scale = scale;
  o.threads = threads;
  const rc::Piv piv(o);
  piv.pair(a[0], b[0]);  // warm up
  DeformResult r;
  std::vector<double> t;
  double se = 0;
  int n = 0;
  for (int k = 0; k < repeat; ++k) {
    const int s = k % 4;
    const auto t0 = Clock::now();
    const auto f = piv.pair(a[static_cast<std::size_t>(s)], b[static_cast<std::size_t>(s)]);
    t.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    if (k < 4) {
      r.rejected += f.rejected();
      for (std::size_t q = 0; q < f.u.size(); ++q)
        if (f.valid[q]) se += std::pow(f.u[q] - shifts[s][0], 2) + std::pow(f.v[q] - shifts[s][1], 2), n += 2;
    }
  }
  r.s_pair = median(t);
  r.rms_uniform = std::sqrt(se / n);
  // The shear layer, against the window-mean displacement (what a window can measure).
  auto shear_rms = [&](const rc::VectorField& f, int window) {
    double e2 = 0;
    int m = 0;
    for (std::size_t q = 0; q < f.u.size(); ++q) {
      if (!f.valid[q]) continue;
      double mean = 0;
      for (int row = 0; row < window; ++row) mean += shear(f.y[q] - 0.5 * (window - 1) + row);
      mean /= window;
      e2 += std::pow(f.u[q] - mean, 2) + std::pow(f.v[q], 2), m += 2;
    }
    return std::sqrt(e2 / m);
  };
  r.rms_shear = shear_rms(piv.pair(sa, sb), o.window_height);
  rc::PivOptions single;
  single.threads = threads;
  r.rms_shear_single = shear_rms(rc::Piv(single).pair(sa, sb), single.window_height);
  return r;
}

Result measure(int size, int repeat, int threads) {
  std::vector<cv::Mat> a, b;
  uniform_pairs(size, a, b);
  Result r;
  for (int passes : {1, 2}) {
    rc::PivOptions o;
    o.passes = passes;
    o.threads = threads;
    const rc::Piv piv(o);
    piv.pair(a[0], b[0]);  // warm up (buffers)
    std::vector<double> t;
    double se = 0;
    int n = 0, rejected = 0;
    for (int k = 0; k < repeat; ++k) {
      const int s = k % 4;
      const auto t0 = Clock::now();
      const auto f = piv.pair(a[static_cast<std::size_t>(s)], b[static_cast<std::size_t>(s)]);
      t.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
      r.vectors = static_cast<int>(f.u.size());
      if (k < 4) {
        rejected += f.rejected();
        for (std::size_t q = 0; q < f.u.size(); ++q)
          if (f.valid[q])
            se += std::pow(f.u[q] - shifts[s][0], 2) + std::pow(f.v[q] - shifts[s][1], 2), n += 2;
      }
    }
    const double rms = std::sqrt(se / n);
    if (passes == 1) {
      r.s_pair = median(t), r.rms_single = rms, r.rejected_single = rejected;
      // A sequence a0 b0 a0 b0 ...: consecutive pairs share frames.
      std::vector<cv::Mat> seq;
      for (int k = 0; k <= 10; ++k) seq.push_back(k % 2 ? b[0] : a[0]);
      std::vector<double> ts;
      for (int k = 0; k < std::max(1, repeat / 4); ++k) {
        const auto t0 = Clock::now();
        piv.sequence(seq);
        ts.push_back(std::chrono::duration<double>(Clock::now() - t0).count() / 10);
      }
      r.s_pair_sequence = median(ts);
    } else {
      r.s_pair_accuracy = median(t), r.rms_accuracy = rms, r.rejected_accuracy = rejected;
    }
  }
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench-piv: PIV pairs per second and accuracy at OpenPIV's settings"};
  int repeat = 20, threads = 0;
  app.add_option("--repeat", repeat, "timed pairs per configuration (median reported)")
      ->check(CLI::PositiveNumber);
  app.add_option("--threads", threads, "OpenMP threads (0: all)");
  CLI11_PARSE(app, argc, argv);
  const int used = threads > 0 ? threads : omp_get_max_threads();
  std::printf("# PIV: 32-px windows, 50 %% overlap, Gaussian peak fit; %d thread(s); medians of %d pairs\n",
              used, repeat);
  std::printf("%-6s %8s %12s %12s %14s %12s %12s %10s %10s\n", "size", "vectors", "single_ms", "sequence_ms",
              "accuracy_ms", "rms_single", "rms_accur", "rej_single", "rej_accur");
  Result r1024, r2048;
  for (int size : {1024, 2048}) {
    const Result r = measure(size, size == 2048 ? std::max(3, repeat / 4) : repeat, threads);
    (size == 1024 ? r1024 : r2048) = r;
    std::printf("%-6d %8d %12.2f %12.2f %14.2f %12.4f %12.4f %10d %10d\n", size, r.vectors, 1e3 * r.s_pair,
                1e3 * r.s_pair_sequence, 1e3 * r.s_pair_accuracy, r.rms_single, r.rms_accuracy,
                r.rejected_single, r.rejected_accuracy);
  }
  // Image deformation at 1024^2: OpenPIV's windef settings (32 -> 32, 64 -> 32) and more passes.
  std::printf(
      "# image deformation (1024^2, 32-px final windows, 50 %% overlap): %-4s %6s %10s %12s %12s %14s %8s\n",
      "", "passes", "ms", "rms_uniform", "rms_shear", "rms_shear_1pass", "rejected");
  DeformResult best;
  for (const auto& [passes, scale] : {std::pair{2, 1}, {2, 2}, {3, 2}, {4, 2}}) {
    const DeformResult d = measure_deform(1024, std::max(4, repeat / 2), threads, passes, scale);
    std::printf("#   first window %2d px %6d %10.2f %12.4f %12.4f %14.4f %8d\n", 32 * scale, passes,
                1e3 * d.s_pair, d.rms_uniform, d.rms_shear, d.rms_shear_single, d.rejected);
    if (passes == 2 && scale == 2) best = d;
  }
  // Decoding, reported apart from PIV.
  const auto im = rc::gaussian_dots(1024, 1024, 1.0, 0.0, 0.05, 3.0, 4000, 1);
  cv::Mat q;
  cv::Mat(im.a + 200.0f).convertTo(q, CV_16U);
  const auto dir = std::filesystem::temp_directory_path();
  const std::string tif = (dir / "rheobed_bench_piv.tif").string(),
                    png = (dir / "rheobed_bench_piv.png").string();
  cv::imwrite(tif, q, {cv::IMWRITE_TIFF_COMPRESSION, 1});
  cv::imwrite(png, q);
  for (const auto& f : {tif, png}) {
    std::vector<double> t;
    for (int k = 0; k < 10; ++k) {
      const auto t0 = Clock::now();
      const cv::Mat m = cv::imread(f, cv::IMREAD_UNCHANGED);
      t.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
      if (m.empty()) return 1;
    }
    std::printf("# decode 1024^2 16-bit %s: %.2f ms per frame\n", f.substr(f.size() - 3).c_str(),
                1e3 * median(t));
    std::filesystem::remove(f);
  }
  std::printf(
      "piv pairs_per_s_1024=%.1f pairs_per_s_1024_sequence=%.1f pairs_per_s_1024_accuracy=%.1f "
      "rms_px_single=%.4f rms_px_accuracy=%.4f pairs_per_s_2048=%.2f pairs_per_s_1024_deform=%.2f "
      "rms_px_deform=%.4f rms_px_deform_shear=%.4f threads=%d\n",
      1 / r1024.s_pair, 1 / r1024.s_pair_sequence, 1 / r1024.s_pair_accuracy, r1024.rms_single,
      r1024.rms_accuracy, 1 / r2048.s_pair, 1 / best.s_pair, best.rms_uniform, best.rms_shear, used);
  return 0;
}
