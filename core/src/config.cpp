#include "spam/core/config.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

namespace spam {

bool Range::contains(double x) const {
  const bool above = min_open ? x > min : x >= min;
  const bool below = max_open ? x < max : x <= max;
  return above && below;
}

std::string Range::describe() const {
  const bool has_min = std::isfinite(min), has_max = std::isfinite(max);
  if (has_min && has_max) return fmt::format("in {}{}, {}{}", min_open ? "(" : "[", min, max, max_open ? ")" : "]");
  if (has_min) return fmt::format("{} {}", min_open ? ">" : ">=", min);
  if (has_max) return fmt::format("{} {}", max_open ? "<" : "<=", max);
  return "";
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0u : 1u)});
      diag = up;
    }
  }
  return row[b.size()];
}

namespace {

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a floating-point number";
    case toml::node_type::boolean: return "a boolean";
    default: return "a date or time";
  }
}

std::string show(const toml::node& n) {
  std::ostringstream s;
  if (n.is_string()) {
    s << '"' << n.as_string()->get() << '"';
  } else if (n.is_table() || n.is_array()) {
    return type_name(n);
  } else {
    n.visit([&](const auto& v) { s << v; });
  }
  return s.str();
}

}  // namespace

ConfigTable::ConfigTable(const toml::table& table, std::string path, std::string file)
    : table_(&table), path_(std::move(path)), file_(std::move(file)),
      used_(std::make_shared<std::set<std::string, std::less<>>>()),
      known_(std::make_shared<std::set<std::string, std::less<>>>()) {}

std::string ConfigTable::key_path(std::string_view key) const {
  return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
}

std::string ConfigTable::where(const toml::source_region& s) const {
  // Values from `--set` were parsed with a source path naming the option itself.
  if (s.path && s.path->rfind("--set", 0) == 0) return *s.path;
  const std::string file = s.path ? *s.path : file_;
  return s.begin.line ? fmt::format("{}:{}", file, s.begin.line) : file;
}

void ConfigTable::fail(std::string_view key, std::string_view message) const {
  const toml::node* n = find(key);
  const toml::source_region& s = n ? n->source() : table_->source();
  throw ConfigError(fmt::format("{}: {}: {}", where(s), key_path(key), message));
}

std::string ConfigTable::where_key(std::string_view key) const {
  const toml::node* n = find(key);
  return fmt::format("{}: {}", where(n ? n->source() : table_->source()), key_path(key));
}

std::string ConfigTable::where_table() const {
  return fmt::format("{}: {}", where(table_->source()), path_.empty() ? "(top level)" : path_);
}

const toml::node* ConfigTable::find(std::string_view key) const { return table_->get(key); }

bool ConfigTable::has(std::string_view key) const {
  known_->emplace(key);
  return find(key) != nullptr;
}

const toml::node& ConfigTable::require(std::string_view key, std::string_view expected) const {
  known_->emplace(key);
  const toml::node* n = find(key);
  if (!n) {
    // A missing key next to an unread one of similar spelling is almost always a typo.
    for (const auto& [k, v] : *table_) {
      if (!used_->contains(k.str()) && edit_distance(k.str(), key) <= 2) {
        throw ConfigError(fmt::format("{}: {}: unknown key (did you mean `{}`?)", where(v.source()),
                                      key_path(k.str()), key));
      }
    }
    throw ConfigError(fmt::format("{}: {}: missing key, expected {}", where(table_->source()), key_path(key), expected));
  }
  used_->emplace(key);
  return *n;
}

double ConfigTable::number(std::string_view key, Range r) const {
  const std::string expected = r.describe().empty() ? "a number" : "a number " + r.describe();
  const toml::node& n = require(key, expected);
  double x;
  if (const auto* i = n.as_integer()) {
    x = double(i->get());
  } else if (const auto* f = n.as_floating_point()) {
    x = f->get();
  } else {
    fail(key, fmt::format("expected {}, got {}", expected, type_name(n)));
  }
  if (!std::isfinite(x)) fail(key, fmt::format("expected a finite number, got {}", show(n)));
  if (!r.contains(x)) fail(key, fmt::format("expected {}, got {}", expected, show(n)));
  return x;
}

double ConfigTable::number_or(std::string_view key, double fallback, Range r) const {
  return has(key) ? number(key, r) : fallback;
}

std::int64_t ConfigTable::integer(std::string_view key, Range r) const {
  const std::string expected = r.describe().empty() ? "an integer" : "an integer " + r.describe();
  const toml::node& n = require(key, expected);
  const auto* i = n.as_integer();
  if (!i) fail(key, fmt::format("expected {}, got {}", expected, type_name(n)));
  if (!r.contains(double(i->get()))) fail(key, fmt::format("expected {}, got {}", expected, i->get()));
  return i->get();
}

std::int64_t ConfigTable::integer_or(std::string_view key, std::int64_t fallback, Range r) const {
  return has(key) ? integer(key, r) : fallback;
}

