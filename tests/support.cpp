#include "tests/support.hpp"

#include <fmt/format.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <future>
#include <limits>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace bdem::testing {

namespace fs = std::filesystem;

namespace {

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (const char c : s) {
    if (c == '\'')
      q += "'\\''";
    else
      q += c;
  }
  return q + "'";
}

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::stringstream ss(line);
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

/// Settings for a fast, isolated singleton MPI start (see run_bdem); never overrides the caller.
void quiet_mpi_environment() {
  static const char* const kSettings[][2] = {
      {"OMPI_MCA_ess_singleton_isolated", "1"},
      {"OMPI_MCA_pml", "ob1"},
      {"OMPI_MCA_btl", "self"},
      {"OMPI_MCA_mtl", "^ofi"},
      {"OMPI_MCA_osc", "pt2pt"},
      {"OMPI_MCA_coll", "basic,self,libnbc"},
      {"OMPI_MCA_hwloc_base_binding_policy", "none"},
  };
  for (const auto& kv : kSettings) setenv(kv[0], kv[1], 0);
}

}  // namespace

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(BDEM_TEST_TMP) / name;
  fs::remove_all(dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) fs::create_directories(dir);  // a parent made at the same time by another thread
  return dir;
}

fs::path write_file(const fs::path& dir, const std::string& file, const std::string& text) {
  const fs::path p = dir / file;
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw std::runtime_error("cannot write " + p.string());
  return p;
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + file.string());
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> Run::err_lines() const {
  std::vector<std::string> lines;
  std::stringstream ss(err);
  std::string line;
  while (std::getline(ss, line)) lines.push_back(line);
  return lines;
}

Run run_bdem(const fs::path& dir, const std::vector<std::string>& args) {
  static std::once_flag env_once;  // setenv is not thread-safe; runs may be started from threads
  std::call_once(env_once, quiet_mpi_environment);
  Run r;
  r.dir = dir;
  r.scene = dir / "scene.toml";
  r.out_dir = dir / "out";
  std::string cmd = "cd ";
  cmd += shell_quote(dir.string());
  cmd += " && ";
  // Isolated singletons all use the same job id, hence the same session folder under
  // /tmp/ompi.HOST.UID; concurrent runs then race on its creation and removal and one may fail
  // with "orte_session_dir failed". Each run gets its own session folder in its test folder.
  if (!std::getenv("OMPI_MCA_orte_tmpdir_base")) {
    cmd += "OMPI_MCA_orte_tmpdir_base=";
    cmd += shell_quote(dir.string());
    cmd += ' ';
  }
  cmd += shell_quote(BDEM_EXE);
  for (const auto& a : args) {
    cmd += ' ';
    cmd += shell_quote(a);
  }
  cmd += " >stdout.txt 2>stderr.txt";
  int status = std::system(cmd.c_str());
  // No shell could be started (fork failing on a loaded machine): try again a few times.
  for (int attempt = 0; status == -1 && attempt < 3; ++attempt) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    status = std::system(cmd.c_str());
  }
  if (status == -1) throw std::runtime_error("cannot start a shell to run: " + cmd);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_text(dir / "stdout.txt");
  r.err = read_text(dir / "stderr.txt");
  return r;
}

Run run_scene(const std::string& name, const std::string& scene, const std::vector<std::string>& extra) {
  const fs::path dir = fresh_dir(name);
  write_file(dir, "scene.toml", scene);
  std::vector<std::string> args = {"run", "scene.toml", "--out", "out", "--overwrite", "--quiet"};
  args.insert(args.end(), extra.begin(), extra.end());
  return run_bdem(dir, args);
}

std::vector<Run> run_scenes(const std::vector<std::pair<std::string, std::string>>& scenes) {
  std::vector<std::future<Run>> started;
  for (const auto& [name, scene] : scenes)
    started.push_back(std::async(std::launch::async, [name = name, scene = scene] { return run_scene(name, scene); }));
  std::vector<Run> runs;
  for (auto& f : started) runs.push_back(f.get());
  return runs;
}

Run check_scene(const std::string& name, const std::string& scene, const std::vector<std::string>& extra) {
  const fs::path dir = fresh_dir(name);
  write_file(dir, "scene.toml", scene);
  std::vector<std::string> args = {"check", "scene.toml"};
  args.insert(args.end(), extra.begin(), extra.end());
  return run_bdem(dir, args);
}

