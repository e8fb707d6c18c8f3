// load_scene: a scene file and its --set overrides, read section by section (io/scene/loader.hpp).
#include "io/scene.hpp"

#include <fmt/format.h>

#include <filesystem>
#include <set>
#include <sstream>

#include "io/scene/keys.hpp"
#include "io/scene/loader.hpp"
#include "io/scene/toml_reader.hpp"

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

Scene load_scene(const std::string& path, const std::vector<std::string>& overrides, bool allow_unstable_dt) {
  using namespace scene_io;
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
  Loader l(src, root, s, allow_unstable_dt);
  l.dir = std::filesystem::path(path).parent_path();
  l.stages = preview_stages(l.top);
  read_model(l);
  read_types(l);
  read_particles(l);
  read_specimen(l);
  check_particles(l);
  read_walls(l);
  check_bond_pairs(l);
  read_run(l);
  read_stages(l);
  read_outputs(l);
  read_start(l);
  if (const auto t = l.top.table("parallel")) parallel_table().read(*t, s, l);

  std::ostringstream os;
  os << root;
  s.resolved = os.str();
  return s;
}

}  // namespace bdem
