// PIV against exact displacements: Gaussian-dot images shifted uniformly and by a shear flow.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <functional>
#include <random>

#include "rheobed/reconstruct/bspline.hpp"
#include "rheobed/reconstruct/piv.hpp"

namespace rc = rheobed::reconstruct;

namespace {

struct Error {
  double rms = 0;
  int rejected = 0;
};

Error uniform_shift_error(int passes, int images, int size) {
  rc::PivOptions o;
  o.passes = passes;
  const rc::Piv piv(o);
  double se = 0;
  int n = 0;
  Error e;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> shift(-3.5, 3.5);
  for (int s = 0; s < images; ++s) {
    const double dx = shift(rng), dy = shift(rng);
    const auto im = rc::gaussian_dots(size, size, dx, dy, 0.05, 3.0, 1000, 100 + s);
    const auto f = piv.pair(im.a, im.b);
    e.rejected += f.rejected();
    for (std::size_t k = 0; k < f.u.size(); ++k)
      if (f.valid[k]) se += std::pow(f.u[k] - dx, 2) + std::pow(f.v[k] - dy, 2), n += 2;
  }
  e.rms = std::sqrt(se / n);
  return e;
}

}  // namespace

TEST(Piv, SubpixelGaussianFitIsExactOnAGaussian) {
  for (double x0 : {-0.45, -0.2, 0.0, 0.13, 0.37}) {
    auto g = [&](double x) { return std::exp(-0.5 * (x - x0) * (x - x0) / 0.8); };
    EXPECT_NEAR(rc::subpixel_peak(g(-1), g(0), g(1)), x0, 1e-12);
  }
  // A non-positive neighbour falls back to the parabola, which is exact on a parabola.
  auto q = [](double x) { return 1.0 - (x - 0.2) * (x - 0.2); };
  EXPECT_NEAR(rc::subpixel_peak(-0.2, q(0), q(1)), (-0.2 - q(1)) / (2 * (-0.2 - 2 * q(0) + q(1))), 1e-15);
}

// The accuracy targets on uniform sub-pixel shifts: OpenPIV's 0.068 px RMS for a single pass,
// <= 0.05 px with the window-offset second pass (measured 0.046 and 0.030 px at 1024^2).
TEST(Piv, UniformShiftAccuracySinglePassAndWindowOffset) {
  const Error one = uniform_shift_error(1, 6, 256);
  const Error two = uniform_shift_error(2, 6, 256);
  EXPECT_LT(one.rms, 0.068) << "single pass";
  EXPECT_LT(two.rms, 0.05) << "window offset";
  EXPECT_LT(two.rms, one.rms);
  EXPECT_EQ(two.rejected, 0);
  std::printf("uniform shift RMS error: single pass %.4f px, two passes %.4f px\n", one.rms, two.rms);
}

// Beyond a quarter of the window the single pass loses pairs; the offset pass recovers the displacement.
TEST(Piv, LargeDisplacementNeedsTheOffsetPass) {
  const auto im = rc::gaussian_dots(256, 256, 9.3, -6.6, 0.05, 3.0, 1000, 5);
  rc::PivOptions o;
  o.passes = 3;
  const auto f = rc::Piv(o).pair(im.a, im.b);
  double se = 0;
  int n = 0;
  for (std::size_t k = 0; k < f.u.size(); ++k)
    if (f.valid[k]) se += std::pow(f.u[k] - 9.3, 2) + std::pow(f.v[k] + 6.6, 2), n += 2;
  EXPECT_LT(std::sqrt(se / n), 0.06);
  EXPECT_LT(f.rejected(), static_cast<int>(f.u.size()) / 20);
}

TEST(Piv, NormalisedMedianTestFindsInjectedOutliersOnly) {
  const auto im = rc::gaussian_dots(320, 320, 2.2, 0.7, 0.05, 3.0, 1000, 9);
  rc::PivOptions o;
  o.passes = 2;
  auto f = rc::Piv(o).pair(im.a, im.b);
  ASSERT_EQ(f.rejected(), 0);
  const std::size_t bad[] = {25, 77, 130, 200};
  for (std::size_t k : bad) f.u[k] += 4.0;
  const int rejected = rc::normalised_median_test(f, 2.0, 0.1);
  EXPECT_EQ(rejected, 4);
  for (std::size_t k : bad) EXPECT_EQ(f.valid[k], 0);
  rc::replace_outliers(f);
  for (std::size_t k : bad) EXPECT_NEAR(f.u[k], 2.2, 0.1);
}

