#include "io/scene.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <toml.hpp>
#include <unordered_map>

namespace bdem {
namespace {

std::string where(const toml::value& v) {
  const auto loc = v.location();
  return fmt::format("{}:{}", loc.file_name(), loc.line());
}

/// Reads one TOML table, remembering which keys were used so that unknown keys are refused.
class Tab {
 public:
  Tab(const toml::value& v, std::string path) : v_(&v), path_(std::move(path)) {}

  [[nodiscard]] std::string key(const std::string& k) const { return path_.empty() ? k : path_ + "." + k; }
  [[nodiscard]] const toml::value& value() const { return *v_; }

  [[noreturn]] void fail(const toml::value& at, const std::string& k, const std::string& msg) const {
    throw SceneError(fmt::format("{}: {}: {}", where(at), key(k), msg));
  }
  [[noreturn]] void fail_here(const std::string& msg) const {
    throw SceneError(fmt::format("{}: {}: {}", where(*v_), path_.empty() ? "(top level)" : path_, msg));
  }

  const toml::value* get(const std::string& k) {
    used_.insert(k);
    const auto& t = v_->as_table();
    auto it = t.find(k);
    return it == t.end() ? nullptr : &it->second;
  }
  bool has(const std::string& k) const { return v_->as_table().count(k) != 0; }

  double number(const toml::value& x, const std::string& k) const {
    double d = 0;
    if (x.is_integer())
      d = static_cast<double>(x.as_integer());
    else if (x.is_floating())
      d = x.as_floating();
    else
      fail(x, k, fmt::format("expected a number, got {}", type_name(x)));
    if (!std::isfinite(d)) fail(x, k, "expected a finite number, got " + fmt::format("{}", d));
    return d;
  }
  double number(const std::string& k, double def) {
    const auto* x = get(k);
    return x ? number(*x, k) : def;
  }
  double positive(const std::string& k, double def) {
    const auto* x = get(k);
    if (!x) return def;
    const double d = number(*x, k);
    if (!(d > 0)) fail(*x, k, fmt::format("expected a positive number, got {}", d));
    return d;
  }
  double in_range(const std::string& k, double def, double lo, double hi, bool hi_open) {
    const auto* x = get(k);
    if (!x) return def;
    const double d = number(*x, k);
    if (d < lo || d > hi || (hi_open && d == hi))
      fail(*x, k, fmt::format("expected a number in [{}, {}{}, got {}", lo, hi, hi_open ? ")" : "]", d));
    return d;
  }
  std::int64_t integer(const std::string& k, std::int64_t def, std::int64_t min) {
    const auto* x = get(k);
    if (!x) return def;
    if (!x->is_integer()) fail(*x, k, fmt::format("expected an integer, got {}", type_name(*x)));
    const auto i = x->as_integer();
    if (i < min) fail(*x, k, fmt::format("expected an integer >= {}, got {}", min, i));
    return i;
  }
  bool boolean(const std::string& k, bool def) {
    const auto* x = get(k);
    if (!x) return def;
    if (!x->is_boolean()) fail(*x, k, fmt::format("expected true or false, got {}", type_name(*x)));
    return x->as_boolean();
  }
  std::string string(const std::string& k, const std::string& def) {
    const auto* x = get(k);
    if (!x) return def;
    if (!x->is_string()) fail(*x, k, fmt::format("expected a string, got {}", type_name(*x)));
    return x->as_string().str;
  }
  std::pair<double, double> vec2(const std::string& k, std::pair<double, double> def) {
    const auto* x = get(k);
    if (!x) return def;
    if (!x->is_array() || x->as_array().size() != 2) fail(*x, k, "expected an array of two numbers [x, y]");
    return {number(x->as_array()[0], k), number(x->as_array()[1], k)};
  }
  Gid gid(const toml::value& x, const std::string& k) const {
    if (!x.is_integer()) fail(x, k, fmt::format("expected an integer particle id, got {}", type_name(x)));
    if (x.as_integer() < 0) fail(x, k, fmt::format("expected a particle id >= 0, got {}", x.as_integer()));
    return static_cast<Gid>(x.as_integer());
  }
  /// Sub-table; an empty one if absent.
  std::optional<Tab> table(const std::string& k) {
    const auto* x = get(k);
    if (!x) return std::nullopt;
    if (!x->is_table()) fail(*x, k, fmt::format("expected a table, got {}", type_name(*x)));
    return Tab(*x, key(k));
  }
  const toml::array* array(const std::string& k) {
    const auto* x = get(k);
    if (!x) return nullptr;
    if (!x->is_array()) fail(*x, k, fmt::format("expected an array, got {}", type_name(*x)));
    return &x->as_array();
  }
  const toml::value* raw(const std::string& k) { return get(k); }

