// A manifest of image runs for reconstruct-images --manifest (issue 15 §5: many runs, one summary table).
//
//   # runs.toml; relative paths are relative to the manifest's directory
//   [[run]]
//   name = "run1"                          # output stem: letters, digits, '_', '-', '.'; unique
//   frames = "frames/run1"                 # the directory of frames
//   meta = "frames/run1/experiment.toml"   # optional: FRAMES/experiment.toml
//
// Strict: unknown keys (with a did-you-mean), a missing or non-string name/frames, a duplicate name, no
// run at all, or a frames directory that does not exist are InputErrors naming the manifest and the
// field ("run[2].frames"), before any run is analysed.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace rheobed::reconstruct {

struct ManifestRun {
  std::string name;
  std::filesystem::path frames, meta;  // resolved against the manifest's directory
};

std::vector<ManifestRun> read_manifest(const std::filesystem::path& manifest);

}  // namespace rheobed::reconstruct