// Ensemble rows of a linear shear flow: the row estimate is the displacement at the row centre, and the
// ensemble over pairs succeeds on sparse images where a single window has too few particles.
TEST(Piv, EnsembleRowsFollowAShearFlowOnSparseImages) {
  auto u = [](double y) { return 0.5 + 3.0 * y / 320.0; };
  std::vector<rc::DotImages> pairs;
  for (int s = 0; s < 16; ++s) pairs.push_back(rc::gaussian_dots(256, 320, u, 0.0015, 3.0, 1000, 40 + s));
  std::vector<const cv::Mat*> a, b;
  for (const auto& p : pairs) a.push_back(&p.a), b.push_back(&p.b);
  std::vector<double> rows;
  for (double r = 40; r <= 280; r += 20) rows.push_back(r);
  rc::PivOptions o;
  o.window_height = 16;
  o.passes = 2;
  o.unbias = false;  // the classic integer-offset ensemble suits small particle images
  o.subpixel_offset = false;
  const rc::Piv piv(o);
  const auto d = piv.ensemble_rows(a, b, rows, 0, 256);
  double se_ensemble = 0;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    EXPECT_NEAR(d.dx[k], u(rows[k]), 0.05) << "row " << rows[k];
    EXPECT_NEAR(d.dy[k], 0.0, 0.05);
    EXPECT_GT(d.peak_ratio[k], 1.5);
    EXPECT_GE(d.windows[k], 16 * 13);  // 15 windows a row, minus those the offset pushes out
    se_ensemble += std::pow(d.dx[k] - u(rows[k]), 2);
  }
  // Instantaneous vectors of the same windows (one pair, ~1 particle per 16x32 window) scatter far more.
  const auto f = piv.pair(pairs[0].a, pairs[0].b);
  int good = 0;
  for (std::size_t k = 0; k < f.u.size(); ++k)
    if (f.valid[k] && std::abs(f.u[k] - u(f.y[k])) < 0.1) ++good;
  EXPECT_LT(good, static_cast<int>(0.7 * static_cast<double>(f.u.size())));
  EXPECT_LT(std::sqrt(se_ensemble / static_cast<double>(rows.size())), 0.03);
}

// Particle images as large as a sizeable part of the window (the beads of a laser-sheet bed image) give
// broad correlation peaks: circular correlation then biases towards zero displacement and the integer
// offset does not remove it; the lag-weight correction and the sub-pixel offset do.
TEST(Piv, LargeParticleImagesNeedTheUnbiasedSubpixelOffsetEnsemble) {
  const double shift = 1.37;
  std::vector<rc::DotImages> pairs;
  for (int s = 0; s < 6; ++s)
    pairs.push_back(rc::gaussian_dots(256, 96, shift, 0.0, 0.004, 16.0, 1000, 70 + s));
  std::vector<const cv::Mat*> a, b;
  for (const auto& p : pairs) a.push_back(&p.a), b.push_back(&p.b);
  const double rows[] = {30.0, 48.0, 66.0};
  rc::PivOptions o;
  o.window_width = 64;
  o.window_height = 20;
  o.passes = 3;
  o.unbias = true;
  o.subpixel_offset = true;
  const auto good = rc::Piv(o).ensemble_rows(a, b, rows, 0, 256);
  o.unbias = false;
  o.subpixel_offset = false;
  const auto classic = rc::Piv(o).ensemble_rows(a, b, rows, 0, 256);
  double e_good = 0, e_classic = 0;
  for (int k = 0; k < 3; ++k) {
    e_good = std::max(e_good, std::abs(good.dx[k] - shift));
    e_classic = std::max(e_classic, std::abs(classic.dx[k] - shift));
  }
  EXPECT_LT(e_good, 0.03);
  EXPECT_GT(e_classic, 2 * e_good);
  std::printf(
      "16-px particle images, 1.37 px shift: max error %.3f px unbiased sub-pixel offset, %.3f px classic\n",
      e_good, e_classic);
}