  /// Refuses keys that were never asked for.
  void finish(const std::map<std::string, std::string>& hints = {}) const {
    for (const auto& [k, val] : v_->as_table()) {
      if (used_.count(k)) continue;
      auto h = hints.find(k);
      if (h != hints.end()) fail(val, k, h->second);
      std::vector<std::string> known(used_.begin(), used_.end());
      fail(val, k, fmt::format("unknown key (known here: {})", fmt::join(known, ", ")));
    }
  }

  static std::string type_name(const toml::value& x) {
    switch (x.type()) {
      case toml::value_t::boolean:
        return "a boolean";
      case toml::value_t::integer:
        return "an integer";
      case toml::value_t::floating:
        return "a float";
      case toml::value_t::string:
        return "a string";
      case toml::value_t::array:
        return "an array";
      case toml::value_t::table:
        return "a table";
      default:
        return "a date or time";
    }
  }

 private:
  const toml::value* v_;
  std::string path_;
  std::set<std::string> used_;
};

/// "a.b.c=value" into the root table.
void apply_override(toml::value& root, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw SceneError(fmt::format("--set {}: expected key=value, e.g. --set run.steps=1000", assignment));
  const std::string path = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  toml::value parsed;
  try {
    std::istringstream ss("v = " + text);
    parsed = toml::parse(ss, "--set " + path).as_table().at("v");
  } catch (const std::exception&) {
    std::istringstream ss("v = \"" + text + "\"");
    parsed = toml::parse(ss, "--set " + path).as_table().at("v");
  }
  toml::value* cur = &root;
  std::size_t start = 0;
  while (true) {
    const auto dot = path.find('.', start);
    const std::string part = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (part.empty()) throw SceneError(fmt::format("--set {}: empty key component", path));
    if (!cur->is_table()) throw SceneError(fmt::format("--set {}: '{}' is not a table", path, part));
    auto& t = cur->as_table();
    if (dot == std::string::npos) {
      t[part] = parsed;
      return;
    }
    if (!t.count(part)) t[part] = toml::table{};
    cur = &t[part];
    start = dot + 1;
  }
}

void read_particle_csv(const std::string& file, const std::string& from, std::vector<ParticleSpec>& out) {
  std::ifstream in(file);
  if (!in) throw SceneError(fmt::format("{}: packing.file: cannot open '{}'", from, file));
  std::string line;
  std::vector<std::string> cols;
  std::size_t lineno = 0;
  auto split = [](const std::string& s) {
    std::vector<std::string> v;
    std::stringstream ss(s);
    std::string c;
    while (std::getline(ss, c, ',')) {
      c.erase(0, c.find_first_not_of(" \t\r"));
      c.erase(c.find_last_not_of(" \t\r") + 1);
      v.push_back(c);
    }
    return v;
  };
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line[0] == '#') continue;
    cols = split(line);
    break;
  }
  std::unordered_map<std::string, std::size_t> col;
  for (std::size_t k = 0; k < cols.size(); ++k) col[cols[k]] = k;
  for (const char* need : {"id", "x", "y", "r"})
    if (!col.count(need))
      throw SceneError(fmt::format("{}:{}: header: missing column '{}' (need id,x,y,r; optional vx,vy,omega,fixed)",
                                   file, lineno, need));
  for (const auto& c : cols)
    if (c != "id" && c != "x" && c != "y" && c != "r" && c != "vx" && c != "vy" && c != "omega" && c != "fixed")
      throw SceneError(fmt::format("{}:{}: header: unknown column '{}'", file, lineno, c));
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line[0] == '#') continue;
    const auto f = split(line);
    if (f.size() != cols.size())
      throw SceneError(fmt::format("{}:{}: expected {} fields, got {}", file, lineno, cols.size(), f.size()));
    auto num = [&](const char* name, double def) {
      auto it = col.find(name);
      if (it == col.end()) return def;
      const std::string& s = f[it->second];
      char* end = nullptr;
      const double d = std::strtod(s.c_str(), &end);
      if (s.empty() || *end != '\0' || !std::isfinite(d))
        throw SceneError(fmt::format("{}:{}: column {}: expected a finite number, got '{}'", file, lineno, name, s));
      return d;
    };
    ParticleSpec p;
    const std::string& ids = f[col["id"]];
    char* end = nullptr;
    const long long idv = std::strtoll(ids.c_str(), &end, 10);
    if (ids.empty() || *end != '\0' || idv < 0)
      throw SceneError(fmt::format("{}:{}: column id: expected an integer >= 0, got '{}'", file, lineno, ids));
    p.id = static_cast<Gid>(idv);
    p.x = num("x", 0);
    p.y = num("y", 0);
    p.r = num("r", 0);
    if (!(p.r > 0))
      throw SceneError(fmt::format("{}:{}: column r: expected a positive radius, got {}", file, lineno, p.r));
    p.vx = num("vx", 0);
    p.vy = num("vy", 0);
    p.w = num("omega", 0);
    if (num("fixed", 0) != 0) p.motion = Motion::Prescribed;
    out.push_back(p);
  }
}

}  // namespace

