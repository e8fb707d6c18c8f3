#include "io/scene/toml_reader.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <vector>

#include "io/scene.hpp"

namespace bdem::scene_io {

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

/// A user string shown in a message: quoted, shortened.
std::string show_str(const std::string& s) { return "\"" + (s.size() > 40 ? s.substr(0, 37) + "..." : s) + "\""; }

/// The literal of an integer value that lies outside the 64-bit integers, [-2^63, 2^63 - 1]
/// (toml11 reads such a literal as the nearest 64-bit integer, or a binary one wrapped), or
/// nullopt for any other value.
std::optional<std::string> integer_out_of_range(const toml::value& x) {
  if (!x.is_integer()) return std::nullopt;
  const auto loc = x.location();
  const std::string& line = loc.line_str();
  const std::size_t at = loc.column() > 0 ? loc.column() - 1 : 0;
  if (at + loc.region() > line.size()) return std::nullopt;
  const std::string text = line.substr(at, loc.region());
  std::string digits;
  for (const char c : text)
    if (c != '_') digits += c;
  bool negative = false;
  std::size_t k = 0;
  if (k < digits.size() && (digits[k] == '+' || digits[k] == '-')) negative = digits[k++] == '-';
  unsigned base = 10;
  if (digits.size() > k + 1 && digits[k] == '0' && std::isalpha(static_cast<unsigned char>(digits[k + 1]))) {
    base = digits[k + 1] == 'x' ? 16 : digits[k + 1] == 'o' ? 8 : 2;
    k += 2;
  }
  // The magnitude, saturated just past 2^63 (the most a negative literal may reach).
  constexpr std::uint64_t kLimit = std::uint64_t{1} << 63;
  std::uint64_t v = 0;
  for (; k < digits.size(); ++k) {
    const char c = static_cast<char>(std::tolower(static_cast<unsigned char>(digits[k])));
    const unsigned d = std::isdigit(static_cast<unsigned char>(c)) ? static_cast<unsigned>(c - '0')
                                                                   : static_cast<unsigned>(c - 'a') + 10;
    if (d >= base) return std::nullopt;  // not a literal this function knows: leave it to toml11
    v = v > (kLimit + 1 - d) / base ? kLimit + 1 : v * base + d;
  }
  if (v > (negative ? kLimit : kLimit - 1)) return text;
  return std::nullopt;
}

std::string type_name(const toml::value& x) {
  switch (x.type()) {
    case toml::value_t::boolean:
      return fmt::format("a boolean ({})", x.as_boolean());
    case toml::value_t::integer:
      if (const auto big = integer_out_of_range(x)) return fmt::format("an integer ({})", *big);
      return fmt::format("an integer ({})", x.as_integer());
    case toml::value_t::floating:
      return fmt::format("a float ({})", x.as_floating());
    case toml::value_t::string:
      return fmt::format("a string ({})", show_str(x.as_string().str));
    case toml::value_t::array:
      return "an array";
    case toml::value_t::table:
      return "a table";
    case toml::value_t::empty:
      return "nothing";
    default:
      return "a date or time";
  }
}

namespace {
bool has_place(const toml::value& v) {
  const auto loc = v.location();
  return !loc.file_name().empty() && loc.file_name() != "unknown file";
}
const toml::value* placed(const toml::value& v) {
  if (has_place(v)) return &v;
  if (v.is_table())
    for (const auto& [k, c] : v.as_table())
      if (const auto* p = placed(c)) return p;
  return nullptr;
}
}  // namespace

std::string Source::at(const toml::value& v) const {
  const auto* p = placed(v);
  if (!p) return scene;
  const auto loc = p->location();
  if (loc.file_name().rfind("--set ", 0) == 0) return loc.file_name();
  return fmt::format("{}:{}", loc.file_name(), loc.line());
}

std::tuple<int, std::uint_least32_t, std::uint_least32_t> Source::order(const toml::value& v) {
  const auto* p = placed(v);
  if (!p) return {0, 0, 0};
  const auto loc = p->location();
  const bool from_set = loc.file_name().rfind("--set ", 0) == 0;
  return {from_set ? 0 : 1, loc.line(), loc.column()};
}

void Tab::fail(const toml::value& at, const std::string& k, const std::string& msg) const {
  throw SceneError(fmt::format("{}: {}: {}", src_->at(at), key(k), msg));
}

void Tab::missing(const std::string& k, const std::string& msg) const {
  throw SceneError(fmt::format("{}: {}: missing; {}", at(), key(k), msg));
}

const toml::value* Tab::get(const std::string& k) const {
  const auto& t = v_->as_table();
  auto it = t.find(k);
  return it == t.end() ? nullptr : &it->second;
}

double Tab::number(const toml::value& x, const std::string& k) const {
  double d = 0;
  if (const auto big = integer_out_of_range(x))
    fail(x, k,
         fmt::format("expected a number, got the integer {}, outside the 64-bit integers [{}, {}] TOML allows; "
                     "write it as a float (with a decimal point or an exponent)",
                     *big, std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::max()));
  if (x.is_integer())
    d = static_cast<double>(x.as_integer());
  else if (x.is_floating())
    d = x.as_floating();
  else
    fail(x, k, fmt::format("expected a number, got {}", type_name(x)));
  if (!std::isfinite(d)) fail(x, k, fmt::format("expected a finite number, got {}", d));
  return d;
}

double Tab::number(const std::string& k, double def) const {
  const auto* x = get(k);
  return x ? number(*x, k) : def;
}

double Tab::positive(const std::string& k, double def) const {
  const auto* x = get(k);
  if (!x) return def;
  const double d = number(*x, k);
  if (!(d > 0)) fail(*x, k, fmt::format("expected a positive number, got {}", d));
  return d;
}

double Tab::non_negative(const std::string& k, double def) const {
  const auto* x = get(k);
  if (!x) return def;
  const double d = number(*x, k);
  if (!(d >= 0)) fail(*x, k, fmt::format("expected a number >= 0, got {}", d));
  return d;
}

double Tab::in_range(const std::string& k, double def, const Interval& r) const {
  const auto* x = get(k);
  if (!x) return def;
  const double d = number(*x, k);
  if (d < r.lo || d > r.hi || (r.lo_open && d == r.lo) || (r.hi_open && d == r.hi))
    fail(*x, k,
         fmt::format("expected a number in {}{}, {}{}, got {}", r.lo_open ? "(" : "[", r.lo, r.hi,
                     r.hi_open ? ")" : "]", d));
  return d;
}

std::int64_t Tab::integer(const std::string& k, std::int64_t def, std::int64_t min, std::int64_t max) const {
  const auto* x = get(k);
  if (!x) return def;
  if (x->is_floating() && std::isfinite(x->as_floating()) && x->as_floating() == std::floor(x->as_floating()) &&
      std::fabs(x->as_floating()) < 9e18)
    fail(*x, k,
         fmt::format("expected an integer, got a float ({}); write it without a decimal point or exponent, "
                     "e.g. {}",
                     x->as_floating(), static_cast<std::int64_t>(x->as_floating())));
  if (!x->is_integer()) fail(*x, k, fmt::format("expected an integer, got {}", type_name(*x)));
  if (const auto big = integer_out_of_range(*x))
    fail(*x, k, fmt::format("expected an integer in [{}, {}], got {}", min, max, *big));
  const auto i = x->as_integer();
  if (i < min || i > max) fail(*x, k, fmt::format("expected an integer in [{}, {}], got {}", min, max, i));
  return i;
}

bool Tab::boolean(const std::string& k, bool def) const {
  const auto* x = get(k);
  if (!x) return def;
  if (!x->is_boolean()) fail(*x, k, fmt::format("expected true or false, got {}", type_name(*x)));
  return x->as_boolean();
}

std::string Tab::string(const std::string& k, const std::string& def) const {
  const auto* x = get(k);
  if (!x) return def;
  if (!x->is_string()) fail(*x, k, fmt::format("expected a string, got {}", type_name(*x)));
  return x->as_string().str;
}

namespace {
std::string describe_array(const toml::value& x) {
  if (x.is_array()) return fmt::format("an array of {}", x.as_array().size());
  return type_name(x);
}
}  // namespace

std::pair<double, double> Tab::vec2(const std::string& k, std::pair<double, double> def) const {
  const auto* x = get(k);
  if (!x) return def;
  if (!x->is_array() || x->as_array().size() != 2)
    fail(*x, k, fmt::format("expected an array of two numbers [x, y], got {}", describe_array(*x)));
  return {number(x->as_array()[0], k), number(x->as_array()[1], k)};
}

Gid Tab::gid(const toml::value& x, const std::string& k) const {
  if (!x.is_integer()) fail(x, k, fmt::format("expected an integer particle id, got {}", type_name(x)));
  if (const auto big = integer_out_of_range(x))
    fail(x, k,
         fmt::format("expected a particle id in [0, {}], got {}", std::numeric_limits<std::int64_t>::max(), *big));
  if (x.as_integer() < 0) fail(x, k, fmt::format("expected a particle id >= 0, got {}", x.as_integer()));
  return static_cast<Gid>(x.as_integer());
}

PairKey Tab::pair(const toml::value& x, const std::string& k, const char* example) const {
  if (!x.is_array() || x.as_array().size() != 2)
    fail(x, k, fmt::format("expected a pair of particle ids, e.g. {}, got {}", example, describe_array(x)));
  const Gid a = gid(x.as_array()[0], k), b = gid(x.as_array()[1], k);
  if (a == b) fail(x, k, fmt::format("a pair needs two different particle ids, got [{}, {}]", a, b));
  return PairKey::of(a, b);
}

std::optional<Tab> Tab::table(const std::string& k) const {
  const auto* x = get(k);
  if (!x) return std::nullopt;
  if (!x->is_table()) fail(*x, k, fmt::format("expected a table, got {}", type_name(*x)));
  return Tab(*src_, *x, key(k));
}

const toml::array* Tab::array(const std::string& k) const {
  const auto* x = get(k);
  if (!x) return nullptr;
  if (!x->is_array()) fail(*x, k, fmt::format("expected an array, got {}", type_name(*x)));
  return &x->as_array();
}

// ---------------------------------------------------------------------------------------------
// Reading the file and the --set overrides.

namespace {

/// Turns toml11's multi-line syntax error into "FILE:LINE: TOML syntax: what".
[[noreturn]] void throw_syntax_error(const std::string& path, const toml::exception& e, std::uint_least32_t line) {
  std::istringstream in(e.what());
  std::string first, text;
  std::getline(in, first);
  if (first.rfind("[error] ", 0) == 0) first = first.substr(8);
  if (first.rfind("toml::", 0) == 0) {
    const auto colon = first.find(": ");
    if (colon != std::string::npos) first = first.substr(colon + 2);
  }
  // The excerpt lines look like " 3 | a = 3" followed by "   |     ^--- comment".
  std::vector<std::pair<unsigned long, std::string>> marks;
  while (std::getline(in, text)) {
    const std::string t = trim(text);
    const auto bar = t.find(" |");
    if (bar != std::string::npos && bar > 0 &&
        std::all_of(t.begin(), t.begin() + static_cast<long>(bar), [](char c) { return c >= '0' && c <= '9'; })) {
      marks.emplace_back(std::stoul(t.substr(0, bar)), "");
    } else if (!marks.empty() && t.rfind("|", 0) == 0) {
      const auto dash = t.find("--- ");
      const auto tilde = t.find_last_of('~');
      if (dash != std::string::npos)
        marks.back().second = trim(t.substr(dash + 4));
      else if (tilde != std::string::npos)
        marks.back().second = trim(t.substr(tilde + 1));
    }
  }
  std::string msg = trim(first);
  if (!msg.empty() && msg.back() == '.') msg.pop_back();
  if (!marks.empty()) {
    line = static_cast<std::uint_least32_t>(marks.back().first);
    std::string c = marks.back().second;
    if (!c.empty() && c.back() == '.') c.pop_back();
    const auto open = msg.find(" (\""), close = msg.find("\") already exists");
    if (open != std::string::npos && close != std::string::npos && close > open && marks.size() >= 2) {
      // value ("a") already exists -> key "a" is defined twice (first at line 1)
      const std::string what = msg.substr(0, open) == "table" ? "table" : "key";
      msg = fmt::format("{} \"{}\" is defined twice (first at line {})", what, msg.substr(open + 3, close - open - 3),
                        marks.front().first);
    } else if (!c.empty() && c != "here") {
      msg += " (" + c + ")";
    }
  }
  if (path.rfind("--set ", 0) == 0) throw SceneError(fmt::format("{}: TOML syntax: {}", path, msg));
  throw SceneError(fmt::format("{}:{}: TOML syntax: {}", path, line, msg));
}

}  // namespace

toml::value parse_file(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(path, ec)) throw SceneError(fmt::format("{}: cannot open the scene file: no such file", path));
  if (fs::is_directory(path, ec)) throw SceneError(fmt::format("{}: cannot open the scene file: it is a folder", path));
  {
    std::ifstream probe(path);
    if (!probe) throw SceneError(fmt::format("{}: cannot open the scene file: {}", path, std::strerror(errno)));
  }
  try {
    return toml::parse(path);
  } catch (const toml::syntax_error& e) {
    throw_syntax_error(path, e, e.location().line());
  } catch (const toml::exception& e) {
    throw_syntax_error(path, e, e.location().line());
  } catch (const std::exception& e) {
    std::string what = e.what();
    throw SceneError(fmt::format("{}: cannot read the scene file: {}", path, what.substr(0, what.find('\n'))));
  }
}