TEST(Piv, FeaturelessWindowsGiveNoVectorAndRowsOutsideTheImageNaN) {
  const cv::Mat flat(128, 128, CV_32F, cv::Scalar(500.0f));
  rc::PivOptions o;
  const rc::Piv piv(o);
  const auto f = piv.pair(flat, flat);
  for (std::size_t k = 0; k < f.u.size(); ++k)
    EXPECT_FALSE(f.valid[k] && std::isfinite(f.u[k]) && f.peak[k] > 0.5);
  const cv::Mat* a[] = {&flat};
  const double rows[] = {5.0, 64.0};
  const auto d = piv.ensemble_rows(a, a, rows, 0, 128);
  EXPECT_TRUE(std::isnan(d.dx[0]));  // the window would leave the image
  EXPECT_EQ(d.windows[0], 0);
  EXPECT_THROW(rc::Piv(rc::PivOptions{2, 2}), rheobed::base::InputError);  // below kPivWindowPx
}

// B-spline interpolation (bspline.hpp) against truths it does not share: a spline of degree n reproduces
// polynomials of degree <= n exactly (away from the mirrored boundary), passes through every pixel, and
// a sub-pixel shift of the exact, pixel-integrated rendering of Gaussian dots (gaussian_dots: erf per
// pixel, not a spline) is matched to a small fraction of the dot level, the quintic closer than the cubic.
// Mutations tried: the quintic weight w[2]'s t^4 term 30 -> 20 (the cubic-polynomial error 0.2); the
// column pass skipped (the pixels are no longer reproduced).
TEST(BSpline, ReproducesPolynomialsPixelsAndShiftedDots) {
  const int n = 48;
  cv::Mat poly(n, n, CV_32F);
  auto f = [](double x, double y) {
    return 2.0 + 0.3 * x - 0.2 * y + 0.01 * x * y + 0.004 * x * x - 1e-4 * x * x * x + 2e-4 * y * y * x;
  };
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) poly.at<float>(r, c) = static_cast<float>(f(c, r));
  for (const int degree : {3, 5}) {
    const cv::Mat coeff = rc::bspline_coefficients(poly, degree);
    double worst_pixel = 0, worst_poly = 0;
    for (int r = 0; r < n; ++r)
      for (int c = 0; c < n; ++c)
        worst_pixel = std::max(
            worst_pixel,
            static_cast<double>(std::abs(rc::bspline_sample(coeff, c, r, degree) - poly.at<float>(r, c))));
    for (double y = 16.1; y < 32; y += 1.37)
      for (double x = 16.3; x < 32; x += 1.21)
        worst_poly = std::max(
            worst_poly, std::abs(static_cast<double>(rc::bspline_sample(coeff, x, y, degree)) - f(x, y)));
    EXPECT_LT(worst_pixel, 2e-4) << degree;  // float round-off of values ~10
    EXPECT_LT(worst_poly, 2e-4) << degree;
  }
  // Dots 3 px across (e^-2), shifted by (0.37, -0.61) px: spline of a at x - d against the exact b.
  const auto im = rc::gaussian_dots(96, 96, 0.37, -0.61, 0.05, 3.0, 1000, 3);
  double rms[2] = {0, 0};
  for (const int degree : {3, 5}) {
    const cv::Mat coeff = rc::bspline_coefficients(im.a, degree);
    double se = 0;
    int m = 0;
    for (int r = 8; r < 88; ++r)
      for (int c = 8; c < 88; ++c, ++m)
        se += std::pow(
            static_cast<double>(rc::bspline_sample(coeff, c - 0.37, r + 0.61, degree) - im.b.at<float>(r, c)),
            2);
    rms[degree == 3 ? 0 : 1] = std::sqrt(se / m);
  }
  std::printf("shifted dots, RMS interpolation error / level: cubic %.4f, quintic %.4f\n", rms[0] / 1000,
              rms[1] / 1000);
  EXPECT_LT(rms[1], rms[0]);
  EXPECT_LT(rms[1] / 1000, 0.02);
  EXPECT_THROW(rc::bspline_coefficients(poly, 4), std::invalid_argument);
  // The block sampler (what the image deformation uses) is the point sampler, positions outside clamped
  // alike.
  for (const int degree : {3, 5}) {
    const cv::Mat coeff = rc::bspline_coefficients(im.a, degree);
    std::vector<float> x, y, out(200);
    for (int k = 0; k < 200; ++k)
      x.push_back(static_cast<float>(-3 + 0.53 * k)), y.push_back(static_cast<float>(100 - 0.61 * k));
    rc::bspline_sample(coeff, x.data(), y.data(), 200, out.data(), degree);
    for (int k = 0; k < 200; ++k)
      EXPECT_NEAR(
          out[static_cast<std::size_t>(k)],
          rc::bspline_sample(coeff, x[static_cast<std::size_t>(k)], y[static_cast<std::size_t>(k)], degree),
          1e-3)
          << degree << " " << k;
  }
}

