// A manifest of image runs (manifest.hpp).
#include "rheobed/reconstruct/manifest.hpp"

#include <cctype>
#include <set>

#include "rheobed/base/config.hpp"
#include "rheobed/base/error.hpp"
#include "rheobed/base/text_file.hpp"

namespace rheobed::reconstruct {

std::vector<ManifestRun> read_manifest(const std::filesystem::path& manifest) {
  namespace fs = std::filesystem;
  using base::InputError;
  const std::string source = manifest.string();
  const toml::table doc = base::config::parse_toml(
      base::read_text_file(manifest, "a manifest (TOML with [[run]] tables)"), source);
  for (const auto& [key, value] : doc)
    if (key.str() != "run")
      throw InputError(source, std::string(key.str()),
                       "unknown key" + base::config::suggestion(std::string(key.str()), {"run"}));
  const toml::array* runs = doc["run"].as_array();
  if (!runs || runs->empty()) throw InputError(source, "run", "at least one [[run]] table");
  const fs::path base_dir = manifest.has_parent_path() ? manifest.parent_path() : fs::path(".");
  const std::set<std::string> keys{"name", "frames", "meta"};
  std::set<std::string> names;
  std::vector<ManifestRun> out;
  for (std::size_t i = 0; i < runs->size(); ++i) {
    const std::string at = "run[" + std::to_string(i + 1) + "]";
    const toml::table* t = (*runs)[i].as_table();
    if (!t) throw InputError(source, at, "a table ([[run]])");
    for (const auto& [key, value] : *t)
      if (!keys.count(std::string(key.str())))
        throw InputError(source, at + "." + std::string(key.str()),
                         "unknown key" + base::config::suggestion(std::string(key.str()), keys));
    auto string_of = [&](const char* key, bool required) -> std::string {
      const auto node = (*t)[key];
      if (!node) {
        if (required) throw InputError(source, at + "." + key, "a string");
        return {};
      }
      const auto* s = node.as_string();
      if (!s || s->get().empty()) throw InputError(source, at + "." + key, "a non-empty string");
      return s->get();
    };
    ManifestRun r;
    r.name = string_of("name", true);
    for (const char c : r.name)
      if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.'))
        throw InputError(source, at + ".name",
                         "letters, digits, '_', '-' or '.' (an output file stem), got '" + r.name + "'");
    if (!names.insert(r.name).second)
      throw InputError(source, at + ".name", "a name not used by another run, got '" + r.name + "' twice");
    r.frames = base_dir / string_of("frames", true);
    std::error_code ec;
    if (!fs::is_directory(r.frames, ec))
      throw InputError(source, at + ".frames", "an existing directory of frames, got " + r.frames.string());
    const std::string meta = string_of("meta", false);
    r.meta = meta.empty() ? r.frames / "experiment.toml" : base_dir / meta;
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace rheobed::reconstruct