namespace {

bool bare_key(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  });
}

std::string toml_quote(const std::string& s) {
  std::string o = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\')
      o += std::string("\\") + c;
    else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      o += fmt::format("\\u{:04x}", static_cast<unsigned char>(c));
    else
      o += c;
  }
  return o + "\"";
}

}  // namespace

std::string apply_override(toml::value& root, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos)
    throw SceneError(
        fmt::format("--set {}: expected key=value, e.g. --set run.steps=1000", SceneError::one_line(assignment)));
  const std::string path = trim(assignment.substr(0, eq));
  const std::string text = trim(assignment.substr(eq + 1));
  const std::string name = "--set " + path + "=" + text;
  if (path.empty()) throw SceneError(fmt::format("{}: expected key=value with a key before '='", name));
  if (text.empty())
    throw SceneError(fmt::format("{}: {}: expected a value after '=', e.g. --set run.steps=1000", name, path));
  std::vector<std::string> parts;
  for (std::size_t start = 0;;) {
    const auto dot = path.find('.', start);
    parts.push_back(path.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (!bare_key(parts.back()))
      throw SceneError(
          fmt::format("{}: {}: expected a dotted key of letters, digits, '_' and '-' (e.g. run.steps)", name, path));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  toml::value parsed;
  try {
    std::istringstream ss("v = " + text);
    parsed = toml::parse(ss, name).as_table().at("v");
  } catch (const std::exception&) {
    // Not a TOML value: a bare word is taken as a string.
    try {
      std::istringstream ss("v = " + toml_quote(text));
      parsed = toml::parse(ss, name).as_table().at("v");
    } catch (const std::exception&) {
      throw SceneError(fmt::format("{}: {}: expected a TOML value or a word", name, path));
    }
  }
  toml::value* cur = &root;
  std::string sofar;
  for (std::size_t k = 0; k < parts.size(); ++k) {
    if (!cur->is_table())
      throw SceneError(fmt::format("{}: {}: '{}' is {}, not a table, so it has no key '{}'", name, path, sofar,
                                   type_name(*cur), parts[k]));
    auto& t = cur->as_table();
    if (k + 1 == parts.size()) {
      t[parts[k]] = parsed;
      break;
    }
    if (!t.count(parts[k])) t[parts[k]] = toml::table{};
    cur = &t[parts[k]];
    sofar += (sofar.empty() ? "" : ".") + parts[k];
  }
  return path;
}

}  // namespace bdem::scene_io
