#include "rheobed/base/text_file.hpp"

#include <fstream>
#include <sstream>

#include "rheobed/base/error.hpp"

namespace rheobed::base {

std::string read_text_file(const std::filesystem::path& path, std::string_view what) {
  auto fail = [&](const char* why) {
    return InputError(path.string(), "", "expected " + std::string(what) + " (" + why + ")");
  };
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw fail("no such file");
  if (!std::filesystem::is_regular_file(path, ec)) throw fail("not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw fail("cannot be read");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw fail("cannot be read");
  return text.str();
}

}  // namespace rheobed::base