bool ConfigTable::boolean_or(std::string_view key, bool fallback) const {
  if (!has(key)) return fallback;
  const toml::node& n = require(key, "true or false");
  const auto* b = n.as_boolean();
  if (!b) fail(key, fmt::format("expected true or false, got {}", type_name(n)));
  return b->get();
}

std::string ConfigTable::string(std::string_view key) const {
  const toml::node& n = require(key, "a string");
  const auto* s = n.as_string();
  if (!s) fail(key, fmt::format("expected a string, got {}", type_name(n)));
  return s->get();
}

std::string ConfigTable::string_or(std::string_view key, std::string fallback) const {
  return has(key) ? string(key) : fallback;
}

std::string ConfigTable::choice(std::string_view key, const std::vector<std::string>& choices) const {
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
  const toml::node& n = require(key, fmt::format("one of {}", list));
  const auto* str = n.as_string();
  if (!str) fail(key, fmt::format("expected one of {}, got {}", list, type_name(n)));
  const std::string s = str->get();
  for (const auto& c : choices) {
    if (c == s) return s;
  }
  fail(key, fmt::format("expected one of {}, got \"{}\"", list, s));
}

std::string ConfigTable::choice_or(std::string_view key, std::string fallback, const std::vector<std::string>& choices) const {
  return has(key) ? choice(key, choices) : fallback;
}

std::vector<double> ConfigTable::numbers(std::string_view key, std::size_t size, Range r) const {
  return read_numbers(key, size, r);
}

std::vector<double> ConfigTable::numbers(std::string_view key, Range r) const { return read_numbers(key, 0, r); }

std::vector<double> ConfigTable::read_numbers(std::string_view key, std::size_t size, Range r) const {
  const std::string count = size ? std::to_string(size) : "one or more";
  const std::string range = r.describe();
  const std::string expected = fmt::format("an array of {} numbers{}{}", count, range.empty() ? "" : " ", range);
  const toml::node& n = require(key, expected);
  const auto* a = n.as_array();
  if (!a || (size ? a->size() != size : a->empty()))
    fail(key, fmt::format("expected {}, got {}", expected, a ? fmt::format("{} elements", a->size()) : type_name(n)));
  std::vector<double> out;
  for (const auto& e : *a) {
    const auto v = e.value<double>();
    if (!v || !(e.is_integer() || e.is_floating_point())) fail(key, fmt::format("expected {}, got an element that is {}", expected, type_name(e)));
    if (!std::isfinite(*v) || !r.contains(*v)) fail(key, fmt::format("expected {}, got element {}", expected, show(e)));
    out.push_back(*v);
  }
  return out;
}

std::vector<std::vector<double>> ConfigTable::number_rows(std::string_view key, std::size_t width, std::size_t min_rows, Range r) const {
  const std::string range = r.describe();
  const std::string expected =
      fmt::format("an array of at least {} arrays of {} numbers{}{}", min_rows, width, range.empty() ? "" : " ", range);
  const toml::node& n = require(key, expected);
  const auto* a = n.as_array();
  if (!a || a->size() < min_rows) fail(key, fmt::format("expected {}, got {}", expected, a ? fmt::format("{} elements", a->size()) : type_name(n)));
  std::vector<std::vector<double>> out;
  for (std::size_t k = 0; k < a->size(); ++k) {
    const auto* row = (*a)[k].as_array();
    if (!row || row->size() != width)
      fail(key, fmt::format("expected {}, got element {} that is {}", expected, k, row ? fmt::format("{} numbers", row->size()) : type_name((*a)[k])));
    std::vector<double>& v = out.emplace_back();
    for (const auto& e : *row) {
      const auto x = e.value<double>();
      if (!x || !(e.is_integer() || e.is_floating_point()) || !std::isfinite(*x) || !r.contains(*x))
        fail(key, fmt::format("expected {}, got {} in element {}", expected, show(e), k));
      v.push_back(*x);
    }
  }
  return out;
}

std::vector<bool> ConfigTable::booleans(std::string_view key, std::size_t size) const {
  const std::string expected = fmt::format("an array of {} booleans", size);
  const toml::node& n = require(key, expected);
  const auto* a = n.as_array();
  if (!a || a->size() != size) fail(key, fmt::format("expected {}, got {}", expected, a ? fmt::format("{} elements", a->size()) : type_name(n)));
  std::vector<bool> out;
  for (const auto& e : *a) {
    const auto* b = e.as_boolean();
    if (!b) fail(key, fmt::format("expected {}, got an element that is {}", expected, type_name(e)));
    out.push_back(b->get());
  }
  return out;
}

std::vector<std::string> ConfigTable::strings(std::string_view key) const {
  const toml::node& n = require(key, "a string or an array of strings");
  if (const auto* s = n.as_string()) return {s->get()};
  const auto* a = n.as_array();
  if (!a || a->empty()) fail(key, fmt::format("expected a string or a non-empty array of strings, got {}", a ? "an empty array" : type_name(n)));
  std::vector<std::string> out;
  for (const auto& e : *a) {
    const auto* s = e.as_string();
    if (!s) fail(key, fmt::format("expected an array of strings, got an element that is {}", type_name(e)));
    out.push_back(s->get());
  }
  return out;
}