Scene load_scene(const std::string& path, const std::vector<std::string>& overrides) {
  toml::value root;
  {
    std::ifstream probe(path);
    if (!probe) throw SceneError(fmt::format("{}: cannot open the scene file", path));
  }
  try {
    root = toml::parse(path);
  } catch (const toml::syntax_error& e) {
    std::string what = e.what();
    auto nl = what.find('\n');
    std::string first = what.substr(0, nl);
    const auto colon = first.find(": ");
    if (first.rfind("[error]", 0) == 0 && colon != std::string::npos) first = first.substr(colon + 2);
    throw SceneError(fmt::format("{}:{}: TOML syntax: {}", path, e.location().line(), first));
  } catch (const std::exception& e) {
    throw SceneError(fmt::format("{}: {}", path, e.what()));
  }
  for (const auto& o : overrides) apply_override(root, o);

  Scene s;
  s.path = path;
  {
    std::ostringstream os;
    os << root;
    s.resolved = os.str();
  }
  Tab top(root, "");
  const std::string dir = [&] {
    const auto slash = path.find_last_of('/');
    return slash == std::string::npos ? std::string(".") : path.substr(0, slash);
  }();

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
      t->fail(*t->raw("stiffness_set"), "stiffness_set",
              fmt::format("expected \"rod\" or \"rod_per_length\", got \"{}\"", set));
    }
    mat.density = t->positive("density", mat.density);
    mat.thickness = t->positive("thickness", mat.thickness);
    mat.kn = t->positive("kn", mat.kn);
    mat.ks = t->positive("ks", mat.ks);
    mat.mu = t->in_range("mu", mat.mu, 0.0, 1e3, false);
    t->finish();
  }

  // [bond]
  double rs_given = -1;
  if (auto t = top.table("bond")) {
    bond.knc = t->positive("knc", bond.knc);
    bond.knt = t->positive("knt", bond.knt);
    bond.ks = t->positive("ks", bond.ks);
    bond.Rt = t->in_range("Rt", 0.0, 0.0, 1e300, false);
    rs_given = t->in_range("Rs", -1.0, 0.0, 1e300, false);
    if (t->has("Rs") && rs_given < 0) rs_given = 0;
    bond.n = t->in_range("n", bond.n, 0.0, 1.0, false);
    if (bond.n == 0.0) t->fail(*t->raw("n"), "n", "expected 0 < n <= 1");
    s.bond_all_contacts = t->boolean("all_contacts", false);
    if (const auto* arr = t->array("pairs")) {
      for (const auto& e : *arr) {
        if (!e.is_array() || e.as_array().size() != 2)
          t->fail(e, "pairs", "expected pairs of particle ids, e.g. pairs = [[1, 2], [2, 3]]");
        const Gid a = t->gid(e.as_array()[0], "pairs"), b = t->gid(e.as_array()[1], "pairs");
        if (a == b) t->fail(e, "pairs", fmt::format("a particle cannot be bonded to itself (id {})", a));
        s.bond_pairs.push_back(PairKey::of(a, b));
      }
    }
    s.bonds_possible = s.bond_all_contacts || !s.bond_pairs.empty();
    if (s.bonds_possible && !(bond.Rt > 0))
      t->fail(t->value(), "Rt", "bonds are requested, so a tensile strength Rt > 0 (N) is needed");
    bond.Rs = rs_given >= 0 ? rs_given : 1.75 * bond.Rt;
    if (s.bonds_possible && !(bond.Rs > 0)) t->fail(t->value(), "Rs", "bonds need a shear strength Rs > 0 (N)");
    t->finish();
  }

  // [damping]
  auto& damp = s.model.damping;
  if (auto t = top.table("damping")) {
    damp.local_alpha = t->in_range("local", 0.0, 0.0, 1.0, true);
    damp.normal_ratio = t->in_range("normal", 0.0, 0.0, 1.0, true);
    damp.shear_ratio = t->in_range("shear", 0.0, 0.0, 1.0, true);
    damp.clip_normal = t->boolean("clip_normal", true);
    t->finish();
  }

  // particles
  if (const auto* arr = top.array("particles")) {
    std::size_t k = 0;
    for (const auto& e : *arr) {
      const std::string name = fmt::format("particles[{}]", k++);
      if (!e.is_table()) top.fail(e, "particles", "expected a table {id = ..., x = ..., y = ..., r = ...}");
      Tab t(e, name);
      ParticleSpec p;
      const auto* idv = t.raw("id");
      if (!idv) t.fail_here("missing key 'id'");
      p.id = t.gid(*idv, "id");
      for (const char* need : {"x", "y", "r"})
        if (!t.has(need)) t.fail_here(fmt::format("missing key '{}'", need));
      p.x = t.number("x", 0);
      p.y = t.number("y", 0);
      p.r = t.positive("r", 0);
      p.vx = t.number("vx", 0);
      p.vy = t.number("vy", 0);
      p.w = t.number("omega", 0);
      const std::string motion = t.string("motion", "free");
      if (motion == "fixed") {
        if (t.has("vx") || t.has("vy") || t.has("omega"))
          t.fail(t.value(), "motion", "a fixed particle cannot have a velocity; use motion = \"prescribed\"");
        p.motion = Motion::Prescribed;
      } else if (motion == "prescribed") {
        p.motion = Motion::Prescribed;
      } else if (motion != "free") {
        t.fail(*t.raw("motion"), "motion",
               fmt::format("expected \"free\", \"fixed\" or \"prescribed\", got \"{}\"", motion));
      }
      t.finish();
      s.particles.push_back(p);
    }
  }
  if (auto t = top.table("packing")) {
    const std::string file = t->string("file", "");
    if (file.empty()) t->fail_here("expected file = \"particles.csv\"");
    const std::string full = file[0] == '/' ? file : dir + "/" + file;
    read_particle_csv(full, where(t->value()), s.particles);
    t->finish();
  }
  if (s.particles.empty()) top.fail_here("the scene has no particles: give particles = [...] or [packing] file");
  {
    std::vector<std::pair<Gid, std::size_t>> ids;
    ids.reserve(s.particles.size());
    for (std::size_t k = 0; k < s.particles.size(); ++k) ids.emplace_back(s.particles[k].id, k);
    std::sort(ids.begin(), ids.end());
    for (std::size_t k = 1; k < ids.size(); ++k)
      if (ids[k].first == ids[k - 1].first)
        throw SceneError(fmt::format("{}: particles: duplicate id {} (entries {} and {})", path, ids[k].first,
                                     ids[k - 1].second, ids[k].second));
  }
  std::unordered_map<Gid, std::size_t> index;
  for (std::size_t k = 0; k < s.particles.size(); ++k) index[s.particles[k].id] = k;

  // walls: [[walls]] and the [box] shortcut
  auto add_wall = [&](const toml::value& at, WallSpec w) {
    const double len = std::hypot(w.nx, w.ny);
    if (!(len > 0)) throw SceneError(fmt::format("{}: wall '{}': normal must be non-zero", where(at), w.name));
    w.nx /= len;
    w.ny /= len;
    for (const auto& o : s.walls)
      if (o.name == w.name) throw SceneError(fmt::format("{}: wall '{}': duplicate name", where(at), w.name));
    if (w.encloses)
      for (const auto& p : s.particles)
        if ((p.x - w.px) * w.nx + (p.y - w.py) * w.ny <= 0)
          throw SceneError(
              fmt::format("{}: wall '{}': particle {} at ({}, {}) is outside it (the normal [{}, {}] "
                          "points to the inside); move it or set encloses = false",
                          where(at), w.name, p.id, p.x, p.y, w.nx, w.ny));
    s.walls.push_back(w);
  };
  if (auto t = top.table("box")) {
    const double x0 = t->number("xmin", 0), x1 = t->number("xmax", 0);
    const double y0 = t->number("ymin", 0), y1 = t->number("ymax", 0);
    for (const char* need : {"xmin", "xmax", "ymin", "ymax"})
      if (!t->has(need)) t->fail_here(fmt::format("missing key '{}'", need));
    if (!(x1 > x0) || !(y1 > y0)) t->fail_here("expected xmin < xmax and ymin < ymax");
    const double kw = t->positive("kn", mat.kn);
    t->finish();
    add_wall(t->value(), {"bottom", x0, y0, 0, 1, 0, 0, kw, true});
    add_wall(t->value(), {"top", x0, y1, 0, -1, 0, 0, kw, true});
    add_wall(t->value(), {"left", x0, y0, 1, 0, 0, 0, kw, true});
    add_wall(t->value(), {"right", x1, y0, -1, 0, 0, 0, kw, true});
  }
  if (const auto* arr = top.array("walls")) {
    std::size_t k = 0;
    for (const auto& e : *arr) {
      const std::string name = fmt::format("walls[{}]", k);
      if (!e.is_table()) top.fail(e, "walls", "expected a table {name, point, normal}");
      Tab t(e, name);
      WallSpec w;
      w.name = t.string("name", fmt::format("wall{}", k));
      for (const char* need : {"point", "normal"})
        if (!t.has(need)) t.fail_here(fmt::format("missing key '{}'", need));
      std::tie(w.px, w.py) = t.vec2("point", {0, 0});
      std::tie(w.nx, w.ny) = t.vec2("normal", {0, 1});
      std::tie(w.vx, w.vy) = t.vec2("velocity", {0, 0});
      w.kn = t.positive("kn", mat.kn);
      w.encloses = t.boolean("encloses", true);
      t.finish();
      add_wall(e, w);
      ++k;
    }
  }

  // bonds: listed pairs must exist and be within reach of a bond
  for (const auto& k : s.bond_pairs) {
    for (Gid g : {k.lo, k.hi})
      if (!index.count(g)) throw SceneError(fmt::format("{}: bond.pairs: no particle with id {}", path, g));
    const auto& a = s.particles[index[k.lo]];
    const auto& b = s.particles[index[k.hi]];
    const double gap = std::hypot(b.x - a.x, b.y - a.y) - a.r - b.r;
    if (gap >= bond.Rt / bond.knt)
      throw SceneError(
          fmt::format("{}: bond.pairs: particles {} and {} are {:.6g} m apart, beyond the {:.6g} m a bond "
                      "can stretch (Rt/knt)",
                      path, k.lo, k.hi, gap, bond.Rt / bond.knt));
  }

  // [run]
  auto run = top.table("run");
  if (!run) top.fail_here("missing table [run] (steps or duration, dt or dt_factor)");
  {
    auto& t = *run;
    std::tie(s.model.gx, s.model.gy) = t.vec2("gravity", {0, 0});
    double rmin = s.particles[0].r, mmin = 0;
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
    s.critical = critical_step(mmin, kn_max, ks_max, kw_max);
    // A normal dashpot of ratio beta lowers the limit by sqrt(1 + beta^2) - beta.
    if (damp.normal_ratio > 0 && s.critical.mode.rfind("normal", 0) == 0)
      s.critical.dt *= std::sqrt(1 + damp.normal_ratio * damp.normal_ratio) - damp.normal_ratio;

    const bool has_dt = t.has("dt"), has_factor = t.has("dt_factor");
    if (has_dt && has_factor) t.fail(*t.raw("dt"), "dt", "give either dt or dt_factor, not both");
    s.dt_factor = t.in_range("dt_factor", s.dt_factor, 0.0, 1.0, false);
    if (s.dt_factor == 0) t.fail(*t.raw("dt_factor"), "dt_factor", "expected 0 < dt_factor <= 1");
    if (has_dt) {
      s.dt_given = true;
      s.model.dt = t.positive("dt", 0);
      if (s.model.dt > s.critical.dt)
        t.fail(*t.raw("dt"), "dt",
               fmt::format("dt = {:.6g} s is above the critical time step {:.6g} s ({} mode, lightest disk "
                           "{:.4g} kg, stiffest spring {:.4g} N/m); use dt <= {:.6g} s or dt_factor",
                           s.model.dt, s.critical.dt, s.critical.mode, mmin, std::max(kn_max, ks_max), s.critical.dt));
    } else {
      s.model.dt = s.dt_factor * s.critical.dt;
    }
    const bool has_steps = t.has("steps"), has_dur = t.has("duration");
    if (has_steps == has_dur) t.fail_here("give exactly one of steps or duration");
    if (has_steps) {
      s.steps = t.integer("steps", 0, 0);
    } else {
      const double dur = t.positive("duration", 0);
      s.steps = static_cast<std::int64_t>(std::ceil(dur / s.model.dt - 1e-9));
    }
    const double gap_max = s.bonds_possible ? bond.Rt / bond.knt : 0.0;
    const double skin_def = std::max(0.2 * rmin, 1.1 * gap_max);
    s.model.skin = t.positive("skin", skin_def);
    if (s.model.skin < gap_max)
      t.fail(*t.raw("skin"), "skin",
             fmt::format("the skin {:.6g} m is shorter than the longest a bond can stretch, Rt/knt = {:.6g} m",
                         s.model.skin, gap_max));
    t.finish();
  }

  // [output]
  if (auto t = top.table("output")) {
    s.output_every = t->integer("every", s.output_every, 1);
    s.trace_every = t->integer("trace_every", 0, 1);
    if (const auto* arr = t->array("trace_particles"))
      for (const auto& e : *arr) {
        const Gid g = t->gid(e, "trace_particles");
        if (!index.count(g)) t->fail(e, "trace_particles", fmt::format("no particle with id {}", g));
        s.trace_particles.push_back(g);
      }
    if (const auto* arr = t->array("trace_pairs"))
      for (const auto& e : *arr) {
        if (!e.is_array() || e.as_array().size() != 2)
          t->fail(e, "trace_pairs", "expected pairs of particle ids, e.g. [[1, 2]]");
        const Gid a = t->gid(e.as_array()[0], "trace_pairs"), b = t->gid(e.as_array()[1], "trace_pairs");
        for (Gid g : {a, b})
          if (!index.count(g)) t->fail(e, "trace_pairs", fmt::format("no particle with id {}", g));
        if (a == b) t->fail(e, "trace_pairs", "a pair needs two different ids");
        s.trace_pairs.push_back(PairKey::of(a, b));
      }
    t->finish();
  }
  if (s.trace_every == 0) s.trace_every = s.output_every;

  top.finish({{"stages", "load stages are not available in this version of bdem"},
              {"specimen", "generated specimens are not available in this version of bdem"}});
  return s;
}

