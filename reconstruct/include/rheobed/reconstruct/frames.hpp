// Frame sequences: listing, reading and checking the camera frames of one run (DESIGN.md §3).
//
// Frames are DIR/*.png, *.tif or *.tiff, 8- or 16-bit single-channel grey, sorted by file name, all of one
// size and bit depth. They come in bursts of frames_per_average; a trailing incomplete burst is left out
// (and counted). Every problem is an ExperimentError naming the file, the field and what was expected.
#pragma once

#include <opencv2/core.hpp>

#include <filesystem>
#include <vector>

#include "rheobed/reconstruct/experiment.hpp"

namespace rheobed::reconstruct {

struct FrameSet {
  std::vector<std::filesystem::path> paths;  // the frames used (complete bursts), sorted by name
  int frames_per_burst = 0;
  int bursts = 0;
  int unused = 0;  // frames of a trailing incomplete burst
  int rows = 0, cols = 0;
  int bit_depth = 0;  // 8 or 16
  // The sensor's full scale [grey levels] (processing.sensor_full_scale; 0: 2^bit_depth - 1): a 12-bit
  // sensor in 16-bit files saturates at 4095.
  double full_scale = 0;
  double top_level() const { return full_scale > 0 ? full_scale : bit_depth == 8 ? 255.0 : 65535.0; }
};

// Lists and orders the frames of `dir`; checks there is at least one burst. The images are not read.
// Files in `exclude` (the experiment's mask and flat-field images, when they lie in `dir`) are not frames.
FrameSet list_frames(const std::filesystem::path& dir, int frames_per_burst,
                     const std::vector<std::filesystem::path>& exclude = {});
// The reference images of an experiment that are not frames: processing.mask_image, flat_field_image.
std::vector<std::filesystem::path> reference_images(const Experiment& experiment);

// Reads every frame of the set as CV_32F, checking each: readable, single-channel, 8/16-bit, the size and
// bit depth of the first, neither blank (no contrast: max - min < 2 levels) nor saturated (more than 5 % of
// the pixels at set.full_scale, or the largest level of the bit depth when it is 0). Fills rows, cols and
// bit_depth. `seconds_io` (if not null) receives the time spent decoding.
std::vector<cv::Mat> read_frames(FrameSet& set, double* seconds_io = nullptr);

// A run's frames burst by burst, so that the analysis can stream them: it asks for one burst at a time
// (several times over: a pass of the PIV ensemble visits every burst), and a burst's frames stay valid
// until the next call. Two kinds: frames already in memory, and frames read from their files on demand.
class BurstSource {
 public:
  virtual ~BurstSource() = default;
  virtual int bursts() const = 0;
  virtual int frames_per_burst() const = 0;
  // Burst b's frames (CV_32F), valid until the next call.
  virtual const std::vector<cv::Mat>& burst(int b) = 0;
};

// Frames in memory (burst-major, complete bursts of frames_per_burst; shallow copies of the headers).
class FramesInMemory : public BurstSource {
 public:
  FramesInMemory(const std::vector<cv::Mat>& frames, int frames_per_burst);
  int bursts() const override { return static_cast<int>(bursts_.size()); }
  int frames_per_burst() const override { return per_burst_; }
  const std::vector<cv::Mat>& burst(int b) override { return bursts_[static_cast<std::size_t>(b)]; }

 private:
  std::vector<std::vector<cv::Mat>> bursts_;
  int per_burst_ = 0;
};

// Frames read from a FrameSet's files a burst at a time, with read_frames's checks (the first burst is
// read at construction and fills rows, cols and bit_depth of the set). Holds one burst; `seconds_io`
// counts the decoding over every read.
class FramesOnDisk : public BurstSource {
 public:
  explicit FramesOnDisk(FrameSet& set);
  int bursts() const override { return set_.bursts; }
  int frames_per_burst() const override { return set_.frames_per_burst; }
  const std::vector<cv::Mat>& burst(int b) override;
  double seconds_io() const { return io_; }
  long long reads() const { return reads_; }  // frames decoded so far

 private:
  FrameSet& set_;
  int current_ = -1;
  std::vector<cv::Mat> frames_;
  double io_ = 0;
  long long reads_ = 0;
};

// Checks one decoded frame (CV_8U or CV_16U, one channel) as read_frames does; `name` is used in errors.
// Saturated: more than 5 % of the pixels at or above full_scale (0: the bit depth's largest level).
void check_frame(const cv::Mat& image, const std::string& name, double full_scale = 0);

// The usable-pixel mask (CV_8U, 1 = usable): inside the optional roi_columns, inside the channel
// (0 < y < L_y) minus wall_margin_px rows at each wall, and non-zero in the optional mask image (which must
// have the frames' size).
cv::Mat usable_mask(const Experiment& experiment, int rows, int cols);
// The pixels processing.mask_image excludes (CV_8U, 1 where the mask is 0), or an empty matrix without a
// mask image; ExperimentError naming the mask for an unreadable one or another size. PIV windows that touch
// an excluded pixel are left out (the walls and roi_columns are handled by the bins and columns).
cv::Mat mask_image_exclusion(const Experiment& experiment, int rows, int cols);
// The camera's linear levels of frames of the given bit depth (8 or 16): full (I/full)^(1/camera_gamma) -
// dark_level, full = processing.sensor_full_scale or else 2^bit_depth - 1, as CV_32F (analyse_frames applies
// it when either key is set).
std::vector<cv::Mat> linearise_frames(const Processing& processing, int bit_depth,
                                      const std::vector<cv::Mat>& frames);

// The gain that flattens a frame (CV_32F, multiply by it), from processing.flat_field_image, or an empty
// matrix without one: the flat's linear levels (camera_gamma, dark_level of `bit_depth` frames, as
// linearise_frames) F, and gain = mean_usable(F's row) / F (1 in rows without usable pixels). ExperimentError
// naming the flat for an unreadable image, another size or depth, or a usable pixel whose level is not
// positive.
cv::Mat flat_field_gain(const Experiment& experiment, int rows, int cols, int bit_depth,
                        const cv::Mat& usable);

}  // namespace rheobed::reconstruct
