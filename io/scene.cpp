#include "io/scene.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <toml.hpp>
#include <tuple>
#include <unordered_map>

namespace bdem {

std::string SceneError::one_line(const std::string& text) {
  std::string o;
  o.reserve(text.size());
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\n')
      o += "\\n";
    else if (c == '\r')
      o += "\\r";
    else if (c == '\t')
      o += "\\t";
    else if (u < 0x20 || u == 0x7f)
      o += fmt::format("\\x{:02x}", u);
    else
      o += c;
  }
  return o;
}

SceneError::SceneError(const std::string& what) : std::runtime_error(one_line(what)) {}
SceneError::SceneError(const char* what) : SceneError(std::string(what)) {}

namespace {

/// Largest step count a scene may ask for: step * dt stays exact in a double.
constexpr std::int64_t kMaxSteps = std::int64_t{1} << 53;
/// Default ramp of a biaxial stage's axial speed, in axial strain (at most half the stage).
constexpr double kRampStrain = 0.01;

// ---------------------------------------------------------------------------------------------
// The keys every table accepts. The pre-pass (check_keys) refuses anything else before a single
// value is read, so a typo is reported as a typo and not as a missing key.

struct TableKeys {
  std::string name;  ///< "" is the top level; "particles[]" an element of the particles array
  std::vector<std::string> keys;
};

const std::vector<TableKeys>& schema() {
  static const std::vector<TableKeys> s = {
      {"",
       {"material", "bond", "damping", "particles", "packing", "box", "walls", "run", "output", "checkpoint",
        "parallel", "stages", "specimen", "start"}},
      {"start", {"from", "after"}},
      {"material", {"stiffness_set", "density", "thickness", "kn", "ks", "mu"}},
      {"bond", {"knc", "knt", "ks", "Rt", "Rs", "n", "all_contacts", "pairs"}},
      {"damping", {"local", "global", "normal", "shear", "clip_normal"}},
      {"particles[]", {"id", "x", "y", "r", "vx", "vy", "omega", "motion"}},
      {"packing", {"file"}},
      {"box", {"xmin", "xmax", "ymin", "ymax", "kn"}},
      {"walls[]", {"name", "point", "normal", "velocity", "kn", "encloses"}},
      {"run", {"gravity", "dt", "dt_factor", "steps", "duration", "skin", "rebuild_frame"}},
      {"output",
       {"every", "trace_every", "trace_particles", "trace_pairs", "final_state", "snapshot_every", "snapshot_stage_end",
        "snapshot_strains"}},
      {"checkpoint", {"every", "seconds", "stage_end", "keep"}},
      {"parallel", {"repartition", "imbalance", "blocks_per_rank", "simd"}},
      {"specimen",
       {"count", "method", "start_fraction", "d_min", "d_max", "seed", "width", "void_ratio", "layers",
        "undercompaction", "compaction_speed", "friction", "rotation", "kn"}},
      {"stages[]", {"kind",        "name",        "stress",         "stress_x",     "stress_y",       "pressures",
                    "confining",   "strain_rate", "inertial",       "axial_strain", "steps",          "Rt",
                    "Rs",          "stress_tol",  "unbalanced_tol", "servo_gain",   "max_wall_speed", "check_every",
                    "max_steps",   "zero_strain", "local_damping",  "friction",     "rotation",       "damping_frame",
                    "ramp_strain", "balance_tol", "global_damping", "servo_walls"}},
  };
  return s;
}

const std::vector<std::string>& keys_of(const std::string& table) {
  for (const auto& t : schema())
    if (t.name == table) return t.keys;
  static const std::vector<std::string> none;
  return none;
}

bool contains(const std::vector<std::string>& v, const std::string& k) {
  return std::find(v.begin(), v.end(), k) != v.end();
}

/// How a table is written in a scene, for messages.
std::string table_label(const std::string& name) {
  if (name.empty()) return "the top level";
  if (name == "particles[]") return "particles = [{...}]";
  if (name == "walls[]") return "[[walls]]";
  if (name == "stages[]") return "[[stages]]";
  return "[" + name + "]";
}

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

/// Optimal-string-alignment distance (a transposition counts as one edit): stpes -> steps is 1.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i)
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[n][m];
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

/// Where the values of a scene come from: "FILE:LINE", "--set key=value", or the scene file
/// alone. A table that only exists because a --set created it has no place of its own; it is
/// reported where its first located value came from.
struct Source {
  std::string scene;

  static bool has_place(const toml::value& v) {
    const auto loc = v.location();
    return !loc.file_name().empty() && loc.file_name() != "unknown file";
  }
  static const toml::value* placed(const toml::value& v) {
    if (has_place(v)) return &v;
    if (v.is_table())
      for (const auto& [k, c] : v.as_table())
        if (const auto* p = placed(c)) return p;
    return nullptr;
  }

  [[nodiscard]] std::string at(const toml::value& v) const {
    const auto* p = placed(v);
    if (!p) return scene;
    const auto loc = p->location();
    if (loc.file_name().rfind("--set ", 0) == 0) return loc.file_name();
    return fmt::format("{}:{}", loc.file_name(), loc.line());
  }
  /// Sort key that puts values in file order (--set values first).
  [[nodiscard]] static std::tuple<int, std::uint_least32_t, std::uint_least32_t> order(const toml::value& v) {
    const auto* p = placed(v);
    if (!p) return {0, 0, 0};
    const auto loc = p->location();
    const bool from_set = loc.file_name().rfind("--set ", 0) == 0;
    return {from_set ? 0 : 1, loc.line(), loc.column()};
  }
};

/// Reads one TOML table with typed, range-checked getters; every failure names the value's
/// file, line and dotted key.
class Tab {
 public:
  Tab(const Source& src, const toml::value& v, std::string path) : src_(&src), v_(&v), path_(std::move(path)) {}

  [[nodiscard]] std::string key(const std::string& k) const { return path_.empty() ? k : path_ + "." + k; }
  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] const toml::value& value() const { return *v_; }
  [[nodiscard]] std::string at() const { return src_->at(*v_); }
  [[nodiscard]] std::string at(const toml::value& x) const { return src_->at(x); }

  [[noreturn]] void fail(const toml::value& at, const std::string& k, const std::string& msg) const {
    throw SceneError(fmt::format("{}: {}: {}", src_->at(at), key(k), msg));
  }
  /// A required key is absent: reported at the table's own line.
  [[noreturn]] void missing(const std::string& k, const std::string& msg) const {
    throw SceneError(fmt::format("{}: {}: missing; {}", at(), key(k), msg));
  }

  [[nodiscard]] const toml::value* get(const std::string& k) const {
    const auto& t = v_->as_table();
    auto it = t.find(k);
    return it == t.end() ? nullptr : &it->second;
  }
  [[nodiscard]] bool has(const std::string& k) const { return get(k) != nullptr; }

