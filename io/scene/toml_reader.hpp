#pragma once
/// \file toml_reader.hpp
/// Reading a scene's TOML: the file and its --set overrides, where each value came from
/// (FILE:LINE), and typed, range-checked getters whose every failure is one SceneError line
/// "FILE:LINE: KEY: what was expected, and what was found".
#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <toml.hpp>
#include <tuple>
#include <utility>

#include "core/types.hpp"

namespace bdem::scene_io {

/// Largest step count a scene may ask for: step * dt stays exact in a double.
constexpr std::int64_t kMaxSteps = std::int64_t{1} << 53;

std::string trim(const std::string& s);
std::string lower(std::string s);
/// A user string shown in a message: quoted, shortened.
std::string show_str(const std::string& s);
/// The literal of an integer value that lies outside the 64-bit integers, [-2^63, 2^63 - 1]
/// (toml11 reads such a literal as the nearest 64-bit integer, or a binary one wrapped), or
/// nullopt for any other value.
std::optional<std::string> integer_out_of_range(const toml::value& x);
/// What a value is, for messages: "an integer (3)", "a string (\"abc\")", "a table".
std::string type_name(const toml::value& x);

/// Where the values of a scene come from: "FILE:LINE", "--set key=value", or the scene file
/// alone. A table that only exists because a --set created it has no place of its own; it is
/// reported where its first located value came from.
struct Source {
  std::string scene;

  /// "FILE:LINE" of `v`, "--set KEY=VALUE", or the scene file.
  [[nodiscard]] std::string at(const toml::value& v) const;
  /// Sort key that puts values in file order (--set values first).
  [[nodiscard]] static std::tuple<int, std::uint_least32_t, std::uint_least32_t> order(const toml::value& v);
};

/// Interval of a number: [lo, hi], an end excluded where it is open.
struct Interval {
  double lo = 0, hi = 0;
  bool lo_open = false, hi_open = false;
};

/// Reads one TOML table with typed, range-checked getters; every failure names the value's
/// file, line and dotted key. A getter returns `def` when the key is absent.
class Tab {
 public:
  Tab(const Source& src, const toml::value& v, std::string path) : src_(&src), v_(&v), path_(std::move(path)) {}

  /// The dotted key of `k` in this table ("run.steps").
  [[nodiscard]] std::string key(const std::string& k) const { return path_.empty() ? k : path_ + "." + k; }
  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] const toml::value& value() const { return *v_; }
  [[nodiscard]] const Source& source() const { return *src_; }
  /// Where the table itself is (its header, or its first value).
  [[nodiscard]] std::string at() const { return src_->at(*v_); }
  [[nodiscard]] std::string at(const toml::value& x) const { return src_->at(x); }

  /// Refuses a value: "AT(at): KEY(k): msg".
  [[noreturn]] void fail(const toml::value& at, const std::string& k, const std::string& msg) const;
  /// Refuses the value of key `k`, which the table holds.
  [[noreturn]] void fail(const std::string& k, const std::string& msg) const { fail(*get(k), k, msg); }
  /// A required key is absent: reported at the table's own line.
  [[noreturn]] void missing(const std::string& k, const std::string& msg) const;

  [[nodiscard]] const toml::value* get(const std::string& k) const;
  [[nodiscard]] bool has(const std::string& k) const { return get(k) != nullptr; }

  double number(const toml::value& x, const std::string& k) const;
  double number(const std::string& k, double def) const;
  double positive(const std::string& k, double def) const;
  double non_negative(const std::string& k, double def) const;
  double in_range(const std::string& k, double def, const Interval& range) const;
  std::int64_t integer(const std::string& k, std::int64_t def, std::int64_t min, std::int64_t max) const;
  bool boolean(const std::string& k, bool def) const;
  std::string string(const std::string& k, const std::string& def) const;
  std::pair<double, double> vec2(const std::string& k, std::pair<double, double> def) const;
  /// A particle id (an integer >= 0).
  Gid gid(const toml::value& x, const std::string& k) const;
  /// [a, b] with two different particle ids; `example` shows one in messages.
  PairKey pair(const toml::value& x, const std::string& k, const char* example) const;
  /// A sub-table (its type was checked by the pre-pass); nullopt if absent.
  [[nodiscard]] std::optional<Tab> table(const std::string& k) const;
  /// An array; nullptr if absent.
  [[nodiscard]] const toml::array* array(const std::string& k) const;

 private:
  const Source* src_;
  const toml::value* v_;
  std::string path_;
};

/// Parses a scene file, or throws SceneError: "FILE: cannot open ...", "FILE:LINE: TOML syntax:
/// what" (toml11's multi-line message made one line).
toml::value parse_file(const std::string& path);

/// Applies "a.b.c=value" to the root table (value in TOML syntax; a bare word is taken as a
/// string), creating missing tables; returns the dotted key.
std::string apply_override(toml::value& root, const std::string& assignment);

}  // namespace bdem::scene_io
