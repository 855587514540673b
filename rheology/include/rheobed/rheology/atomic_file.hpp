// Atomic file writing: the content goes to a temporary file beside the target, which is renamed onto the
// target only when complete. A reader therefore sees either the previous file or the complete new one,
// never a half-written one; on failure the temporary is removed and the exception propagates.
#pragma once

#include <filesystem>
#include <functional>

namespace rheobed::rheology {

// Calls write(tmp) with a fresh temporary path in the target's directory, then renames it to `target`.
void write_atomically(const std::filesystem::path& target,
                      const std::function<void(const std::filesystem::path& tmp)>& write);

}  // namespace rheobed::rheology
