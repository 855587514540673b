#include "rheobed/rheology/atomic_file.hpp"

#include <unistd.h>

#include <atomic>
#include <stdexcept>
#include <string>
#include <system_error>

namespace rheobed::rheology {

void write_atomically(const std::filesystem::path& target,
                      const std::function<void(const std::filesystem::path& tmp)>& write) {
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path dir = target.has_parent_path() ? target.parent_path() : ".";
  if (!std::filesystem::is_directory(dir))
    throw std::runtime_error(target.string() + ": directory " + dir.string() + " does not exist");
  std::filesystem::path tmp = dir / ("." + target.filename().string() + ".tmp-" + std::to_string(::getpid()) +
                                     "-" + std::to_string(counter++));
  try {
    write(tmp);
    std::filesystem::rename(tmp, target);  // atomic on POSIX within one file system
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw;
  }
}

}  // namespace rheobed::rheology
