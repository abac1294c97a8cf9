#pragma once
// Small helpers shared by the test suites: reading files and fresh scratch directories.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <unistd.h>

#include "spam/app/case_loader.hpp"
#include "spam/app/run_case.hpp"

namespace spam::test {

inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// An empty directory under the system's temporary directory, unique to this process and name.
inline std::filesystem::path fresh_dir(const std::string& name) {
  const std::filesystem::path d = std::filesystem::temp_directory_path() / (name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

/// Runs the case file `case_file` (relative to the source tree) with the overrides, quietly, into
/// a fresh directory named after `name`; returns the output directory and the exit reason.
inline std::pair<std::filesystem::path, std::string> run_case(const std::string& name, const std::string& case_file,
                                                              const std::vector<std::string>& overrides) {
  app::RunOptions o;
  o.out = fresh_dir(name) / "run";
  o.quiet = true;
  const auto doc = app::load_case(std::filesystem::path(SPAM_SOURCE_DIR) / case_file, overrides);
  return {o.out, app::run_case(doc, o)};
}

}  // namespace spam::test
