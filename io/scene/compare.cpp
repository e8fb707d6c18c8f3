// Comparing resolved scenes: what a restart or a [start] may change.
#include <fmt/format.h>

#include <set>
#include <sstream>
#include <toml.hpp>

#include "io/scene.hpp"

namespace bdem {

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

}  // namespace bdem
