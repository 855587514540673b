// A scratch directory of the dns tests: DIR/rheobed_<prefix>_<name>_<pid> in the temporary directory, made
// empty at construction and removed at the end (per process: ctest runs a file's tests in parallel
// processes).
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

struct ScratchDir {
  std::filesystem::path path;
  ScratchDir(const std::string& prefix, const std::string& name)
      : path(std::filesystem::temp_directory_path() /
             ("rheobed_" + prefix + "_" + name + "_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  ~ScratchDir() { std::filesystem::remove_all(path); }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
};