std::string describe(const Scene& s) {
  const auto& m = s.model;
  std::string o;
  auto line = [&](const std::string& t) { o += t + "\n"; };
  line(fmt::format("scene            {}", s.path));
  line(fmt::format("particles        {}", s.particles.size()));
  line(fmt::format("walls            {}", s.walls.size()));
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
  line(fmt::format("damping          local {}, normal {}, shear {}, clip_normal {}", m.damping.local_alpha,
                   m.damping.normal_ratio, m.damping.shear_ratio, m.damping.clip_normal));
  line(fmt::format("gravity          [{}, {}] m/s^2", m.gx, m.gy));
  line(fmt::format("critical dt      {:.6g} s ({})", s.critical.dt, s.critical.mode));
  line(fmt::format("dt               {:.6g} s ({})", m.dt,
                   s.dt_given ? fmt::format("given, {:.3f} of critical", m.dt / s.critical.dt)
                              : fmt::format("dt_factor {}", s.dt_factor)));
  line(fmt::format("steps            {} ({:.6g} s)", s.steps, static_cast<double>(s.steps) * m.dt));
  line(fmt::format("skin             {:.6g} m", m.skin));
  line(fmt::format("output           every {} steps; traces of {} particles, {} pairs every {} steps", s.output_every,
                   s.trace_particles.size(), s.trace_pairs.size(), s.trace_every));
  return o;
}

}  // namespace bdem
