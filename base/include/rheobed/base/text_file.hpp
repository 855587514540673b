// Reading a whole text file (a scene, an experiment, a manifest), the counterpart of
// write_text_atomically (atomic_file.hpp). Every problem is an InputError naming the file and what was
// expected of it, so that each program's one-line error reads the same.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace rheobed::base {

// The file's bytes. InputError(path, "", "expected WHAT (no such file)"), "(not a regular file)" for a
// directory or a device, "(cannot be read)" when opening or reading fails. WHAT names the file's role, e.g.
// "a scene file (TOML)".
std::string read_text_file(const std::filesystem::path& path, std::string_view what);

}  // namespace rheobed::base
