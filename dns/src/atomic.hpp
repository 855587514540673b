// Atomic output for the DNS engine (private to dns, which depends on no other rheobed module): the file
// is written to a temporary sibling and renamed onto the target when complete; on failure the temporary
// is removed and the exception propagates.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>
#include <system_error>

namespace rheobed::dns {

template <typename F>
void atomic_write(const std::filesystem::path& target, F&& write) {
  static int counter = 0;
  const auto tmp = target.parent_path() / ("." + target.filename().string() + ".tmp-" +
                                           std::to_string(::getpid()) + "-" + std::to_string(counter++));
  try {
    write(tmp);
    std::filesystem::rename(tmp, target);
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw;
  }
}

}  // namespace rheobed::dns
