// The disks' CSV packing ([packing] file).
#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <fstream>
#include <sstream>
#include <unordered_map>

#include "io/scene/loader.hpp"

namespace bdem::scene_io {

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
    if (std::find(known.begin(), known.end(), cols[k]) == known.end())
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

}  // namespace bdem::scene_io
