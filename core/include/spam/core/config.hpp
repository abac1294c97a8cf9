#pragma once
// Typed, validated reading of case files (TOML, parsed with toml++).
//
// A ConfigTable wraps one TOML table. Every read names the key and what is expected; every key
// read is marked as used, and finish() rejects the keys nobody asked for, so that a typo such as
// `integrater` is an error, never silently ignored. Errors carry the source file and line:
//     cases/harmonic-chain/case.toml:12: integrator.dt: expected a number > 0, got -0.1
// Values given on the command line with `--set key=value` are reported as coming from there.
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

namespace spam {

/// A case-file error whose message already names the place, the key and what was expected.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An interval for numeric keys; either end may be open or absent.
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false;
  bool max_open = false;

  static Range positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
  static Range non_negative() { return {0.0, std::numeric_limits<double>::infinity(), false, false}; }
  static Range at_least(double m) { return {m, std::numeric_limits<double>::infinity(), false, false}; }
  static Range between(double lo, double hi) { return {lo, hi, false, false}; }
  bool contains(double x) const;
  std::string describe() const;  ///< e.g. "> 0", "in [1, 3]"
};

class ConfigTable {
 public:
  /// `path` is the dotted name of this table ("" for the root); `file` the name used in messages.
  ConfigTable(const toml::table& table, std::string path, std::string file);

  const std::string& path() const { return path_; }
  /// The case file's name as given (the place files it names are found relative to).
  const std::string& file() const { return file_; }
  bool has(std::string_view key) const;

  double number(std::string_view key, Range r = {}) const;
  double number_or(std::string_view key, double fallback, Range r = {}) const;
  std::int64_t integer(std::string_view key, Range r = {}) const;
  std::int64_t integer_or(std::string_view key, std::int64_t fallback, Range r = {}) const;
  bool boolean_or(std::string_view key, bool fallback) const;
  std::string string(std::string_view key) const;
  std::string string_or(std::string_view key, std::string fallback) const;
  /// A string that must be one of `choices`.
  std::string choice(std::string_view key, const std::vector<std::string>& choices) const;
  std::string choice_or(std::string_view key, std::string fallback, const std::vector<std::string>& choices) const;
  std::vector<double> numbers(std::string_view key, std::size_t size, Range r = {}) const;
  /// A non-empty array of numbers of any length.
  std::vector<double> numbers(std::string_view key, Range r = {}) const;
  std::vector<bool> booleans(std::string_view key, std::size_t size) const;
  /// A string or an array of strings.
  std::vector<std::string> strings(std::string_view key) const;
  /// An array of at least `min_rows` arrays of `width` numbers each (a polygon's vertices).
  std::vector<std::vector<double>> number_rows(std::string_view key, std::size_t width, std::size_t min_rows, Range r = {}) const;

  ConfigTable table(std::string_view key) const;
  std::optional<ConfigTable> optional_table(std::string_view key) const;
  /// An array of tables ([[key]]); `min_count` elements at least.
  std::vector<ConfigTable> tables(std::string_view key, std::size_t min_count = 1) const;
  /// One table ([key]) or an array of tables ([[key]]): a list of one or more either way.
  std::vector<ConfigTable> table_or_tables(std::string_view key) const;

  /// Throws for any key of this table that was never read (with a "did you mean" hint).
  void finish() const;

  /// Throws a ConfigError located at `key` (or at the table if the key is absent).
  [[noreturn]] void fail(std::string_view key, std::string_view message) const;

  /// "file:line: table" for messages about the table as a whole.
  std::string where_table() const;
  /// "file:line: table.key" of `key` (the table's line if absent), for a check made later.
  std::string where_key(std::string_view key) const;

  /// Dotted name of a key of this table, e.g. "integrator.dt".
  std::string key_path(std::string_view key) const;

 private:
  const toml::node& require(std::string_view key, std::string_view expected) const;
  const toml::node* find(std::string_view key) const;
  std::vector<double> read_numbers(std::string_view key, std::size_t size, Range r) const;  // size 0: any
  std::string where(const toml::source_region& s) const;

  const toml::table* table_;
  std::string path_;
  std::string file_;
  std::shared_ptr<std::set<std::string, std::less<>>> used_;   // keys read
  std::shared_ptr<std::set<std::string, std::less<>>> known_;  // keys asked for, read or not
};

/// A parsed case file plus the command-line overrides applied to it.
class CaseDocument {
 public:
  /// Parses `file`; throws ConfigError with the line and column of a TOML syntax error.
  static CaseDocument load(const std::string& file);
  /// Parses case-file text; `name` stands for the file in messages.
  static CaseDocument parse(const std::string& text, const std::string& name);
  /// Applies `dotted.key=value`. The value is read as TOML (numbers, booleans, quoted strings,
  /// arrays); anything that does not parse as TOML is taken as a bare string (`type=verlet`).
  /// Array elements are addressed by index: `stages.0.duration=10`.
  void set(std::string_view assignment);

  ConfigTable root() const { return ConfigTable(doc_, "", file_); }
  const std::string& file() const { return file_; }
  /// The case file's text as parsed, and the overrides applied since, in order: together they
  /// rebuild this document (a checkpoint keeps them).
  const std::string& text() const { return text_; }
  const std::vector<std::string>& overrides() const { return overrides_; }

 private:
  std::string file_, text_;
  std::vector<std::string> overrides_;
  toml::table doc_;
};

/// Levenshtein distance, for "did you mean" hints.
std::size_t edit_distance(std::string_view a, std::string_view b);

}  // namespace spam
