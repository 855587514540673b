// Particle image velocimetry by FFT cross-correlation of interrogation windows (Willert & Gharib 1991;
// Raffel et al., "Particle Image Velocimetry", 3rd ed., ch. 5-6):
//  - each window's mean is removed; R(d) = sum_p a(p) b(p + d) by FFTW (single precision, r2c/c2r) and
//    normalised by sqrt(sum a^2 sum b^2), so the peak is a correlation coefficient;
//  - integer peak, then the three-point Gaussian fit in each direction (parabolic where a neighbour <= 0);
//  - multi-pass with window offset (Westerweel, Dabiri & Gharib 1997): pass k > 1 shifts the windows of
//    frame a and b by -/+ half the rounded displacement of pass k-1, so the residual is sub-pixel and the
//    in-plane loss of pairs vanishes;
//  - outliers by the normalised median test (Westerweel & Scarano 2005) over the 3x3 neighbourhood;
//  - ensemble correlation (Meinhart, Wereley & Santiago 2000): correlation planes summed over many pairs
//    (and here over every window of a row of windows) before the peak search, for low-texture images.
// Coordinates are image pixels: u along +column (x), v along +row (down the image). A window covering
// columns [x0, x0 + W) has its centre at x0 + (W - 1)/2.
#pragma once

#include "rheobed/base/error.hpp"
#include "rheobed/base/range.hpp"

#include <opencv2/core.hpp>

#include <functional>
#include <memory>
#include <span>
#include <vector>

namespace rheobed::reconstruct {

struct PivOptions {
  int window_width = 32;
  int window_height = 32;
  double overlap = 0.5;  // grid step = window (1 - overlap), in both directions
  int passes = 1;        // 1: single pass; >= 2: window-offset passes
  double outlier_threshold = 2.0;
  double outlier_epsilon = 0.1;  // [px]
  int threads = 0;               // 0: all (OpenMP)
  // Divide the correlation plane by the fraction of pixel pairs at each lag before the peak search
  // (searching |d| <= a quarter window), which removes the bias towards zero displacement of circular
  // correlation; large for particle images comparable to the window (beads), negligible for small dots.
  bool unbias = false;
  // Offset the windows of later passes by the exact (fractional, bilinear-interpolated) displacement
  // rather than whole pixels, so the final peak sits at zero residual where the symmetric three-point fit
  // is unbiased whatever the peak's shape (broad, elongated bead-edge peaks). Off: the classic integer
  // window offset (Westerweel et al. 1997), OpenPIV's practice.
  bool subpixel_offset = false;
  // Iterative image deformation (Scarano 2002, "Iterative image deformation methods in PIV"; OpenPIV's
  // windef, PIVlab): every pass after the first correlates windows of both frames warped symmetrically by
  // the previous pass's displacement field, bilinear between its window centres (frame a sampled at
  // x - d/2, frame b at x + d/2, by cubic B-splines: bspline.hpp), and adds the residual to the predictor.
  // Displacement gradients across a window then no longer broaden the peak, and the final peak sits at
  // zero residual. Instantaneous PIV only (pair, sequence); subpixel_offset is moot with it.
  bool deform = false;
  // With deform: pass 1's windows are this many times the window (e.g. 2: 64 -> 32 px), so that the first
  // predictor holds more particle images and larger displacements; the later passes use the window.
  int first_window_scale = 1;
};

// The bounds of the options, written once: Piv's constructor (validate) and experiment.toml's
// processing.piv_* keys use them.
inline constexpr base::config::IntRange kPivWindowPx{4, 1024};
inline constexpr base::config::IntRange kPivPasses{1, 8};
inline const base::config::Range kPivOverlap = base::config::Range::right_open(0, 1);
inline constexpr base::config::IntRange kPivFirstWindowScale{1, 4};
// InputError naming the option ("piv.window_width") and its bound.
void validate(const PivOptions& options, const std::string& source = "PIV options");

// Pixels no PIV window may touch (non-zero in a CV_8U mask: a reflection masked by processing.mask_image),
// kept as an integral image, so that whether a window touches one is four lookups.
class ExcludedPixels {
 public:
  ExcludedPixels() = default;
  explicit ExcludedPixels(const cv::Mat& mask);  // an empty mask: nothing excluded
  // Whether the w x h window whose top-left corner is at (x, y) [px, sub-pixel] touches an excluded pixel.
  bool touches(double x, double y, int w, int h) const;