  double number(const toml::value& x, const std::string& k) const {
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
  double number(const std::string& k, double def) const {
    const auto* x = get(k);
    return x ? number(*x, k) : def;
  }
  double positive(const std::string& k, double def) const {
    const auto* x = get(k);
    if (!x) return def;
    const double d = number(*x, k);
    if (!(d > 0)) fail(*x, k, fmt::format("expected a positive number, got {}", d));
    return d;
  }
  double non_negative(const std::string& k, double def) const {
    const auto* x = get(k);
    if (!x) return def;
    const double d = number(*x, k);
    if (!(d >= 0)) fail(*x, k, fmt::format("expected a number >= 0, got {}", d));
    return d;
  }
  /// A number in an interval; lo_open/hi_open exclude the bound.
  double in_range(const std::string& k, double def, double lo, double hi, bool lo_open, bool hi_open) const {
    const auto* x = get(k);
    if (!x) return def;
    const double d = number(*x, k);
    if (d < lo || d > hi || (lo_open && d == lo) || (hi_open && d == hi))
      fail(*x, k,
           fmt::format("expected a number in {}{}, {}{}, got {}", lo_open ? "(" : "[", lo, hi, hi_open ? ")" : "]", d));
    return d;
  }
  std::int64_t integer(const std::string& k, std::int64_t def, std::int64_t min, std::int64_t max) const {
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
  bool boolean(const std::string& k, bool def) const {
    const auto* x = get(k);
    if (!x) return def;
    if (!x->is_boolean()) fail(*x, k, fmt::format("expected true or false, got {}", type_name(*x)));
    return x->as_boolean();
  }
  std::string string(const std::string& k, const std::string& def) const {
    const auto* x = get(k);
    if (!x) return def;
    if (!x->is_string()) fail(*x, k, fmt::format("expected a string, got {}", type_name(*x)));
    return x->as_string().str;
  }
  std::pair<double, double> vec2(const std::string& k, std::pair<double, double> def) const {
    const auto* x = get(k);
    if (!x) return def;
    if (!x->is_array() || x->as_array().size() != 2)
      fail(*x, k, fmt::format("expected an array of two numbers [x, y], got {}", describe_array(*x)));
    return {number(x->as_array()[0], k), number(x->as_array()[1], k)};
  }
  Gid gid(const toml::value& x, const std::string& k) const {
    if (!x.is_integer()) fail(x, k, fmt::format("expected an integer particle id, got {}", type_name(x)));
    if (const auto big = integer_out_of_range(x))
      fail(x, k,
           fmt::format("expected a particle id in [0, {}], got {}", std::numeric_limits<std::int64_t>::max(), *big));
    if (x.as_integer() < 0) fail(x, k, fmt::format("expected a particle id >= 0, got {}", x.as_integer()));
    return static_cast<Gid>(x.as_integer());
  }
  /// [a, b] with two different particle ids.
  PairKey pair(const toml::value& x, const std::string& k, const char* example) const {
    if (!x.is_array() || x.as_array().size() != 2)
      fail(x, k, fmt::format("expected a pair of particle ids, e.g. {}, got {}", example, describe_array(x)));
    const Gid a = gid(x.as_array()[0], k), b = gid(x.as_array()[1], k);
    if (a == b) fail(x, k, fmt::format("a pair needs two different particle ids, got [{}, {}]", a, b));
    return PairKey::of(a, b);
  }
  /// A sub-table (its type was checked by the pre-pass); nullopt if absent.
  [[nodiscard]] std::optional<Tab> table(const std::string& k) const {
    const auto* x = get(k);
    if (!x) return std::nullopt;
    if (!x->is_table()) fail(*x, k, fmt::format("expected a table, got {}", type_name(*x)));
    return Tab(*src_, *x, key(k));
  }
  [[nodiscard]] const toml::array* array(const std::string& k) const {
    const auto* x = get(k);
    if (!x) return nullptr;
    if (!x->is_array()) fail(*x, k, fmt::format("expected an array, got {}", type_name(*x)));
    return &x->as_array();
  }

  static std::string describe_array(const toml::value& x) {
    if (x.is_array()) return fmt::format("an array of {}", x.as_array().size());
    return type_name(x);
  }

 private:
  const Source* src_;
  const toml::value* v_;
  std::string path_;
};

// ---------------------------------------------------------------------------------------------
// Pre-pass: table types and key names.

struct Problem {
  std::tuple<int, std::uint_least32_t, std::uint_least32_t> order;
  std::string message;
};

std::string unknown_key_hint(const std::string& schema_name, const std::string& k, const toml::value& table) {
  // The TOML gotcha: a key written below a [table] header belongs to that table.
  const std::string header = trim(table.location().line_str());
  if (!schema_name.empty() && contains(keys_of(""), k) && !header.empty() && header[0] == '[')
    return fmt::format(
        "'{}' is a top-level key, but it is written below the {} header, so TOML puts it in that table; "
        "move it above the first [table] header of the file",
        k, header);
  if (schema_name.empty()) {
  }
  const auto& known = keys_of(schema_name);
  std::string best;
  std::size_t best_d = 1000;
  for (const auto& c : known) {
    const std::size_t d = edit_distance(lower(k), lower(c));
    if (d < best_d) best_d = d, best = c;
  }
  const std::size_t limit = k.size() <= 3 ? 1 : 2;
  if (best_d <= limit && best_d < k.size()) return fmt::format("did you mean '{}'?", best);
  std::vector<std::string> elsewhere;
  for (const auto& t : schema())
    if (t.name != schema_name && contains(t.keys, k)) elsewhere.push_back(table_label(t.name));
  if (!elsewhere.empty())
    return fmt::format("'{}' is a key of {}, not of {}", k, fmt::join(elsewhere, " and "), table_label(schema_name));
  return fmt::format("the keys of {} are: {}", table_label(schema_name), fmt::join(known, ", "));
}

void check_table(const Source& src, const toml::value& v, const std::string& path, const std::string& schema_name,
                 std::vector<Problem>& out) {
  const auto& known = keys_of(schema_name);
  for (const auto& [k, val] : v.as_table()) {
    if (contains(known, k)) continue;
    const std::string dotted = path.empty() ? k : path + "." + k;
    out.push_back({Source::order(val),
                   fmt::format("{}: {}: unknown key; {}", src.at(val), dotted, unknown_key_hint(schema_name, k, v))});
  }
}

/// Refuses unknown keys and tables of the wrong type, reporting the first problem in file order.
void check_keys(const Source& src, const toml::value& root) {
  std::vector<Problem> problems;
  check_table(src, root, "", "", problems);
  const auto& top = root.as_table();
  for (const auto& [k, val] : top) {
    if (!contains(keys_of(""), k)) continue;
    if (k == "particles" || k == "walls" || k == "stages") {
      const char* example = k == "particles" ? "particles = [{id = 1, x = 0.0, y = 0.0, r = 0.004}]"
                            : k == "walls"   ? "[[walls]] with name, point and normal"
                                             : "[[stages]] with kind = \"consolidate\", \"bond\", ...";
      if (!val.is_array()) {
        problems.push_back({Source::order(val), fmt::format("{}: {}: expected an array of tables ({}), got {}",
                                                            src.at(val), k, example, type_name(val))});
        continue;
      }
      std::size_t i = 0;
      for (const auto& e : val.as_array()) {
        const std::string name = fmt::format("{}[{}]", k, i++);
        if (!e.is_table())
          problems.push_back({Source::order(e), fmt::format("{}: {}: expected a table ({}), got {}", src.at(e), name,
                                                            example, type_name(e))});
        else
          check_table(src, e, name, k + "[]", problems);
      }
    } else if (!val.is_table()) {
      problems.push_back({Source::order(val),
                          fmt::format("{}: {}: expected a table [{}], got {}", src.at(val), k, k, type_name(val))});
    } else {
      check_table(src, val, k, k, problems);
    }
  }
  if (problems.empty()) return;
  const auto first = std::min_element(problems.begin(), problems.end(),
                                      [](const Problem& a, const Problem& b) { return a.order < b.order; });
  throw SceneError(first->message);
}

// ---------------------------------------------------------------------------------------------
// Reading the file and the --set overrides.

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

/// "a.b.c=value" into the root table; returns the dotted key.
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

/// Keys of which a scene gives one or the other. A --set of one replaces the other given in the
/// file (so --set run.steps=100 works on a scene that gives duration).
const std::vector<std::pair<std::string, std::string>>& alternatives() {
  static const std::vector<std::pair<std::string, std::string>> a = {{"steps", "duration"}, {"dt", "dt_factor"}};
  return a;
}

void resolve_alternatives(toml::value& root, const std::set<std::string>& set_keys) {
  if (!root.as_table().count("run") || !root.as_table().at("run").is_table()) return;
  auto& run = root.as_table().at("run").as_table();
  for (const auto& [a, b] : alternatives()) {
    const bool sa = set_keys.count("run." + a) != 0, sb = set_keys.count("run." + b) != 0;
    if (sa && !sb) run.erase(b);
    if (sb && !sa) run.erase(a);
  }
}

// ---------------------------------------------------------------------------------------------
// Particles.

/// Where a particle was defined, for messages about it.
struct Origin {
  std::string at;   ///< "FILE:LINE"
  std::string key;  ///< "particles[3].id" or "column id"
};

/// Where every particle was defined, in particle order: the entries of particles = [...] first,
/// then the rows of the packing file (a line number each, the text only made for a message).
class Origins {
 public:
  void add_listed(Origin o) { listed_.push_back(std::move(o)); }
  void set_csv_file(const std::string& file) { csv_file_ = file; }
  void add_csv_line(std::size_t line) { csv_line_.push_back(line); }
  [[nodiscard]] Origin operator[](std::size_t k) const {
    if (k < listed_.size()) return listed_[k];
    return {fmt::format("{}:{}", csv_file_, csv_line_.at(k - listed_.size())), "column id"};
  }

 private:
  std::vector<Origin> listed_;
  std::string csv_file_;
  std::vector<std::size_t> csv_line_;
};

/// Refuses two disks with the same centre, and two disks overlapping by more than half the
/// smaller radius unless both are prescribed (a rough wall of fixed disks may overlap as it
/// likes): the contact law is for small overlaps, and a disk pushed out of a deep one leaves at
/// any speed. The disks go into square cells of side 2 r_max (so that two disks that touch are in
/// the same or adjacent cells), sorted by cell: O(n log n). Of all such pairs the one whose later
/// disk comes first in the scene is reported, at that disk's place.
void check_overlaps(const std::vector<ParticleSpec>& p, const Origins& origin) {
  const std::size_t n = p.size();
  if (n < 2) return;
  double r_max = 0, extent = 0;
  for (const auto& q : p) {
    r_max = std::max(r_max, q.r);
    extent = std::max({extent, std::fabs(q.x), std::fabs(q.y)});
  }
  // Cells no smaller than extent / 2^50, so that every cell index is an exact 64-bit integer.
  const double h = std::max(2.0 * r_max, extent * 0x1p-50);
  struct Entry {
    std::int64_t cy, cx;
    std::size_t k;
  };
  std::vector<Entry> cells(n);
  for (std::size_t k = 0; k < n; ++k)
    cells[k] = {static_cast<std::int64_t>(std::floor(p[k].y / h)), static_cast<std::int64_t>(std::floor(p[k].x / h)),
                k};
  const auto before = [](const Entry& a, const Entry& b) {
    return std::tie(a.cy, a.cx, a.k) < std::tie(b.cy, b.cx, b.k);
  };
  std::sort(cells.begin(), cells.end(), before);
  std::size_t best_a = n, best_b = n;  // the pair to report: later disk b first in scene order, then a
  const auto test = [&](std::size_t a, std::size_t b) {
    if (a > b) std::swap(a, b);
    if (b > best_b || (b == best_b && a >= best_a)) return;
    const auto &u = p[a], &v = p[b];
    const double dx = v.x - u.x, dy = v.y - u.y;
    const bool same = dx == 0.0 && dy == 0.0;
    const bool both_prescribed = u.motion != Motion::Free && v.motion != Motion::Free;
    if (same || (!both_prescribed && std::sqrt(dx * dx + dy * dy) < u.r + v.r - 0.5 * std::min(u.r, v.r))) {
      best_a = a;
      best_b = b;
    }
  };
  for (std::size_t c = 0; c < n;) {
    std::size_t end = c;
    while (end < n && cells[end].cy == cells[c].cy && cells[end].cx == cells[c].cx) ++end;
    for (std::size_t i = c; i < end; ++i)
      for (std::size_t j = i + 1; j < end; ++j) test(cells[i].k, cells[j].k);
    // The neighbour cells after this one in (cy, cx) order: (+1, 0) and the row above.
    const std::int64_t cy = cells[c].cy, cx = cells[c].cx;
    for (const auto& [oy, ox] : {std::pair{0, 1}, std::pair{1, -1}, std::pair{1, 0}, std::pair{1, 1}}) {
      const Entry lo{cy + oy, cx + ox, 0};
      for (auto it = std::lower_bound(cells.begin(), cells.end(), lo, before);
           it != cells.end() && it->cy == lo.cy && it->cx == lo.cx; ++it)
        for (std::size_t i = c; i < end; ++i) test(cells[i].k, it->k);
    }
    c = end;
  }
  if (best_b == n) return;
  const auto &a = p[best_a], &b = p[best_b];
  const Origin at = origin[best_b];
  // The entry's position key: particles[K].x, or the column x of a CSV row.
  const std::string key = at.key == "column id" ? "column x" : at.key.substr(0, at.key.size() - 2) + "x";
  if (a.x == b.x && a.y == b.y)
    throw SceneError(fmt::format(
        "{}: {}: particle {} has the same centre ({}, {}) as particle {} ({}); two disks cannot share a centre", at.at,
        key, b.id, b.x, b.y, a.id, origin[best_a].at));
  const double overlap = a.r + b.r - std::hypot(b.x - a.x, b.y - a.y);
  throw SceneError(fmt::format(
      "{}: {}: particles {} and {} ({}) overlap by {:.6g} m, more than half the smaller radius ({:.6g} m); the "
      "contact law is for small overlaps (a disk pushed out of a deep one leaves at any speed): move the disks "
      "apart, or make both prescribed",
      at.at, key, b.id, a.id, origin[best_a].at, overlap, std::min(a.r, b.r)));
}

/// Refuses a radius whose disk has no usable mass or moment of inertia.
std::optional<std::string> mass_problem(const MaterialParams& mat, double r) {
  const double m = mat.density * M_PI * r * r * mat.thickness;
  const double inertia = 0.5 * m * r * r;
  if (!(m > 0) || !std::isfinite(m) || !(inertia > 0) || !std::isfinite(inertia))
    return fmt::format(
        "radius {} m gives a disk of mass {} kg and moment of inertia {} kg m^2 (density {} kg/m^3, thickness {} m); "
        "both must be positive and finite",
        r, m, inertia, mat.density, mat.thickness);
  return std::nullopt;
}

void read_particle_csv(const std::string& file, const MaterialParams& mat, std::vector<ParticleSpec>& out,
                       Origins& origin) {
  std::ifstream in(file);
  std::string line;
  std::vector<std::string> cols;
  std::size_t lineno = 0, header_line = 0;
  auto split = [](const std::string& s) {
    std::vector<std::string> v;
    std::string c;
    std::stringstream ss(s);
    while (std::getline(ss, c, ',')) v.push_back(trim(c));
    if (!s.empty() && s.back() == ',') v.emplace_back();
    return v;
  };
  while (std::getline(in, line)) {
    ++lineno;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    cols = split(t);
    header_line = lineno;
    break;
  }
  if (header_line == 0)
    throw SceneError(fmt::format("{}:{}: header: the file is empty; expected a header line id,x,y,r", file, lineno));
  static const std::vector<std::string> known = {"id", "x", "y", "r", "vx", "vy", "omega", "fixed"};
  std::unordered_map<std::string, std::size_t> col;
  for (std::size_t k = 0; k < cols.size(); ++k) {
    if (!contains(known, cols[k]))
      throw SceneError(fmt::format("{}:{}: header: unknown column {} (the columns are {})", file, lineno,
                                   show_str(cols[k]), fmt::join(known, ",")));
    if (col.count(cols[k]))
      throw SceneError(fmt::format("{}:{}: header: column '{}' appears twice", file, lineno, cols[k]));
    col[cols[k]] = k;
  }
  for (const char* need : {"id", "x", "y", "r"})
    if (!col.count(need))
      throw SceneError(fmt::format("{}:{}: header: missing column '{}' (need id,x,y,r; optional vx,vy,omega,fixed)",
                                   file, lineno, need));
  const std::size_t before = out.size();
  origin.set_csv_file(file);
  while (std::getline(in, line)) {
    ++lineno;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const auto f = split(t);
    if (f.size() != cols.size())
      throw SceneError(fmt::format("{}:{}: expected {} fields ({}), got {}", file, lineno, cols.size(),
                                   fmt::join(cols, ","), f.size()));
    auto num = [&](const char* name, double def) {
      auto it = col.find(name);
      if (it == col.end()) return def;
      const std::string& s = f[it->second];
      char* end = nullptr;
      errno = 0;
      const double d = std::strtod(s.c_str(), &end);
      if (s.empty() || *end != '\0' || !std::isfinite(d))
        throw SceneError(
            fmt::format("{}:{}: column {}: expected a finite number, got {}", file, lineno, name, show_str(s)));
      return d;
    };
    ParticleSpec p;
    const std::string& ids = f[col["id"]];
    char* end = nullptr;
    errno = 0;
    const long long idv = std::strtoll(ids.c_str(), &end, 10);
    if (ids.empty() || *end != '\0' || idv < 0 || errno == ERANGE)
      throw SceneError(
          fmt::format("{}:{}: column id: expected an integer particle id >= 0, got {}", file, lineno, show_str(ids)));
    p.id = static_cast<Gid>(idv);
    p.x = num("x", 0);
    p.y = num("y", 0);
    p.r = num("r", 0);
    if (!(p.r > 0))
      throw SceneError(fmt::format("{}:{}: column r: expected a positive radius, got {}", file, lineno, p.r));
    if (auto bad = mass_problem(mat, p.r)) throw SceneError(fmt::format("{}:{}: column r: {}", file, lineno, *bad));
    p.vx = num("vx", 0);
    p.vy = num("vy", 0);
    p.w = num("omega", 0);
    const double fixed = num("fixed", 0);
    if (fixed != 0 && fixed != 1)
      throw SceneError(fmt::format("{}:{}: column fixed: expected 0 (free) or 1 (prescribed), got {}", file, lineno,
                                   show_str(f[col["fixed"]])));
    if (fixed == 1) p.motion = Motion::Prescribed;
    out.push_back(p);
    origin.add_csv_line(lineno);
  }
  if (out.size() == before)
    throw SceneError(fmt::format("{}:{}: the file has a header but no particles", file, header_line));
}

}  // namespace

std::vector<std::pair<std::string, std::vector<std::string>>> scene_keys() {
  std::vector<std::pair<std::string, std::vector<std::string>>> out;
  for (const auto& t : schema()) out.emplace_back(t.name, t.keys);
  return out;
}

Scene load_scene(const std::string& path, const std::vector<std::string>& overrides, bool allow_unstable_dt) {
  const Source src{path};
  toml::value root = parse_file(path);
  std::set<std::string> set_keys;
  for (const auto& o : overrides) {
    const std::string k = apply_override(root, o);
    if (!set_keys.insert(k).second)
      throw SceneError(fmt::format("--set {}: {}: given twice", SceneError::one_line(o), k));
  }
  resolve_alternatives(root, set_keys);
  check_keys(src, root);

  Scene s;
  s.path = path;
  const Tab top(src, root, "");
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();

  // Does a stage form bonds? (It decides the time step and the skin, read before the stages.)
  bool bond_stage = false;
  if (const auto* st = root.as_table().count("stages") ? &root.as_table().at("stages") : nullptr; st && st->is_array())
    for (const auto& e : st->as_array())
      if (e.is_table() && e.as_table().count("kind") && e.as_table().at("kind").is_string() &&
          e.as_table().at("kind").as_string().str == "bond")
        bond_stage = true;
  // The strongest bond a stage forms, and where it is given (checked with the stage, later).
  double stage_rt_max = 0;
  const toml::value* stage_rt_at = nullptr;
  std::size_t stage_rt_index = 0;
  if (bond_stage) {
    std::size_t index = 0;
    for (const auto& e : root.as_table().at("stages").as_array()) {
      const toml::value* rt = e.is_table() && e.as_table().count("Rt") ? &e.as_table().at("Rt") : nullptr;
      double v = 0;
      if (rt && rt->is_floating())
        v = rt->as_floating();
      else if (rt && rt->is_integer() && !integer_out_of_range(*rt))
        v = static_cast<double>(rt->as_integer());
      if (v > stage_rt_max) {
        stage_rt_max = v;
        stage_rt_at = rt;
        stage_rt_index = index;
      }
      ++index;
    }
  }

  // [material]
  auto& mat = s.model.material;
  auto& bond = s.model.bond;
  if (auto t = top.table("material")) {
    const std::string set = t->string("stiffness_set", "rod");
    if (set == "rod") {
    } else if (set == "rod_per_length") {
      // The glued-rod stiffnesses divided by the 0.05 m bond length (docs/physics.md §4).
      mat.kn = bond.knc = 2.1e8 / 0.05;
      bond.knt = 8.0e7 / 0.05;
      mat.ks = bond.ks = 6.0e7 / 0.05;
    } else {
      t->fail(*t->get("stiffness_set"), "stiffness_set",
              fmt::format("expected \"rod\" or \"rod_per_length\", got {}", show_str(set)));
    }
    mat.density = t->positive("density", mat.density);
    mat.thickness = t->positive("thickness", mat.thickness);
    mat.kn = t->positive("kn", mat.kn);
    mat.ks = t->positive("ks", mat.ks);
    mat.mu = t->non_negative("mu", mat.mu);
  }

  // [damping]
  auto& damp = s.model.damping;
  if (auto t = top.table("damping")) {
    damp.local_alpha = t->in_range("local", 0.0, 0.0, 1.0, false, true);
    damp.global_rate = t->non_negative("global", 0.0);
    damp.normal_ratio = t->in_range("normal", 0.0, 0.0, 1.0, false, true);
    damp.shear_ratio = t->in_range("shear", 0.0, 0.0, 1.0, false, true);
    damp.clip_normal = t->boolean("clip_normal", true);
  }

  // [bond]: the law here, the listed pairs are checked once the particles are known.
  std::vector<const toml::value*> pair_at;
  const auto bond_tab = top.table("bond");
  if (bond_tab) {
    const auto& t = *bond_tab;
    bond.knc = t.positive("knc", bond.knc);
    bond.knt = t.positive("knt", bond.knt);
    bond.ks = t.positive("ks", bond.ks);
    bond.Rt = t.non_negative("Rt", 0.0);
    const bool rs_given = t.has("Rs");
    bond.Rs = t.non_negative("Rs", 0.0);
    bond.n = t.in_range("n", bond.n, 0.0, 1.0, true, false);
    s.bond_all_contacts = t.boolean("all_contacts", false);
    std::map<PairKey, const toml::value*> seen;
    if (const auto* arr = t.array("pairs")) {
      std::size_t k = 0;
      for (const auto& e : *arr) {
        const std::string name = fmt::format("pairs[{}]", k++);
        const PairKey key = t.pair(e, name, "pairs = [[1, 2], [2, 3]]");
        if (auto it = seen.find(key); it != seen.end())
          t.fail(e, name,
                 fmt::format("the pair [{}, {}] is listed twice (also at {})", key.lo, key.hi, t.at(*it->second)));
        seen[key] = &e;
        s.bond_pairs.push_back(key);
        pair_at.push_back(&e);
      }
    }
    s.bonds_possible = s.bond_all_contacts || !s.bond_pairs.empty() || bond_stage;
    const bool only_stage_strength = !s.bond_all_contacts && s.bond_pairs.empty() && stage_rt_max > 0;
    if (s.bonds_possible && !only_stage_strength) {
      const std::string why = s.bond_all_contacts ? "all_contacts = true"
                              : bond_stage        ? "a stage of kind \"bond\""
                                                  : fmt::format("pairs lists {} pair(s)", s.bond_pairs.size());
      if (!(bond.Rt > 0)) {
        const std::string msg =
            fmt::format("bonds are requested ({}) but Rt = 0; give a tensile strength Rt > 0 (N)", why);
        if (const auto* x = t.get("Rt")) t.fail(*x, "Rt", msg);
        t.missing("Rt", msg);
      }
      if (!rs_given) bond.Rs = 1.75 * bond.Rt;
      if (!(bond.Rs > 0))
        t.fail(*t.get("Rs"), "Rs",
               fmt::format("bonds are requested ({}) but Rs = 0; give a shear strength Rs > 0 (N), or leave "
                           "Rs out for Rs = 1.75 Rt",
                           why));
    } else if (!rs_given) {
      bond.Rs = 1.75 * bond.Rt;
    }
  }
  if (bond_stage) s.bonds_possible = true;

  // particles = [...] and [packing]
  Origins origin;
  double specimen_rmin = 0;  // a generated specimen's smallest radius
  if (const auto* arr = top.array("particles")) {
    std::size_t k = 0;
    for (const auto& e : *arr) {
      const Tab t(src, e, fmt::format("particles[{}]", k++));
      for (const char* need : {"id", "x", "y", "r"})
        if (!t.has(need)) t.missing(need, "every particle needs id, x, y and r");
      ParticleSpec p;
      p.id = t.gid(*t.get("id"), "id");
      p.x = t.number("x", 0);
      p.y = t.number("y", 0);
      p.r = t.positive("r", 0);
      if (auto bad = mass_problem(mat, p.r)) t.fail(*t.get("r"), "r", *bad);
      p.vx = t.number("vx", 0);
      p.vy = t.number("vy", 0);
      p.w = t.number("omega", 0);
      const std::string motion = t.string("motion", "free");
      if (motion == "fixed") {
        for (const char* v : {"vx", "vy", "omega"})
          if (t.has(v)) t.fail(*t.get(v), v, "a fixed particle cannot have a velocity; use motion = \"prescribed\"");
        p.motion = Motion::Prescribed;
      } else if (motion == "prescribed") {
        p.motion = Motion::Prescribed;
      } else if (motion != "free") {
        t.fail(*t.get("motion"), "motion",
               fmt::format("expected \"free\", \"fixed\" or \"prescribed\", got {}", show_str(motion)));
      }
      s.particles.push_back(p);
      origin.add_listed({src.at(*t.get("id")), t.key("id")});
    }
    s.count_at = fmt::format("{}: particles", src.at(*top.get("particles")));
  }
  if (auto t = top.table("packing")) {
    const auto* fv = t->get("file");
    if (!fv) t->missing("file", "expected file = \"particles.csv\" (relative to the scene's folder)");
    const std::string file = t->string("file", "");
    if (file.empty()) t->fail(*fv, "file", "expected the name of a CSV file, got an empty string");
    const std::filesystem::path fp(file);
    const std::string full = (fp.is_absolute() || dir.empty()) ? file : (dir / fp).string();
    std::error_code ec;
    if (!std::filesystem::exists(full, ec)) t->fail(*fv, "file", fmt::format("cannot open '{}': no such file", full));
    if (!std::filesystem::is_regular_file(full, ec)) t->fail(*fv, "file", fmt::format("'{}' is not a file", full));
    if (!std::ifstream(full)) t->fail(*fv, "file", fmt::format("cannot open '{}': {}", full, std::strerror(errno)));
    read_particle_csv(full, mat, s.particles, origin);
    s.count_at = fmt::format("{}: {}", t->at(*fv), t->key("file"));
  }
  if (auto t = top.table("specimen")) {
    for (const char* other : {"particles", "packing", "box", "walls"})
      if (top.has(other))
        t->fail(t->value(), "count",
                fmt::format("a generated specimen makes its own disks and box; remove '{}' from the scene", other));
    if (!t->has("count")) t->missing("count", "give the number of disks to generate");
    SpecimenSpec sp;
    sp.count = t->integer("count", 0, 1, std::int64_t{1} << 31);
    if (t->has("method")) {
      const std::string m = t->string("method", "");
      if (m == "expansion")
        sp.method = SpecimenMethod::Expansion;
      else if (m != "undercompaction")
        t->fail(*t->get("method"), "method",
                fmt::format("expected \"undercompaction\" or \"expansion\", got \"{}\"", m));
    }
    const bool expansion = sp.method == SpecimenMethod::Expansion;
    if (expansion && t->has("undercompaction"))
      t->fail(*t->get("undercompaction"), "undercompaction",
              "undercompaction applies to method = \"undercompaction\" only");
    if (!expansion && t->has("start_fraction"))
      t->fail(*t->get("start_fraction"), "start_fraction", "start_fraction applies to method = \"expansion\" only");
    sp.start_fraction = t->in_range("start_fraction", sp.start_fraction, 0.05, 0.6, false, true);
    sp.d_min = t->positive("d_min", sp.d_min);
    sp.d_max = t->positive("d_max", std::max(sp.d_max, sp.d_min));
    if (sp.d_max < sp.d_min)
      t->fail(*t->get("d_max"), "d_max", fmt::format("expected d_max >= d_min = {}, got {}", sp.d_min, sp.d_max));
    sp.seed = static_cast<std::uint64_t>(t->integer("seed", 1, 0, std::numeric_limits<std::int64_t>::max()));
    sp.width = t->positive("width", 0.0);
    sp.void_ratio = t->in_range("void_ratio", sp.void_ratio, 0.05, 10.0, false, false);
    sp.layers = static_cast<int>(t->integer("layers", sp.layers, 1, 1000));
    sp.undercompaction = t->in_range("undercompaction", sp.undercompaction, 0.0, 1.0, false, true);
    sp.compaction_speed = t->positive("compaction_speed", sp.compaction_speed);
    sp.friction = t->in_range("friction", -1.0, 0.0, 1e3, false, false);
    sp.rotation = t->boolean("rotation", true);
    if (auto bad = mass_problem(mat, 0.5 * sp.d_min)) t->fail(*t->get("d_min"), "d_min", *bad);
    const double kw = t->positive("kn", mat.kn);
    double w = 0, h = 0;
    specimen_box(sp, w, h, specimen_rmin);
    s.count_at = fmt::format("{}: {}", t->at(*t->get("count")), t->key("count"));
    s.walls.push_back({"bottom", 0, 0, 0, 1, 0, 0, kw, true});
    s.walls.push_back({"top", 0, h, 0, -1, 0, 0, kw, true});
    s.walls.push_back({"left", 0, 0, 1, 0, 0, 0, kw, true});
    s.walls.push_back({"right", w, 0, -1, 0, 0, 0, kw, true});
    s.specimen = sp;
  }
  if (s.particles.empty() && !s.specimen)
    throw SceneError(
        fmt::format("{}: particles: the scene has no particles; give particles = [...] above the first [table] header, "
                    "or a [packing] file",
                    path));
  // Particles by id: for the duplicate check and the look-up of bonded pairs.
  std::vector<std::size_t> by_id(s.particles.size());
  for (std::size_t k = 0; k < by_id.size(); ++k) by_id[k] = k;
  std::stable_sort(by_id.begin(), by_id.end(),
                   [&](std::size_t a, std::size_t b) { return s.particles[a].id < s.particles[b].id; });
  for (std::size_t k = 1; k < by_id.size(); ++k) {
    const std::size_t a = by_id[k - 1], b = by_id[k];
    if (s.particles[a].id == s.particles[b].id)
      throw SceneError(fmt::format("{}: {}: duplicate particle id {} (also at {})", origin[b].at, origin[b].key,
                                   s.particles[b].id, origin[a].at));
  }
  check_overlaps(s.particles, origin);
  // A generated specimen's disks are ids 1 to count (found here as "index" id - 1).
  auto index_of = [&](Gid g) -> std::optional<std::size_t> {
    if (s.specimen) {
      if (g < 1 || g > static_cast<Gid>(s.specimen->count)) return std::nullopt;
      return static_cast<std::size_t>(g - 1);
    }
    const auto it =
        std::lower_bound(by_id.begin(), by_id.end(), g, [&](std::size_t k, Gid v) { return s.particles[k].id < v; });
    if (it == by_id.end() || s.particles[*it].id != g) return std::nullopt;
    return *it;
  };

  // walls: the [box] shortcut and [[walls]]
  std::map<std::string, std::string> wall_at;  // name -> where it was defined
  if (auto t = top.table("box")) {
    for (const char* need : {"xmin", "xmax", "ymin", "ymax"})
      if (!t->has(need)) t->missing(need, "a box needs xmin, xmax, ymin and ymax (m)");
    const double x0 = t->number("xmin", 0), x1 = t->number("xmax", 0);
    const double y0 = t->number("ymin", 0), y1 = t->number("ymax", 0);
    if (!(x1 > x0)) t->fail(*t->get("xmax"), "xmax", fmt::format("expected xmax > xmin = {}, got {}", x0, x1));
    if (!(y1 > y0)) t->fail(*t->get("ymax"), "ymax", fmt::format("expected ymax > ymin = {}, got {}", y0, y1));
    const double kw = t->positive("kn", mat.kn);
    for (std::size_t k = 0; k < s.particles.size(); ++k) {
      const auto& p = s.particles[k];
      const char* side = p.x <= x0 ? "xmin" : p.x >= x1 ? "xmax" : p.y <= y0 ? "ymin" : p.y >= y1 ? "ymax" : nullptr;
      if (side)
        t->fail(*t->get(side), side,
                fmt::format("particle {} ({}) has its centre at ({}, {}), outside the box [{}, {}] x [{}, {}]", p.id,
                            origin[k].at, p.x, p.y, x0, x1, y0, y1));
    }
    s.walls.push_back({"bottom", x0, y0, 0, 1, 0, 0, kw, true});
    s.walls.push_back({"top", x0, y1, 0, -1, 0, 0, kw, true});
    s.walls.push_back({"left", x0, y0, 1, 0, 0, 0, kw, true});
    s.walls.push_back({"right", x1, y0, -1, 0, 0, 0, kw, true});
    for (const char* n : {"bottom", "top", "left", "right"}) wall_at[n] = t->at() + " ([box])";
  }
  if (const auto* arr = top.array("walls")) {
    std::size_t k = 0;
    for (const auto& e : *arr) {
      const Tab t(src, e, fmt::format("walls[{}]", k));
      WallSpec w;
      w.name = t.string("name", fmt::format("wall{}", k));
      if (w.name.empty()) t.fail(*t.get("name"), "name", "expected a non-empty wall name");
      if (auto it = wall_at.find(w.name); it != wall_at.end())
        t.fail(t.has("name") ? *t.get("name") : e, "name",
               fmt::format("duplicate wall name {} (also at {})", show_str(w.name), it->second));
      for (const char* need : {"point", "normal"})
        if (!t.has(need)) t.missing(need, "a wall needs point = [x, y] and normal = [nx, ny]");
      std::tie(w.px, w.py) = t.vec2("point", {0, 0});
      std::tie(w.nx, w.ny) = t.vec2("normal", {0, 1});
      const double len = std::hypot(w.nx, w.ny);
      if (!(len > 0) || !std::isfinite(len))
        t.fail(*t.get("normal"), "normal", "expected a non-zero normal [nx, ny] (pointing towards the particles)");
      w.nx /= len;
      w.ny /= len;
      std::tie(w.vx, w.vy) = t.vec2("velocity", {0, 0});
      w.kn = t.positive("kn", mat.kn);
      w.encloses = t.boolean("encloses", true);
      if (w.encloses)
        for (std::size_t q = 0; q < s.particles.size(); ++q) {
          const auto& p = s.particles[q];
          const double dist = (p.x - w.px) * w.nx + (p.y - w.py) * w.ny;
          if (!(dist > 0))
            t.fail(*t.get("normal"), "normal",
                   fmt::format("wall {}: particle {} ({}) has its centre at ({}, {}), {} m {} the wall (the normal "
                               "[{}, {}] must point towards every particle centre); fix point or normal, or set "
                               "encloses = false",
                               show_str(w.name), p.id, origin[q].at, p.x, p.y, std::fabs(dist),
                               dist == 0 ? "on" : "behind", w.nx, w.ny));
        }
      wall_at[w.name] = t.at();
      s.walls.push_back(w);
      ++k;
    }
  }

  // bonds: listed pairs must exist and be within reach of a bond
  for (std::size_t q = 0; q < s.bond_pairs.size(); ++q) {
    const auto& k = s.bond_pairs[q];
    const std::string name = fmt::format("pairs[{}]", q);
    for (Gid g : {k.lo, k.hi})
      if (!index_of(g)) bond_tab->fail(*pair_at[q], name, fmt::format("no particle with id {}", g));
    if (s.specimen) continue;  // where the generated disks will be is not known yet
    const auto& a = s.particles[*index_of(k.lo)];
    const auto& b = s.particles[*index_of(k.hi)];
    const double gap = std::hypot(b.x - a.x, b.y - a.y) - a.r - b.r;
    if (gap >= bond.Rt / bond.knt)
      bond_tab->fail(*pair_at[q], name,
                     fmt::format("particles {} and {} are {:.6g} m apart, beyond the {:.6g} m a bond can stretch "
                                 "before it breaks (Rt/knt)",
                                 k.lo, k.hi, gap, bond.Rt / bond.knt));
  }

  // [run]
  const auto run = top.table("run");
  if (!run)
    throw SceneError(
        fmt::format("{}: run: missing table [run]; it needs steps or duration (and optionally dt or dt_factor)", path));
  {
    const auto& t = *run;
    std::tie(s.model.gx, s.model.gy) = t.vec2("gravity", {0, 0});
    double rmin = s.specimen ? specimen_rmin : s.particles[0].r, mmin = 0;
    for (const auto& p : s.particles) rmin = std::min(rmin, p.r);
    for (const auto& p : s.particles) {
      if (p.motion != Motion::Free) continue;
      const double m = mat.density * M_PI * p.r * p.r * mat.thickness;
      if (mmin == 0 || m < mmin) mmin = m;
    }
    if (mmin == 0) mmin = mat.density * M_PI * rmin * rmin * mat.thickness;
    double kn_max = mat.kn, ks_max = mat.ks, kw_max = 0;
    if (s.bonds_possible) {
      kn_max = std::max({kn_max, bond.knc, bond.knt});
      ks_max = std::max(ks_max, bond.ks);
    }
    for (const auto& w : s.walls) kw_max = std::max(kw_max, w.kn);
    s.critical = critical_step(mmin, kn_max, ks_max, kw_max, damp.normal_ratio, damp.shear_ratio);
    if (!(s.critical.dt > 0) || !std::isfinite(s.critical.dt))
      t.fail(t.value(), "dt",
             fmt::format("the critical time step {} s is not a positive finite number (lightest disk {} kg, "
                         "stiffest spring {} N/m)",
                         s.critical.dt, mmin, std::max({kn_max, ks_max, kw_max})));

    if (t.has("dt") && t.has("dt_factor"))
      t.fail(*t.get("dt"), "dt",
             fmt::format("give either dt or dt_factor, not both (dt_factor at {})", t.at(*t.get("dt_factor"))));
    s.dt_factor = t.in_range("dt_factor", s.dt_factor, 0.0, 1.0, true, false);
    if (t.has("dt")) {
      s.dt_given = true;
      s.model.dt = t.positive("dt", 0);
      if (s.model.dt > s.critical.dt && !allow_unstable_dt)
        t.fail(*t.get("dt"), "dt",
               fmt::format("dt = {:.6g} s is above the critical time step {:.6g} s ({}, lightest free disk "
                           "{:.4g} kg, stiffest spring {:.4g} N/m); use dt <= {:.6g} s or dt_factor (or "
                           "--allow-unstable-dt for a stability study)",
                           s.model.dt, s.critical.dt, s.critical.mode, mmin, std::max({kn_max, ks_max, kw_max}),
                           s.critical.dt));
    } else {
      s.model.dt = s.dt_factor * s.critical.dt;
    }
    if (t.has("steps") && t.has("duration"))
      t.fail(*t.get("duration"), "duration",
             fmt::format("give either steps or duration, not both (steps at {})", t.at(*t.get("steps"))));
    if (t.has("steps")) {
      s.steps = t.integer("steps", 0, 0, kMaxSteps);
    } else if (t.has("duration")) {
      const double dur = t.positive("duration", 0);
      const double n = std::ceil(dur / s.model.dt - 1e-9);
      if (!(n <= static_cast<double>(kMaxSteps)))
        t.fail(*t.get("duration"), "duration",
               fmt::format("duration {} s at dt = {:.6g} s is {:.4g} steps, more than the {} a run can take", dur,
                           s.model.dt, n, kMaxSteps));
      s.steps = static_cast<std::int64_t>(n);
    } else if (!top.has("stages")) {
      t.missing("steps", "give steps (a number of steps) or duration (s), or load [[stages]]");
    }
    if (top.has("stages") && (t.has("steps") || t.has("duration")))
      t.fail(*t.get(t.has("steps") ? "steps" : "duration"), t.has("steps") ? "steps" : "duration",
             "a scene with [[stages]] runs its stages; each stage sets its own length");
    // The skin does not follow the bonds' strength: a bond that can open wider than the default
    // skin (with a tenth to spare) is refused, unless the scene gives the skin itself.
    const double gap_max = s.bonds_possible ? std::max(bond.Rt, stage_rt_max) / bond.knt : 0.0;
    s.model.skin = t.positive("skin", 0.2 * rmin);
    if (!t.has("skin") && 1.1 * gap_max > s.model.skin) {
      const bool in_stage = stage_rt_max > bond.Rt && stage_rt_at;
      const std::string key = in_stage ? fmt::format("stages[{}].Rt", stage_rt_index) : "bond.Rt";
      const std::string where = in_stage                          ? src.at(*stage_rt_at)
                                : bond_tab && bond_tab->get("Rt") ? src.at(*bond_tab->get("Rt"))
                                                                  : path;
      throw SceneError(fmt::format(
          "{}: {}: a bond of Rt = {:.6g} N opens Rt/knt = {:.6g} m before it breaks, and the neighbour list's "
          "default skin, 0.2 r_min = {:.6g} m, is shorter than 1.1 Rt/knt = {:.6g} m, so an intact bond could "
          "leave the list; lower Rt, raise bond.knt, or give run.skin >= {:.6g} m (every pair closer than the "
          "skin is tracked: a longer skin costs time and memory)",
          where, key, gap_max * bond.knt, gap_max, s.model.skin, 1.1 * gap_max, 1.1 * gap_max));
    }
    if (s.model.skin < gap_max)
      t.fail(*t.get("skin"), "skin",
             fmt::format("the skin {:.6g} m is shorter than the longest a bond can stretch, Rt/knt = {:.6g} m",
                         s.model.skin, gap_max));
    const std::string frame = t.string("rebuild_frame", "box");
    if (frame != "box" && frame != "absolute")
      t.fail(*t.get("rebuild_frame"), "rebuild_frame",
             fmt::format("expected \"box\" or \"absolute\", got {}", show_str(frame)));
    s.rebuild_box = frame == "box";
  }

  // Global damping removes c dt of a disk's velocity a step: at c dt >= 1 it would reverse it.
  const auto too_much_global = [&](double c) {
    return fmt::format(
        "c dt = {:.3g} with dt = {:.6g} s: global damping needs c dt < 1 (c < {:.6g} 1/s), or it "
        "would reverse velocities instead of damping them",
        c * s.model.dt, s.model.dt, 1.0 / s.model.dt);
  };
  if (const auto d = top.table("damping"); d && s.model.damping.global_rate * s.model.dt >= 1.0)
    d->fail(*d->get("global"), "global", too_much_global(s.model.damping.global_rate));

  // [[stages]]
  const bool has_damping_local = top.has("damping") && top.table("damping")->has("local");
  if (const auto* arr = top.array("stages")) {
    // Servo and strain-controlled stages need the box of four walls (normals +x, -x, +y, -y).
    int box_walls = 0;
    for (const auto& w : s.walls)
      if ((std::fabs(w.nx) == 1.0 && w.ny == 0.0) || (w.nx == 0.0 && std::fabs(w.ny) == 1.0)) ++box_walls;
    std::size_t k = 0;
    double rt_so_far = bond.Rt;  // a bond stage without Rt keeps the strength in force
    for (const auto& e : *arr) {
      const Tab t(src, e, fmt::format("stages[{}]", k++));
      StageSpec g;
      g.where = t.at();
      if (!t.has("kind"))
        t.missing("kind", "give kind = \"consolidate\", \"bond\", \"isotropic\", \"biaxial\" or \"run\"");
      const std::string kind = t.string("kind", "");
      using K = StageSpec::Kind;
      const std::map<std::string, K> kinds = {{"consolidate", K::Consolidate},
                                              {"bond", K::Bond},
                                              {"isotropic", K::Isotropic},
                                              {"biaxial", K::Biaxial},
                                              {"run", K::Run}};
      const auto it = kinds.find(kind);
      if (it == kinds.end())
        t.fail(*t.get("kind"), "kind",
               fmt::format("expected \"consolidate\", \"bond\", \"isotropic\", \"biaxial\" or \"run\", got {}",
                           show_str(kind)));
      g.kind = it->second;
      g.name = t.string("name", kind);
      // Keys that belong to other kinds are refused, so a misplaced key is not silently ignored.
      const std::map<K, std::vector<std::string>> own = {
          {K::Consolidate, {"stress", "stress_x", "stress_y"}},
          {K::Bond, {"Rt", "Rs"}},
          {K::Isotropic, {"pressures"}},
          {K::Biaxial, {"confining", "strain_rate", "inertial", "axial_strain", "ramp_strain"}},
          {K::Run, {"steps"}}};
      for (const auto& [other, keys] : own)
        if (other != g.kind)
          for (const auto& key : keys)
            if (t.has(key)) t.fail(*t.get(key), key, fmt::format("not a key of a stage of kind {}", show_str(kind)));
      const bool servo = g.kind == K::Consolidate || g.kind == K::Isotropic || g.kind == K::Biaxial;
      if (!servo)
        for (const char* key :
             {"stress_tol", "unbalanced_tol", "balance_tol", "servo_gain", "max_wall_speed", "check_every"})
          if (t.has(key)) t.fail(*t.get(key), key, fmt::format("not a key of a stage of kind {}", show_str(kind)));
      // A biaxial stage ends at its strain, not at an equilibrium: balance_tol would do nothing. Its
      // stress_tol, unbalanced_tol and check_every say what quasi-static means for the stage.
      if (g.kind == K::Biaxial && t.has("balance_tol"))
        t.fail(*t.get("balance_tol"), "balance_tol",
               "not a key of a stage of kind \"biaxial\": it ends at its axial_strain, without an equilibrium "
               "check (balance_tol belongs to consolidate and isotropic stages)");
      if (g.kind == K::Biaxial) {
        // A shear's servo must follow the specimen as it dilates and as bonds fail: the full gain
        // (docs/scene-format.md, "Stress control").
        g.stress_tol = 0.02;
        g.servo_gain = 1.0;
      }
      if (servo && box_walls < 4)
        t.fail(e, "kind",
               fmt::format("a {} stage needs a box of four walls with normals +x, -x, +y and -y ([box] or [[walls]])",
                           kind));
      g.stress_tol = t.in_range("stress_tol", g.stress_tol, 0.0, 1.0, true, false);
      g.unbalanced_tol = t.in_range("unbalanced_tol", g.unbalanced_tol, 0.0, 1.0, true, false);
      g.balance_tol = t.in_range("balance_tol", g.balance_tol, 0.0, 1.0, true, false);
      g.servo_gain = t.in_range("servo_gain", g.servo_gain, 0.0, 1.0, true, false);
      g.max_wall_speed = t.non_negative("max_wall_speed", 0.0);
      g.check_every = t.integer("check_every", g.check_every, 1, kMaxSteps);
      g.max_steps = t.integer("max_steps", g.max_steps, 1, kMaxSteps);
      g.zero_strain = t.boolean("zero_strain", g.kind == K::Biaxial);
      // Quasi-static stages damp with Cundall's local damping: the scene's [damping] local if it
      // gives one, else 0.7; a run stage keeps the scene's damping.
      const double scene_alpha = s.model.damping.local_alpha;
      const double def_alpha = servo ? (has_damping_local ? scene_alpha : 0.7) : scene_alpha;
      g.local_damping = t.in_range("local_damping", def_alpha, 0.0, 1.0, false, true);
      g.global_damping = t.non_negative("global_damping", s.model.damping.global_rate);
      if (t.has("global_damping") && g.global_damping * s.model.dt >= 1.0)
        t.fail(*t.get("global_damping"), "global_damping", too_much_global(g.global_damping));
      g.friction = t.non_negative("friction", s.model.material.mu);
      g.rotation = t.boolean("rotation", true);
      {
        const std::string frame = t.string("damping_frame", g.kind == K::Biaxial ? "affine" : "absolute");
        if (frame != "affine" && frame != "absolute")
          t.fail(*t.get("damping_frame"), "damping_frame",
                 fmt::format("expected \"affine\" or \"absolute\", got {}", show_str(frame)));
        g.affine_damping = frame == "affine";
        if (g.affine_damping && box_walls < 4)
          t.fail(*t.get("damping_frame"), "damping_frame",
                 "\"affine\" measures velocities from the deformation of a box of four walls ([box] or [[walls]]), "
                 "which this scene lacks");
      }
      if (t.has("servo_walls") && !servo)
        t.fail(*t.get("servo_walls"), "servo_walls", fmt::format("not a key of a stage of kind {}", show_str(kind)));
      {
        const std::string walls = t.string("servo_walls", g.kind == K::Biaxial ? "pair" : "each");
        if (walls != "pair" && walls != "each")
          t.fail(*t.get("servo_walls"), "servo_walls",
                 fmt::format("expected \"pair\" or \"each\", got {}", show_str(walls)));
        g.paired_walls = walls == "pair";
      }
      switch (g.kind) {
        case K::Consolidate: {
          if (t.has("stress") && (t.has("stress_x") || t.has("stress_y")))
            t.fail(*t.get("stress"), "stress", "give stress (all walls) or stress_x and stress_y, not both");
          if (!t.has("stress") && !(t.has("stress_x") && t.has("stress_y")))
            t.missing("stress", "give the target stress (Pa) of all walls, or stress_x and stress_y");
          const double all = t.positive("stress", 0.0);
          g.stress_x = t.positive("stress_x", all);
          g.stress_y = t.positive("stress_y", all);
          break;
        }
        case K::Bond:
          g.Rt = t.positive("Rt", -1.0);
          g.Rs = t.positive("Rs", g.Rt > 0 ? 1.75 * g.Rt : -1.0);
          if (g.Rt < 0 && !(rt_so_far > 0))
            t.missing("Rt",
                      "a bond stage needs a tensile strength: give Rt here, in an earlier bond stage or in [bond]");
          if (g.Rt > 0) rt_so_far = g.Rt;
          break;
        case K::Isotropic: {
          const auto* ps = t.array("pressures");
          if (!ps || ps->empty()) t.missing("pressures", "give the target pressures in order, e.g. [25e3, 37.5e3]");
          for (const auto& v : *ps) {
            const double x = t.number(v, "pressures");
            if (!(x > 0)) t.fail(v, "pressures", fmt::format("expected positive pressures (Pa), got {}", x));
            g.pressures.push_back(x);
          }
          break;
        }
        case K::Biaxial:
          if (!t.has("confining")) t.missing("confining", "give the confining stress sigma_2 (Pa)");
          if (!t.has("axial_strain")) t.missing("axial_strain", "give the axial strain at which to stop, e.g. 0.16");
          if (t.has("strain_rate") == t.has("inertial"))
            t.fail(e, "strain_rate", "give exactly one of strain_rate (1/s) or inertial (the inertial number)");
          g.confining = t.positive("confining", 0.0);
          g.axial_strain = t.in_range("axial_strain", 0.0, 0.0, 0.9, true, false);
          g.strain_rate = t.positive("strain_rate", 0.0);
          g.inertial = t.in_range("inertial", 0.0, 0.0, 1.0, true, false);
          g.ramp_strain =
              t.in_range("ramp_strain", std::min(kRampStrain, 0.5 * g.axial_strain), 0.0, 1.0, false, false);
          if (g.ramp_strain >= g.axial_strain)
            t.fail(*t.get("ramp_strain"), "ramp_strain",
                   fmt::format("the ramp ({}) must end before the stage does (axial_strain = {})", g.ramp_strain,
                               g.axial_strain));
          break;
        case K::Run:
          if (!t.has("steps")) t.missing("steps", "give the number of steps to run");
          g.steps = t.integer("steps", 0, 1, kMaxSteps);
          break;
      }
      s.stages.push_back(g);
    }
  }

  // [output]
  if (auto t = top.table("output")) {
    s.output_every = t->integer("every", s.output_every, 1, kMaxSteps);
    s.trace_every = t->integer("trace_every", 0, 1, kMaxSteps);
    s.final_state = t->boolean("final_state", false);
    s.snapshot_every = t->integer("snapshot_every", 0, 0, kMaxSteps);
    s.snapshot_stage_end = t->boolean("snapshot_stage_end", false);
    if (const auto* arr = t->array("snapshot_strains")) {
      std::size_t k = 0;
      for (const auto& e : *arr) {
        const std::string name = fmt::format("snapshot_strains[{}]", k++);
        if (!(e.is_floating() || e.is_integer())) t->fail(e, name, "expected a number (axial strain)");
        const double v = t->number(e, name);
        if (!(v > 0 && v < 1)) t->fail(e, name, fmt::format("expected 0 < strain < 1, got {}", v));
        if (!s.snapshot_strains.empty() && v <= s.snapshot_strains.back()) t->fail(e, name, "strains must increase");
        s.snapshot_strains.push_back(v);
      }
    }
    if (const auto* arr = t->array("trace_particles")) {
      std::map<Gid, const toml::value*> seen;
      std::size_t k = 0;
      for (const auto& e : *arr) {
        const std::string name = fmt::format("trace_particles[{}]", k++);
        const Gid g = t->gid(e, name);
        if (!index_of(g)) t->fail(e, name, fmt::format("no particle with id {}", g));
        if (auto it = seen.find(g); it != seen.end())
          t->fail(e, name, fmt::format("particle {} is listed twice (also at {})", g, t->at(*it->second)));
        seen[g] = &e;
        s.trace_particles.push_back(g);
      }
    }
    if (const auto* arr = t->array("trace_pairs")) {
      std::map<PairKey, const toml::value*> seen;
      std::size_t k = 0;
      for (const auto& e : *arr) {
        const std::string name = fmt::format("trace_pairs[{}]", k++);
        const PairKey key = t->pair(e, name, "trace_pairs = [[1, 2]]");
        for (Gid g : {key.lo, key.hi})
          if (!index_of(g)) t->fail(e, name, fmt::format("no particle with id {}", g));
        if (auto it = seen.find(key); it != seen.end())
          t->fail(e, name,
                  fmt::format("the pair [{}, {}] is listed twice (also at {})", key.lo, key.hi, t->at(*it->second)));
        seen[key] = &e;
        s.trace_pairs.push_back(key);
      }
    }
  }
  if (s.trace_every == 0) s.trace_every = s.output_every;

  // [checkpoint]
  if (auto t = top.table("checkpoint")) {
    s.checkpoint.every = t->integer("every", 0, 0, kMaxSteps);
    s.checkpoint.seconds = t->non_negative("seconds", s.checkpoint.seconds);
    s.checkpoint.stage_end = t->boolean("stage_end", s.checkpoint.stage_end);
    s.checkpoint.keep = t->integer("keep", s.checkpoint.keep, 1, 1000000);
  }

  // [start]: the run begins where another run of the same preparation ended a stage.
  if (auto t = top.table("start")) {
    if (s.stages.empty())
      throw SceneError(
          fmt::format("{}: [start]: continues a programme of [[stages]], which this scene lacks", t->at()));
    if (!t->has("from"))
      t->missing("from", "give from = \"RUN_FOLDER\": the output folder of a run of the same preparation");
    if (!t->has("after")) t->missing("after", "give after = \"STAGE_NAME\": the stage whose end the run starts from");
    const std::string from = t->string("from", "");
    const std::string after = t->string("after", "");
    if (from.empty()) t->fail(*t->get("from"), "from", "expected the path of a run folder, got an empty string");
    std::vector<std::size_t> named;
    for (std::size_t k = 0; k < s.stages.size(); ++k)
      if (s.stages[k].name == after) named.push_back(k);
    if (named.empty())
      t->fail(*t->get("after"), "after", fmt::format("no stage of this scene is named {}", show_str(after)));
    if (named.size() > 1)
      t->fail(*t->get("after"), "after",
              fmt::format("{} stages are named {}: give the stage to start after a name of its own", named.size(),
                          show_str(after)));
    if (named.front() + 1 == s.stages.size())
      t->fail(*t->get("after"), "after",
              fmt::format("{} is the last stage: nothing would be left to run", show_str(after)));
    const std::filesystem::path p(from);
    s.start = StartSpec{(p.is_absolute() ? p : dir / p).lexically_normal().string(), named.front()};
  }

  // [parallel]
  if (auto t = top.table("parallel")) {
    s.parallel.repartition = t->boolean("repartition", s.parallel.repartition);
    s.parallel.imbalance = t->in_range("imbalance", s.parallel.imbalance, 1.0, 1e9, false, false);
    s.parallel.blocks_per_rank =
        static_cast<int>(t->integer("blocks_per_rank", s.parallel.blocks_per_rank, 1, std::int64_t{1} << 20));
    s.parallel.simd = t->boolean("simd", s.parallel.simd);
  }

  std::ostringstream os;
  os << root;
  s.resolved = os.str();
  return s;
}

namespace {
/// First differing key below `path` (dotted, arrays as [k]), or "".
std::string first_difference(const toml::value& a, const toml::value& b, const std::string& path) {
  if (a.is_table() && b.is_table()) {
    std::set<std::string> keys;
    for (const auto& [k, v] : a.as_table()) keys.insert(k);
    for (const auto& [k, v] : b.as_table()) keys.insert(k);
    for (const auto& k : keys) {
      const std::string sub = path.empty() ? k : path + "." + k;
      const bool ina = a.as_table().count(k) != 0, inb = b.as_table().count(k) != 0;
      if (ina != inb) return sub;
      if (auto d = first_difference(a.as_table().at(k), b.as_table().at(k), sub); !d.empty()) return d;
    }
    return "";
  }
  if (a.is_array() && b.is_array()) {
    const auto &x = a.as_array(), &y = b.as_array();
    for (std::size_t k = 0; k < std::max(x.size(), y.size()); ++k) {
      const std::string sub = fmt::format("{}[{}]", path, k);
      if (k >= x.size() || k >= y.size()) return sub;
      if (auto d = first_difference(x[k], y[k], sub); !d.empty()) return d;
    }
    return "";
  }
  return a == b ? "" : (path.empty() ? std::string("(top level)") : path);
}
}  // namespace

namespace {
/// Calls f(top-level key, first differing dotted key below it) for each top-level key of two
/// scenes whose values differ (or that only one has), in key order.
template <class F>
void for_each_difference(const toml::value& ta, const toml::value& tb, F&& f) {
  std::set<std::string> keys;
  for (const auto& [k, v] : ta.as_table()) keys.insert(k);
  for (const auto& [k, v] : tb.as_table()) keys.insert(k);
  for (const auto& k : keys) {
    const bool ina = ta.as_table().count(k) != 0, inb = tb.as_table().count(k) != 0;
    const std::string d = ina != inb ? k : first_difference(ta.as_table().at(k), tb.as_table().at(k), k);
    if (!d.empty()) f(k, d);
  }
}
}  // namespace

std::string prefix_difference(const std::string& source, const std::string& target, std::size_t stages) {
  std::istringstream sa(source), sb(target);
  toml::value ta = toml::parse(sa, "source scene"), tb = toml::parse(sb, "scene");
  for (toml::value* v : {&ta, &tb}) {
    auto& t = v->as_table();
    for (const char* k : {"start", "checkpoint", "parallel"}) t.erase(k);
    if (t.count("output") && t.at("output").is_table()) t.at("output").as_table().erase("snapshot_strains");
    if (t.count("stages") && t.at("stages").is_array()) {
      auto& a = t.at("stages").as_array();
      if (a.size() > stages) a.erase(a.begin() + static_cast<std::ptrdiff_t>(stages), a.end());
    }
  }
  std::string first;
  for_each_difference(ta, tb, [&](const std::string&, const std::string& d) {
    if (first.empty()) first = d;
  });
  return first;
}

SceneChange compare_scenes(const std::string& a, const std::string& b) {
  std::istringstream sa(a), sb(b);
  const toml::value ta = toml::parse(sa, "checkpoint scene"), tb = toml::parse(sb, "scene");
  SceneChange c;
  const std::set<std::string> safe = {"output", "checkpoint", "parallel"};
  for_each_difference(ta, tb, [&](const std::string& k, const std::string& d) {
    auto& slot = safe.count(k) ? c.safe : c.unsafe;
    if (slot.empty()) slot = d;
  });
  return c;
}

std::string describe(const Scene& s) {
  const auto& m = s.model;
  std::string o;
  auto line = [&](const std::string& t) { o += t + "\n"; };
  line(fmt::format("scene            {}", s.path));
  line(fmt::format("particles        {}", s.particle_count()));
  if (s.specimen) {
    const auto& g = *s.specimen;
    const double w = s.walls[3].px, h = s.walls[1].py;
    if (g.method == SpecimenMethod::Expansion)
      line(
          fmt::format("specimen         radius expansion: {} disks, d {}-{} m, e {}, placed at area fraction {}, "
                      "seed {}, box {:.6g} x {:.6g} m",
                      g.count, g.d_min, g.d_max, g.void_ratio, g.start_fraction, g.seed, w, h));
    else
      line(
          fmt::format("specimen         undercompaction: {} disks, d {}-{} m, e {}, {} layers, U1 {}, seed {}, "
                      "box {:.6g} x {:.6g} m",
                      g.count, g.d_min, g.d_max, g.void_ratio, g.layers, g.undercompaction, g.seed, w, h));
  }
  std::vector<std::string> names;
  for (const auto& w : s.walls) names.push_back(w.name);
  line(fmt::format("walls            {}{}", s.walls.size(),
                   names.empty() ? "" : fmt::format(" ({})", fmt::join(names, ", "))));
  line(fmt::format("material         density {} kg/m^3, thickness {} m, kn {:.4g} N/m, ks {:.4g} N/m, mu {}",
                   m.material.density, m.material.thickness, m.material.kn, m.material.ks, m.material.mu));
  if (s.bonds_possible)
    line(fmt::format("bond             knc {:.4g} N/m, knt {:.4g} N/m, ks {:.4g} N/m, Rt {:.6g} N, Rs {:.6g} N, n {}",
                     m.bond.knc, m.bond.knt, m.bond.ks, m.bond.Rt, m.bond.Rs, m.bond.n));
  else
    line("bond             none");
  if (s.bonds_possible)
    line(fmt::format("bonds to form    {} listed{}", s.bond_pairs.size(),
                     s.bond_all_contacts ? ", plus every initial contact" : ""));
  line(fmt::format("damping          local {}, global {} 1/s, normal {}, shear {}, clip_normal {}",
                   m.damping.local_alpha, m.damping.global_rate, m.damping.normal_ratio, m.damping.shear_ratio,
                   m.damping.clip_normal));
  line(fmt::format("gravity          [{}, {}] m/s^2", m.gx, m.gy));
  line(fmt::format("critical dt      {:.6g} s ({})", s.critical.dt, s.critical.mode));
  line(fmt::format("dt               {:.6g} s ({})", m.dt,
                   s.dt_given ? fmt::format("given, {:.3f} of critical", m.dt / s.critical.dt)
                              : fmt::format("dt_factor {}", s.dt_factor)));
  if (s.stages.empty()) {
    line(fmt::format("steps            {} ({:.6g} s)", s.steps, static_cast<double>(s.steps) * m.dt));
  } else {
    static const char* kinds[] = {"consolidate", "bond", "isotropic", "biaxial", "run"};
    for (std::size_t k = 0; k < s.stages.size(); ++k) {
      const auto& g = s.stages[k];
      std::string what;
      switch (g.kind) {
        case StageSpec::Kind::Consolidate:
          what = fmt::format("walls to {} Pa (x) and {} Pa (y)", g.stress_x, g.stress_y);
          break;
        case StageSpec::Kind::Bond:
          what = g.Rt > 0 ? fmt::format("every contact, Rt {} N, Rs {} N", g.Rt, g.Rs) : "every contact";
          break;
        case StageSpec::Kind::Isotropic:
          what = fmt::format("pressures {} Pa", fmt::join(g.pressures, ", "));
          break;
        case StageSpec::Kind::Biaxial:
          what = fmt::format("sigma_2 {} Pa, {} to axial strain {}", g.confining,
                             g.strain_rate > 0 ? fmt::format("strain rate {} 1/s", g.strain_rate)
                                               : fmt::format("inertial number {}", g.inertial),
                             g.axial_strain);
          if (g.ramp_strain > 0) what += fmt::format(", speed ramped up over axial strain {}", g.ramp_strain);
          break;
        case StageSpec::Kind::Run:
          what = fmt::format("{} steps", g.steps);
          break;
      }
      line(fmt::format("stage {:<10} {} '{}': {}", k + 1, kinds[static_cast<int>(g.kind)], g.name, what));
    }
  }
  line(fmt::format("skin             {:.6g} m", m.skin));
  line(fmt::format("rebuild frame    {}", s.rebuild_box ? "box" : "absolute"));
  line(fmt::format("simd             {}", !s.parallel.simd           ? "off: one contact and one disk at a time"
                                          : Engine::simd_available() ? "eight contacts and eight disks at a time"
                                                                     : "none in this build (no AVX-512)"));
  line(fmt::format("output           every {} steps; traces of {} particles, {} pairs every {} steps{}", s.output_every,
                   s.trace_particles.size(), s.trace_pairs.size(), s.trace_every,
                   s.final_state ? "; final state" : ""));
  line(fmt::format("parallel         repartition {}, imbalance {}, blocks_per_rank {}", s.parallel.repartition,
                   s.parallel.imbalance, s.parallel.blocks_per_rank));
  return o;
}

}  // namespace bdem
