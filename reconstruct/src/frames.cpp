#include "rheobed/reconstruct/frames.hpp"

#include <opencv2/imgcodecs.hpp>

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

namespace rheobed::reconstruct {

namespace fs = std::filesystem;

namespace {

// cv::imread with what the decoders print kept off the terminal: libpng and libtiff write their own
// diagnostics to stderr ("libpng error: Read Error"), before the one-line message rheobed gives. They are
// caught in a memory file for the decode and returned in `diagnostics` (first line) instead.
cv::Mat read_image(const std::string& name, std::string& diagnostics) {
  std::fflush(stderr);
  const int saved = ::dup(STDERR_FILENO);
  const int capture = ::memfd_create("rheobed-decoder-messages", MFD_CLOEXEC);
  if (saved < 0 || capture < 0) {  // cannot redirect: decode as is
    if (saved >= 0) ::close(saved);
    if (capture >= 0) ::close(capture);
    return cv::imread(name, cv::IMREAD_UNCHANGED);
  }
  ::dup2(capture, STDERR_FILENO);
  cv::Mat image;
  try {
    image = cv::imread(name, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    image = cv::Mat();  // a decoder that throws read nothing
  }
  std::fflush(stderr);
  ::dup2(saved, STDERR_FILENO);
  ::close(saved);
  char text[256] = {};
  const ssize_t n = ::pread(capture, text, sizeof text - 1, 0);
  ::close(capture);
  diagnostics.assign(text, n > 0 ? static_cast<std::size_t>(n) : 0);
  diagnostics = diagnostics.substr(0, diagnostics.find('\n'));
  return image;
}

}  // namespace

FrameSet list_frames(const fs::path& dir, int frames_per_burst, const std::vector<fs::path>& exclude) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw ExperimentError(dir.string(), "", "a directory of frames (*.png, *.tif, *.tiff)");
  FrameSet set;
  std::vector<fs::path> skip;
  for (const auto& x : exclude)
    if (fs::exists(x, ec)) skip.push_back(fs::weakly_canonical(x, ec));
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (!entry.is_regular_file()) continue;
    if (std::find(skip.begin(), skip.end(), fs::weakly_canonical(entry.path(), ec)) != skip.end()) continue;
    std::string ext = entry.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    if (ext == ".png" || ext == ".tif" || ext == ".tiff") set.paths.push_back(entry.path());
  }
  std::sort(set.paths.begin(), set.paths.end());
  const int n = static_cast<int>(set.paths.size());
  if (n == 0) throw ExperimentError(dir.string(), "frames", "at least one *.png, *.tif or *.tiff frame");
  if (n < frames_per_burst)
    throw ExperimentError(dir.string(), "frames",
                          "at least processing.frames_per_average = " + std::to_string(frames_per_burst) +
                              " frames (one burst), found " + std::to_string(n));
  set.frames_per_burst = frames_per_burst;
  set.bursts = n / frames_per_burst;
  set.unused = n - set.bursts * frames_per_burst;
  set.paths.resize(static_cast<std::size_t>(set.bursts * frames_per_burst));
  return set;
}

std::vector<cv::Mat> linearise_frames(const Processing& p, int bit_depth,
                                      const std::vector<cv::Mat>& frames) {
  const double full = p.sensor_full_scale > 0 ? p.sensor_full_scale : bit_depth == 8 ? 255.0 : 65535.0;
  std::vector<cv::Mat> out;
  out.reserve(frames.size());
  for (const cv::Mat& f : frames) {
    cv::Mat g;
    f.convertTo(g, CV_32F, 1.0 / full);
    if (p.camera_gamma != 1) cv::pow(g, 1.0 / p.camera_gamma, g);
    g.convertTo(g, CV_32F, full, -p.dark_level);
    out.push_back(std::move(g));
  }
  return out;
}

std::vector<fs::path> reference_images(const Experiment& e) {
  std::vector<fs::path> out;
  if (e.processing.mask_image) out.push_back(*e.processing.mask_image);
  if (e.processing.flat_field_image) out.push_back(*e.processing.flat_field_image);
  return out;
}