namespace {
double deform_rms(const rc::PivOptions& o, const std::function<rc::DotImages(int)>& make,
                  const std::function<std::array<double, 2>(const rc::VectorField&, std::size_t, int)>& truth,
                  int images) {
  const rc::Piv piv(o);
  double se = 0;
  int n = 0;
  for (int s = 0; s < images; ++s) {
    const auto im = make(s);
    const auto f = piv.pair(im.a, im.b);
    for (std::size_t k = 0; k < f.u.size(); ++k) {
      if (!f.valid[k]) continue;
      const auto t = truth(f, k, s);
      se += std::pow(f.u[k] - t[0], 2) + std::pow(f.v[k] - t[1], 2), n += 2;
    }
  }
  return std::sqrt(se / n);
}
}  // namespace

// Iterative image deformation (PivOptions::deform) on uniform sub-pixel shifts and on a shear layer
// (4 px tanh across the image: up to 1 px of displacement change across a 32-px window), against the exact
// displacement (for the shear layer the window's mean, what a window can measure). Issue 15's target is
// 0.008 px (OpenPIV's windef 64 -> 32 reaches 0.0084 on these images, bench-piv); measured at 512^2: 0.0036
// uniform and 0.0069 sheared with 64 -> 32 (the edge windows, whose warped samples leave the image, weigh
// more at this size than at 1024^2), against 0.031 and 0.031 for the window-offset second pass.
// Mutation tried: the cubic spline instead of the quintic (uniform 0.0086). (In bench-piv at 1024^2 with
// the cubic spline, adding the residual to the predictor at the window centre instead of the window's mean
// warp gave 0.0245 px against 0.0092 for 32 -> 32.)
TEST(Piv, ImageDeformationReachesThousandthsOfAPixel) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> shift(-3.0, 3.0);
  std::vector<std::array<double, 2>> shifts(4);
  for (auto& s : shifts) s = {shift(rng), shift(rng)};
  const int size = 512;
  auto uniform = [&](int s) {
    return rc::gaussian_dots(size, size, shifts[static_cast<std::size_t>(s)][0],
                             shifts[static_cast<std::size_t>(s)][1], 0.05, 3.0, 1000, 60 + s);
  };
  auto uniform_truth = [&](const rc::VectorField&, std::size_t, int s) {
    return shifts[static_cast<std::size_t>(s)];
  };
  auto layer = [&](double y) { return 4.0 * std::tanh((y - 0.5 * size) / 128.0); };  // bench-piv's gradient
  auto sheared = [&](int s) { return rc::gaussian_dots(size, size, layer, 0.05, 3.0, 1000, 80 + s); };
  auto sheared_truth = [&](const rc::VectorField& f, std::size_t k, int) {
    double mean = 0;
    for (int row = 0; row < 32; ++row) mean += layer(f.y[k] - 15.5 + row);
    return std::array<double, 2>{mean / 32, 0.0};
  };
  rc::PivOptions deform;
  deform.deform = true;
  deform.passes = 2;
  deform.first_window_scale = 2;
  rc::PivOptions offset;
  offset.passes = 2;
  const double d_uniform = deform_rms(deform, uniform, uniform_truth, 4);
  const double d_sheared = deform_rms(deform, sheared, sheared_truth, 2);
  const double o_uniform = deform_rms(offset, uniform, uniform_truth, 4);
  const double o_sheared = deform_rms(offset, sheared, sheared_truth, 2);
  std::printf(
      "RMS error: deformation 64 -> 32 uniform %.4f px, sheared %.4f px; window offset %.4f, %.4f px\n",
      d_uniform, d_sheared, o_uniform, o_sheared);
  EXPECT_LT(d_uniform, 0.005);
  EXPECT_LT(d_sheared, 0.008);
  EXPECT_LT(d_uniform, o_uniform / 4);
  EXPECT_LT(d_sheared, o_sheared / 4);
  // Options: a larger first window without deformation, or with a single pass, is refused.
  rc::PivOptions bad;
  bad.first_window_scale = 2;
  bad.passes = 2;
  EXPECT_THROW(rc::Piv{bad}, rheobed::base::InputError);
  bad.deform = true;
  bad.passes = 1;
  EXPECT_THROW(rc::Piv{bad}, rheobed::base::InputError);
}
