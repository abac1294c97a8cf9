// The bad-input corpus (tests/bad-cases/*.toml): every file is refused with one message that
// names the file and line (or the --set option), the key, and what was expected. The first line
// of each file is "# expect: <part of the message>".
#define BOOST_TEST_MODULE bad_input
#include <boost/test/unit_test.hpp>

#include <filesystem>
#include <map>
#include <algorithm>

#include <fmt/format.h>

#include "spam/app/case_loader.hpp"
#include "spam/app/run_case.hpp"
#include "support.hpp"

using namespace spam;
namespace fs = std::filesystem;

BOOST_AUTO_TEST_CASE(every_bad_case_is_refused_with_file_line_key_and_expectation) {
  const fs::path corpus = fs::path(SPAM_SOURCE_DIR) / "tests/bad-cases";
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(corpus))
    if (e.path().extension() == ".toml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  // The exact set: files numbered 01, 02, ... without a gap or a repeat, so that a file lost or
  // renamed away from the corpus fails here rather than passing unseen.
  BOOST_TEST(files.size() == 94u);
  for (std::size_t k = 0; k < files.size(); ++k)
    BOOST_TEST(files[k].filename().string().substr(0, 3) == fmt::format("{:02}-", k + 1), files[k].filename());
  for (const fs::path& f : files) {
    const std::string text = test::read_file(f);
    BOOST_REQUIRE_MESSAGE(text.rfind("# expect: ", 0) == 0, f << " lacks its # expect: line");
    const std::string expect = text.substr(10, text.find('\n') - 10);
    std::string message;
    try {
      app::check_case(app::load_case(f, {}));
    } catch (const ConfigError& e) {
      message = e.what();
    }
    BOOST_TEST_CONTEXT(f.filename().string() << ": " << message) {
      BOOST_TEST(!message.empty());
      BOOST_TEST(message.find(expect) != std::string::npos);
      // The place: the file, a colon and a line number, then a colon.
      const std::string place = f.string() + ":";
      BOOST_TEST(message.rfind(place, 0) == 0u);
      const std::size_t digits = message.find_first_not_of("0123456789", place.size());
      BOOST_TEST(digits > place.size());
      BOOST_TEST(digits < message.size());
      BOOST_TEST(message[std::min(digits, message.size() - 1)] == ':');
    }
  }
}

// Inputs kept from fuzzing (tests/fuzz/regressions/): each is handled as recorded here, accepted
// or refused with a ConfigError holding the recorded words -- never another exception or a
// crash. A new regression input must have its outcome recorded.
BOOST_AUTO_TEST_CASE(fuzzer_regressions_are_handled) {
  const std::map<std::string, std::string> refused_with = {
      {"empty.toml", "case: missing key, expected a table"},
      {"extreme-numbers.toml", "expected at most 1e15 time steps"},
  };
  const fs::path dir = fs::path(SPAM_SOURCE_DIR) / "tests/fuzz/regressions";
  std::size_t seen = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file() || e.path().extension() != ".toml") continue;
    ++seen;
    const std::string name = e.path().filename().string();
    BOOST_TEST_CONTEXT(name) {
      const auto expected = refused_with.find(name);
      BOOST_REQUIRE_MESSAGE(expected != refused_with.end(), "record the outcome of " << name << " in this test");
      std::string message;
      try {
        app::check_case(CaseDocument::parse(test::read_file(e.path()), e.path().string()));
      } catch (const ConfigError& x) {
        message = x.what();
      } catch (const std::exception& x) {
        BOOST_ERROR("not a ConfigError: " << x.what());
      }
      BOOST_TEST(message.find(expected->second) != std::string::npos, message);
    }
  }
  BOOST_TEST(seen == refused_with.size());
}