void check_frame(const cv::Mat& image, const std::string& name, double full_scale) {
  if (image.empty()) throw ExperimentError(name, "image", "a readable 8- or 16-bit grey PNG or TIFF");
  if (image.channels() != 1)
    throw ExperimentError(
        name, "channels",
        "a single-channel grey image, found " + std::to_string(image.channels()) + " channels");
  if (image.depth() != CV_8U && image.depth() != CV_16U)
    throw ExperimentError(name, "bit depth", "8- or 16-bit unsigned grey levels");
  double lo = 0, hi = 0;
  cv::minMaxLoc(image, &lo, &hi);
  if (hi - lo < 2) throw ExperimentError(name, "pixels", "an image with contrast (the frame is blank)");
  const double top = full_scale > 0 ? full_scale : image.depth() == CV_8U ? 255.0 : 65535.0;
  const double saturated = cv::countNonZero(image >= top) / static_cast<double>(image.total());
  if (saturated > 0.05)
    throw ExperimentError(name, "pixels",
                          "at most 5 % of pixels at the top level " + std::to_string(static_cast<int>(top)) +
                              " (found " + std::to_string(static_cast<int>(std::lround(100 * saturated))) +
                              " %: the frame is saturated)");
}

namespace {
// Frames [first, last) of the set, checked as read_frames says (frame 0 fills rows, cols and bit_depth).
std::vector<cv::Mat> read_range(FrameSet& set, std::size_t first, std::size_t last, double& io) {
  std::vector<cv::Mat> frames;
  frames.reserve(last - first);
  for (std::size_t i = first; i < last; ++i) {
    const std::string name = set.paths[i].string();
    const auto t0 = std::chrono::steady_clock::now();
    std::string diagnostics;
    cv::Mat raw = read_image(name, diagnostics);
    io += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (raw.empty())
      throw ExperimentError(
          name, "image",
          "a readable 8- or 16-bit grey PNG or TIFF" +
              (diagnostics.empty() ? std::string() : " (the decoder says: " + diagnostics + ")"));
    check_frame(raw, name, set.full_scale);
    const int depth = raw.depth() == CV_8U ? 8 : 16;
    if (i == 0) {
      set.rows = raw.rows;
      set.cols = raw.cols;
      set.bit_depth = depth;
    } else {
      if (raw.rows != set.rows || raw.cols != set.cols)
        throw ExperimentError(name, "size",
                              std::to_string(set.cols) + "x" + std::to_string(set.rows) + " pixels like " +
                                  set.paths[0].filename().string() + ", found " + std::to_string(raw.cols) +
                                  "x" + std::to_string(raw.rows));
      if (depth != set.bit_depth)
        throw ExperimentError(name, "bit depth",
                              std::to_string(set.bit_depth) + "-bit like " +
                                  set.paths[0].filename().string() + ", found " + std::to_string(depth) +
                                  "-bit");
    }
    cv::Mat f;
    raw.convertTo(f, CV_32F);
    frames.push_back(std::move(f));
  }
  return frames;
}
}  // namespace

std::vector<cv::Mat> read_frames(FrameSet& set, double* seconds_io) {
  double io = 0;
  std::vector<cv::Mat> frames = read_range(set, 0, set.paths.size(), io);
  if (seconds_io) *seconds_io = io;
  return frames;
}

FramesInMemory::FramesInMemory(const std::vector<cv::Mat>& frames, int frames_per_burst)
    : per_burst_(frames_per_burst) {
  if (frames_per_burst < 1) throw std::invalid_argument("FramesInMemory: frames_per_burst must be >= 1");
  const std::size_t n = frames.size() / static_cast<std::size_t>(frames_per_burst);
  for (std::size_t b = 0; b < n; ++b)
    bursts_.emplace_back(frames.begin() + static_cast<std::ptrdiff_t>(b * frames_per_burst),
                         frames.begin() + static_cast<std::ptrdiff_t>((b + 1) * frames_per_burst));
}

FramesOnDisk::FramesOnDisk(FrameSet& set) : set_(set) {
  burst(0);
}

const std::vector<cv::Mat>& FramesOnDisk::burst(int b) {
  if (b == current_) return frames_;
  const auto F = static_cast<std::size_t>(set_.frames_per_burst);
  frames_.clear();  // the previous burst's memory first
  frames_ = read_range(set_, static_cast<std::size_t>(b) * F, (static_cast<std::size_t>(b) + 1) * F, io_);
  reads_ += static_cast<long long>(F);
  current_ = b;
  return frames_;
}