const std::vector<double>& Csv::operator[](const std::string& column) const {
  const auto it = cols_.find(column);
  if (it == cols_.end()) throw std::out_of_range("CSV has no column '" + column + "'");
  return it->second;
}

Csv Csv::select(const std::vector<std::size_t>& rows) const {
  Csv out;
  out.header = header;
  for (const auto& [name, v] : cols_) {
    auto& dst = out.cols_[name];
    dst.reserve(rows.size());
    for (const auto k : rows) dst.push_back(v[k]);
  }
  out.rows_ = rows.size();
  return out;
}

Csv Csv::where(const std::string& column, double value) const {
  const auto& c = (*this)[column];
  std::vector<std::size_t> rows;
  for (std::size_t k = 0; k < rows_; ++k)
    if (c[k] == value) rows.push_back(k);
  return select(rows);
}

Csv Csv::where(const std::string& a, double va, const std::string& b, double vb) const {
  const auto& ca = (*this)[a];
  const auto& cb = (*this)[b];
  std::vector<std::size_t> rows;
  for (std::size_t k = 0; k < rows_; ++k)
    if (ca[k] == va && cb[k] == vb) rows.push_back(k);
  return select(rows);
}

Csv Csv::read(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("cannot open " + file.string());
  Csv t;
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(file.string() + ": empty file, no header");
  t.header = split_csv_line(line);
  std::vector<std::vector<double>*> cols;
  for (const auto& h : t.header) cols.push_back(&t.cols_[h]);
  if (t.cols_.size() != t.header.size()) throw std::runtime_error(file.string() + ": duplicate column names");
  std::size_t lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty()) continue;
    const auto cells = split_csv_line(line);
    if (cells.size() != cols.size())
      throw std::runtime_error(
          fmt::format("{}:{}: expected {} fields, got {}", file.string(), lineno, cols.size(), cells.size()));
    for (std::size_t k = 0; k < cells.size(); ++k) {
      // An empty field is a documented "no value" (read as NaN).
      if (cells[k].empty()) {
        cols[k]->push_back(std::numeric_limits<double>::quiet_NaN());
        continue;
      }
      char* end = nullptr;
      const double d = std::strtod(cells[k].c_str(), &end);
      if (*end != '\0')
        throw std::runtime_error(
            fmt::format("{}:{}: column {}: not a number: '{}'", file.string(), lineno, t.header[k], cells[k]));
      cols[k]->push_back(d);
    }
    ++t.rows_;
  }
  return t;
}

std::string line_after(const std::string& text, const std::string& label) {
  std::stringstream ss(text);
  std::string line;
  while (std::getline(ss, line)) {
    if (line.rfind(label, 0) != 0) continue;
    const auto start = line.find_first_not_of(' ', label.size());
    return start == std::string::npos ? std::string() : line.substr(start);
  }
  throw std::runtime_error("no line starting with '" + label + "' in:\n" + text);
}

double check_value(const std::string& check_output, const std::string& label) {
  const std::string rest = line_after(check_output, label);
  char* end = nullptr;
  const double d = std::strtod(rest.c_str(), &end);
  if (end == rest.c_str()) throw std::runtime_error("no number after '" + label + "': '" + rest + "'");
  return d;
}

int line_of(const std::string& text, const std::string& prefix) {
  std::stringstream ss(text);
  std::string line;
  int n = 0;
  while (std::getline(ss, line)) {
    ++n;
    const auto start = line.find_first_not_of(" \t");
    if (start != std::string::npos && line.compare(start, prefix.size(), prefix) == 0) return n;
  }
  return 0;
}

std::string material_table(double density, double thickness, double kn, double ks, double mu) {
  return fmt::format("[material]\ndensity = {}\nthickness = {}\nkn = {}\nks = {}\nmu = {}\n", num(density),
                     num(thickness), num(kn), num(ks), num(mu));
}

std::string num(double v) {
  std::string s = fmt::format("{}", v);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // "n": inf/nan are not expected
  return s;
}

Csv stages_csv(const Run& r) {
  std::ifstream in(r.out_dir / "stages.csv");
  std::ostringstream numeric;
  std::string line;
  while (std::getline(in, line)) {
    const auto a = line.find(','), b = line.find(',', a + 1);
    numeric << line.substr(0, a) << line.substr(b) << "\n";
  }
  return Csv::read(write_file(r.dir, "stages_numeric.csv", numeric.str()));
}

}  // namespace bdem::testing
