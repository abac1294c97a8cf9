#include "spam/app/case_loader.hpp"

#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>

// build_simulation<D> is in build_simulation.hpp, instantiated one dimension a file.

namespace spam::app {

namespace fs = std::filesystem;

fs::path case_file(const std::string& dir_or_toml) {
  fs::path p(dir_or_toml);
  if (fs::is_directory(p)) p /= "case.toml";
  if (!fs::is_regular_file(p)) {
    throw ConfigError(fmt::format("{}: no such case (expected a case directory holding case.toml, or a .toml file)", p.string()));
  }
  return p;
}

CaseDocument load_case(const fs::path& file, const std::vector<std::string>& overrides) {
  CaseDocument doc = CaseDocument::load(file.string());
  for (const auto& s : overrides) doc.set(s);
  return doc;
}

CaseInfo read_case_info(const ConfigTable& root) {
  const ConfigTable c = root.table("case");
  CaseInfo info;
  info.name = c.string("name");
  if (info.name.empty() || info.name.find_first_of("/\\") != std::string::npos || info.name[0] == '.') {
    c.fail("name", "expected a name usable as a directory name (no slashes, not starting with a dot)");
  }
  info.dimension = int(c.integer("dimension", Range::between(1, 3)));
  info.description = c.string_or("description", "");
  c.finish();
  return info;
}

}  // namespace spam::app