 private:
  cv::Mat sum_;
};

struct VectorField {
  int nx = 0, ny = 0;                // vectors per row and per column of the grid
  std::vector<double> x, y;          // window centres [px], row-major (ny rows of nx)
  std::vector<double> u, v;          // displacement [px per frame pair]
  std::vector<double> peak;          // correlation coefficient at the peak
  std::vector<unsigned char> valid;  // 0: rejected by the normalised median test or no peak
  int rejected() const;
};

struct RowDisplacement {
  std::vector<double> dx, dy;            // displacement of each row of windows [px]
  std::vector<double> peak;              // ensemble correlation coefficient at the peak
  std::vector<double> peak_ratio;        // primary / secondary peak (> 1; NaN without a secondary)
  std::vector<int> windows;              // window correlations summed into the row
  std::vector<unsigned char> converged;  // 0: a later pass made the peak collapse; the previous pass kept
};

class Piv {
 public:
  explicit Piv(const PivOptions& options);
  ~Piv();
  Piv(const Piv&) = delete;
  Piv& operator=(const Piv&) = delete;

  const PivOptions& options() const { return options_; }

  // Instantaneous PIV of one pair (CV_32F, same size) on the regular grid covering the image.
  VectorField pair(const cv::Mat& a, const cv::Mat& b) const;
  // The same for consecutive pairs (0,1), (1,2), ... of a sequence; the first pass reuses each frame's
  // window spectra for both of its pairs.
  std::vector<VectorField> sequence(std::span<const cv::Mat> frames) const;

  // Ensemble correlation of rows of windows: for every row centre (image row coordinate, the window's
  // centre row), the correlation planes of all windows with x0 in [col0, col1 - W] (step from the
  // overlap) and of all given pairs (a[i], b[i]) are summed, then the peak is found. Passes as above, the
  // offset per row from the previous pass. Rows whose window leaves the image get NaN. With `excluded`
  // (CV_8U, the images' size, non-zero = a pixel no window may touch, e.g. a reflection masked by
  // processing.mask_image) a window whose a- or b-position touches one is left out.
  RowDisplacement ensemble_rows(std::span<const cv::Mat* const> a, std::span<const cv::Mat* const> b,
                                std::span<const double> row_centres, int col0, int col1,
                                const cv::Mat* excluded = nullptr) const;
  // The same over pairs that arrive in chunks (frames streamed from disk a burst at a time): `chunks` is
  // called once per pass and must hand `visit` the same chunks of pairs (a[i], b[i]) in the same order each
  // time; a chunk's frames need to live only while `visit` runs. The sums run in the order of one list of
  // all the pairs, so the result is the span version's bit for bit.
  using PairChunk = std::function<void(std::span<const cv::Mat* const>, std::span<const cv::Mat* const>)>;
  using PairChunks = std::function<void(const PairChunk& visit)>;
  RowDisplacement ensemble_rows(const PairChunks& chunks, std::span<const double> row_centres, int col0,
                                int col1, const cv::Mat* excluded = nullptr) const;

 private:
  struct Impl;
  // Instantaneous PIV of one pair with image deformation (options.deform).
  VectorField deformed_pair(const cv::Mat& a, const cv::Mat& b) const;
  PivOptions options_;
  std::unique_ptr<Impl> impl_;
  std::unique_ptr<Impl> first_;  // pass 1's windows when first_window_scale > 1
};

// Normalised median test over the 3x3 neighbourhood of each vector (in place on field.valid): a vector is
// rejected when |u - u_med| / (r_med + eps) > threshold in either component, with u_med the median of its
// valid neighbours and r_med the median of their residuals about it. Returns the number rejected.
int normalised_median_test(VectorField& field, double threshold, double epsilon);

// Replaces each rejected vector by the median of its valid neighbours (kept rejected in `valid`).
void replace_outliers(VectorField& field);

// Sub-pixel position of a peak from three samples at -1, 0, +1: Gaussian fit, parabolic when a sample <= 0.
double subpixel_peak(double minus, double centre, double plus);

}  // namespace rheobed::reconstruct

namespace rheobed::reconstruct {

// A pair of synthetic PIV images (CV_32F) of Gaussian particle images, the standard accuracy test
// (Raffel et al. ch. 6): `density` particles per pixel at uniform random positions, e^-2 diameter
// `diameter` px, each pixel integrating the Gaussian exactly (erf), peak level `level`; frame b has every
// particle displaced by (dx, dy) px, so the exact answer is known at every window. Seeded.
struct DotImages {
  cv::Mat a, b;
};
DotImages gaussian_dots(int cols, int rows, double dx, double dy, double density, double diameter,
                        double level, unsigned long long seed);
// The same with a shear flow: every particle at row coordinate y moves by (dx_of_y(y), 0).
DotImages gaussian_dots(int cols, int rows, const std::function<double(double)>& dx_of_y, double density,
                        double diameter, double level, unsigned long long seed);

}  // namespace rheobed::reconstruct