ConfigTable ConfigTable::table(std::string_view key) const {
  const toml::node& n = require(key, "a table");
  const auto* t = n.as_table();
  if (!t) fail(key, fmt::format("expected a table, got {}", type_name(n)));
  return ConfigTable(*t, key_path(key), file_);
}

std::optional<ConfigTable> ConfigTable::optional_table(std::string_view key) const {
  if (!has(key)) return std::nullopt;
  return table(key);
}

std::vector<ConfigTable> ConfigTable::tables(std::string_view key, std::size_t min_count) const {
  const std::string expected = fmt::format("an array of at least {} tables ([[{}]])", min_count, key_path(key));
  const toml::node& n = require(key, expected);
  const auto* a = n.as_array();
  if (!a || a->size() < min_count) fail(key, fmt::format("expected {}, got {}", expected, a ? fmt::format("{} elements", a->size()) : type_name(n)));
  std::vector<ConfigTable> out;
  for (std::size_t k = 0; k < a->size(); ++k) {
    const auto* t = (*a)[k].as_table();
    if (!t) fail(key, fmt::format("expected {}, got an element that is {}", expected, type_name((*a)[k])));
    out.emplace_back(*t, fmt::format("{}[{}]", key_path(key), k), file_);
  }
  return out;
}

std::vector<ConfigTable> ConfigTable::table_or_tables(std::string_view key) const {
  const toml::node& n = require(key, fmt::format("a table ([{0}]) or an array of tables ([[{0}]])", key_path(key)));
  if (n.is_table()) return {table(key)};
  return tables(key);
}

void ConfigTable::finish() const {
  for (const auto& [k, v] : *table_) {
    if (used_->contains(k.str())) continue;
    std::string hint;
    std::size_t best = 3;
    for (const auto& candidate : *known_) {
      const std::size_t d = edit_distance(candidate, k.str());
      if (d < best && !find(candidate)) {
        best = d;
        hint = fmt::format(" (did you mean `{}`?)", candidate);
      }
    }
    std::string allowed;
    for (const auto& candidate : *known_) allowed += (allowed.empty() ? "" : ", ") + candidate;
    throw ConfigError(fmt::format("{}: {}: unknown key{}; this table takes {}", where(v.source()), key_path(k.str()),
                                  hint, allowed.empty() ? "no keys" : allowed));
  }
}

CaseDocument CaseDocument::load(const std::string& file) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) throw ConfigError(fmt::format("{}: not a case file (no such file, or not a regular file)", file));
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ConfigError(fmt::format("{}: cannot open the case file", file));
  std::ostringstream text;
  text << in.rdbuf();
  return parse(text.str(), file);
}

CaseDocument CaseDocument::parse(const std::string& text, const std::string& name) {
  CaseDocument d;
  d.file_ = name;
  d.text_ = text;
  try {
    d.doc_ = toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    throw ConfigError(fmt::format("{}:{}:{}: TOML syntax error: {}", name, e.source().begin.line, e.source().begin.column,
                                  e.description()));
  }
  return d;
}

void CaseDocument::set(std::string_view assignment) {
  const std::string origin = fmt::format("--set {}", assignment);
  const auto eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0) throw ConfigError(origin + ": expected dotted.key=value");
  const std::string key(assignment.substr(0, eq));
  const std::string text(assignment.substr(eq + 1));

  toml::table parsed;
  try {
    parsed = toml::parse("value = " + text, origin);
  } catch (const toml::parse_error&) {
    parsed = toml::table{};  // a bare word: take it as a string
    parsed.insert("value", text);
  }
  toml::node& value = *parsed.get("value");

  // Walk the dotted path, creating tables as needed; numeric parts index arrays.
  std::vector<std::string> parts;
  for (std::size_t start = 0;;) {
    const std::size_t dot = key.find('.', start);
    parts.push_back(key.substr(start, dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  toml::node* here = &doc_;
  for (std::size_t k = 0; k + 1 < parts.size(); ++k) {
    const std::string& part = parts[k];
    if (auto* t = here->as_table()) {
      if (!t->contains(part)) t->insert(part, toml::table{});
      here = t->get(part);
    } else if (auto* a = here->as_array()) {
      std::size_t index = 0;
      try {
        index = std::stoul(part);
      } catch (const std::exception&) {
        throw ConfigError(fmt::format("{}: `{}` indexes an array, expected a number", origin, part));
      }
      if (index >= a->size()) throw ConfigError(fmt::format("{}: index {} is past the end of an array of {}", origin, index, a->size()));
      here = a->get(index);
    } else {
      throw ConfigError(fmt::format("{}: `{}` is not a table", origin, part));
    }
  }
  auto* t = here->as_table();
  if (!t) throw ConfigError(fmt::format("{}: the key's parent is not a table", origin));
  // Keep the value's source (the --set option) for messages.
  t->insert_or_assign(parts.back(), std::move(value));
  overrides_.emplace_back(assignment);
}

}  // namespace spam