cv::Mat mask_image_exclusion(const Experiment& e, int rows, int cols) {
  if (!e.processing.mask_image) return {};
  const std::string name = e.processing.mask_image->string();
  std::string diagnostics;
  cv::Mat m = read_image(name, diagnostics);
  if (m.empty() || m.channels() != 1)
    throw ExperimentError(name, "processing.mask_image", "a readable single-channel image");
  if (m.rows != rows || m.cols != cols)
    throw ExperimentError(name, "processing.mask_image",
                          "the frames' size " + std::to_string(cols) + "x" + std::to_string(rows));
  cv::Mat excluded = m == 0;  // 255 where excluded
  excluded.setTo(1, excluded);
  return excluded;
}

cv::Mat flat_field_gain(const Experiment& e, int rows, int cols, int bit_depth, const cv::Mat& usable) {
  if (!e.processing.flat_field_image) return {};
  const std::string name = e.processing.flat_field_image->string();
  const std::string field = "processing.flat_field_image";
  std::string diagnostics;
  const cv::Mat raw = read_image(name, diagnostics);
  if (raw.empty() || raw.channels() != 1 || (raw.depth() != CV_8U && raw.depth() != CV_16U))
    throw ExperimentError(name, field, "a readable single-channel 8- or 16-bit image");
  if (raw.rows != rows || raw.cols != cols)
    throw ExperimentError(name, field,
                          "the frames' size " + std::to_string(cols) + "x" + std::to_string(rows));
  if ((raw.depth() == CV_8U ? 8 : 16) != bit_depth)
    throw ExperimentError(name, field, "the frames' bit depth " + std::to_string(bit_depth));
  // The camera's linear levels, as the frames get them.
  const cv::Mat F = linearise_frames(e.processing, bit_depth, {raw}).front();
  cv::Mat gain(rows, cols, CV_32F, cv::Scalar(1.0f));
  for (int r = 0; r < rows; ++r) {
    const float* f = F.ptr<float>(r);
    const std::uint8_t* m = usable.ptr<std::uint8_t>(r);
    double sum = 0;
    int n = 0;
    for (int c = 0; c < cols; ++c)
      if (m[c]) {
        if (!(f[c] > 0))
          throw ExperimentError(name, field,
                                "positive levels on the usable pixels (row " + std::to_string(r) +
                                    ", column " + std::to_string(c) + " is " + std::to_string(f[c]) + ")");
        sum += static_cast<double>(f[c]), ++n;
      }
    if (n == 0) continue;
    const double mean = sum / n;
    float* g = gain.ptr<float>(r);
    for (int c = 0; c < cols; ++c)
      if (f[c] > 0) g[c] = static_cast<float>(mean / static_cast<double>(f[c]));
  }
  return gain;
}

cv::Mat usable_mask(const Experiment& e, int rows, int cols) {
  cv::Mat mask(rows, cols, CV_8U, cv::Scalar(0));
  int c0 = 0, c1 = cols;
  if (e.processing.roi_columns) {
    c0 = (*e.processing.roi_columns)[0];
    c1 = std::min((*e.processing.roi_columns)[1], cols);
    if (c0 >= c1)
      throw ExperimentError("experiment.toml", "processing.roi_columns",
                            "columns inside the frame width " + std::to_string(cols));
  }
  const double margin = e.processing.wall_margin_px * e.pixel_m();
  for (int r = 0; r < rows; ++r) {
    const double y = e.y_of_row(r);
    if (y > margin && y < e.channel_height_m - margin) mask.row(r).colRange(c0, c1).setTo(1);
  }
  if (const cv::Mat excluded = mask_image_exclusion(e, rows, cols); !excluded.empty())
    mask.setTo(0, excluded);
  if (cv::countNonZero(mask) == 0)
    throw ExperimentError("experiment.toml", "camera.y_zero_row",
                          "a frame that shows the channel interior (no usable pixel between the walls)");
  return mask;
}

}  // namespace rheobed::reconstruct
