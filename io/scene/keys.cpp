// The registry of the scene format's tables, the unknown-key check, and what the docs test reads.
#include "io/scene/keys.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <tuple>

#include "io/scene.hpp"
#include "io/scene/loader.hpp"

namespace bdem::scene_io {

const KeyInfo* TableInfo::find(const std::string& key) const {
  for (const auto& k : keys)
    if (k.name == key) return &k;
  return nullptr;
}

std::string value_text(const Value& v) {
  struct Text {
    std::string operator()(double x) const { return fmt::format("{}", x); }
    std::string operator()(std::int64_t x) const { return fmt::format("{}", x); }
    std::string operator()(bool x) const { return x ? "true" : "false"; }
    std::string operator()(const std::string& x) const { return "\"" + x + "\""; }
    std::string operator()(const std::pair<double, double>& x) const {
      return fmt::format("[{}, {}]", x.first, x.second);
    }
  };
  return std::visit(Text{}, v);
}

std::string quoted_alternatives(const std::vector<std::string>& words) {
  std::string o;
  for (std::size_t k = 0; k < words.size(); ++k) {
    if (k > 0) o += k + 1 == words.size() ? " or " : ", ";
    o += "\"" + words[k] + "\"";
  }
  return o;
}

Value read_number(const Tab& t, const std::string& key, const NumberRange& range) {
  switch (range.bound) {
    case NumberRange::Bound::Positive:
      return t.positive(key, 0);
    case NumberRange::Bound::NonNegative:
      return t.non_negative(key, 0);
    case NumberRange::Bound::Interval:
      return t.in_range(key, 0, range.interval);
    default:
      return t.number(key, 0);
  }
}

Value read_word(const Tab& t, const std::string& key, const std::vector<std::string>& words) {
  const std::string w = t.string(key, "");
  if (std::find(words.begin(), words.end(), w) == words.end())
    t.fail(key, fmt::format("expected {}, got {}", quoted_alternatives(words), show_str(w)));
  return w;
}

namespace {

/// The top level: the tables of a scene.
const TableInfo& top_info() {
  const auto table = [](const char* name, const char* summary) {
    KeyInfo k;
    k.name = name;
    k.kind = ValueKind::Table;
    k.summary = summary;
    return k;
  };
  const auto tables = [](const char* name, const char* summary, const char* example) {
    KeyInfo k;
    k.name = name;
    k.kind = ValueKind::TableArray;
    k.summary = summary;
    k.example = example;
    return k;
  };
  static const TableInfo t{
      "",
      {table("material", "disk material and unbonded contact law"),
       table("bond", "cement bond law and which bonds to form"), table("damping", "local, global and viscous damping"),
       tables("particles", "disks given in the scene", "particles = [{id = 1, x = 0.0, y = 0.0, r = 0.004}]"),
       table("packing", "disks read from a CSV file"), table("box", "four walls around a rectangle"),
       tables("walls", "straight walls, written `[[walls]]`", "[[walls]] with name, point and normal"),
       tables("types", "disk types, written `[[types]]`", "[[types]] with name, density, kn, ks, mu"),
       tables("type_pairs", "the values where two types meet, written `[[type_pairs]]`",
              "[[type_pairs]] with a, b, kn, ks, mu"),
       table("run", "**required**: time step and length of the run"),
       table("output", "output intervals, traces and snapshots"),
       table("checkpoint", "when to write checkpoints for a restart"), table("parallel", "domain decomposition"),
       tables("stages", "load stages, written `[[stages]]`", "[[stages]] with kind = \"consolidate\", \"bond\", ..."),
       table("specimen", "a generated specimen instead of listed disks"),
       table("start", "begin at the end of a stage of another run of the same preparation")}};
  return t;
}

std::vector<std::string> key_names(const std::string& table) {
  std::vector<std::string> names;
  for (const auto& k : table_info(table)->keys) names.push_back(k.name);
  return names;
}

/// How a table is written in a scene, for messages.
std::string table_label(const std::string& name) {
  if (name.empty()) return "the top level";
  if (name == "particles[]") return "particles = [{...}]";
  if (name == "walls[]") return "[[walls]]";
  if (name == "stages[]") return "[[stages]]";
  return "[" + name + "]";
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

struct Problem {
  std::tuple<int, std::uint_least32_t, std::uint_least32_t> order;
  std::string message;
};

std::string unknown_key_hint(const std::string& schema_name, const std::string& k, const toml::value& table) {
  // The TOML gotcha: a key written below a [table] header belongs to that table.
  const std::string header = trim(table.location().line_str());
  if (!schema_name.empty() && table_info("")->has(k) && !header.empty() && header[0] == '[')
    return fmt::format(
        "'{}' is a top-level key, but it is written below the {} header, so TOML puts it in that table; "
        "move it above the first [table] header of the file",
        k, header);
  const std::vector<std::string> known = key_names(schema_name);
  std::string best;
  std::size_t best_d = 1000;
  for (const auto& c : known) {
    const std::size_t d = edit_distance(lower(k), lower(c));
    if (d < best_d) best_d = d, best = c;
  }
  const std::size_t limit = k.size() <= 3 ? 1 : 2;
  if (best_d <= limit && best_d < k.size()) return fmt::format("did you mean '{}'?", best);
  std::vector<std::string> elsewhere;
  for (const auto* t : all_tables())
    if (t->name != schema_name && t->has(k)) elsewhere.push_back(table_label(t->name));
  if (!elsewhere.empty())
    return fmt::format("'{}' is a key of {}, not of {}", k, fmt::join(elsewhere, " and "), table_label(schema_name));
  return fmt::format("the keys of {} are: {}", table_label(schema_name), fmt::join(known, ", "));
}

void check_table(const Source& src, const toml::value& v, const std::string& path, const std::string& schema_name,
                 std::vector<Problem>& out) {
  const TableInfo* known = table_info(schema_name);
  for (const auto& [k, val] : v.as_table()) {
    if (known->has(k)) continue;
    const std::string dotted = path.empty() ? k : path + "." + k;
    out.push_back({Source::order(val),
                   fmt::format("{}: {}: unknown key; {}", src.at(val), dotted, unknown_key_hint(schema_name, k, v))});
  }
}

}  // namespace

void check_keys(const Source& src, const toml::value& root) {
  std::vector<Problem> problems;
  check_table(src, root, "", "", problems);
  const auto& top = root.as_table();
  for (const auto& [k, val] : top) {
    const KeyInfo* info = table_info("")->find(k);
    if (!info) continue;
    if (info->kind == ValueKind::TableArray) {
      const std::string& example = info->example;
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

const std::vector<const TableInfo*>& all_tables() {
  static const std::vector<const TableInfo*> tables = {&top_info(),
                                                       &start_info(),
                                                       &material_table().info(),
                                                       &bond_table().info(),
                                                       &damping_table().info(),
                                                       &particles_info(),
                                                       &packing_info(),
                                                       &box_info(),
                                                       &walls_info(),
                                                       &types_info(),
                                                       &type_pairs_info(),
                                                       &run_info(),
                                                       &output_info(),
                                                       &checkpoint_info(),
                                                       &parallel_table().info(),
                                                       &specimen_info(),
                                                       &stages_info()};
  return tables;
}

const TableInfo* table_info(const std::string& name) {
  for (const auto* t : all_tables())
    if (t->name == name) return t;
  return nullptr;
}

void resolve_alternatives(toml::value& root, const std::set<std::string>& set_keys) {
  for (const auto* table : all_tables()) {
    const std::string& name = table->name;
    if (name.empty() || !root.as_table().count(name) || !root.as_table().at(name).is_table()) continue;
    auto& t = root.as_table().at(name).as_table();
    for (const auto& k : table->keys) {
      if (k.either.empty()) continue;
      const bool sa = set_keys.count(name + "." + k.name) != 0, sb = set_keys.count(name + "." + k.either) != 0;
      if (sa && !sb) t.erase(k.either);
      if (sb && !sa) t.erase(k.name);
    }
  }
}

}  // namespace bdem::scene_io

namespace bdem {

std::vector<std::pair<std::string, std::vector<SceneKeyDoc>>> scene_key_docs() {
  std::vector<std::pair<std::string, std::vector<SceneKeyDoc>>> out;
  for (const auto* t : scene_io::all_tables()) {
    std::vector<SceneKeyDoc> keys;
    for (const auto& k : t->keys) {
      const char* type = k.kind == scene_io::ValueKind::Table        ? "table"
                         : k.kind == scene_io::ValueKind::TableArray ? "array of tables"
                                                                     : "";
      keys.push_back({k.name, type, k.unit, k.default_text, k.summary, k.words});
    }
    out.emplace_back(t->name, std::move(keys));
  }
  return out;
}

std::vector<std::pair<std::string, std::vector<std::string>>> scene_keys() {
  std::vector<std::pair<std::string, std::vector<std::string>>> out;
  for (const auto* t : scene_io::all_tables()) {
    std::vector<std::string> names;
    for (const auto& k : t->keys) names.push_back(k.name);
    out.emplace_back(t->name, std::move(names));
  }
  return out;
}

}  // namespace bdem
