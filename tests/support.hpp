#pragma once
/// \file support.hpp
/// Helpers for tests that run scenes through the real `bdem` command line: a fresh folder per
/// test under BDEM_TEST_TMP, the bdem executable BDEM_EXE run with std::system (exit code,
/// stdout and stderr captured to files), and CSV outputs read into columns by header name.
#include <cstddef>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace bdem::testing {

/// An empty folder BDEM_TEST_TMP/<name>, removed first if it exists. `name` may contain '/'.
std::filesystem::path fresh_dir(const std::string& name);

/// Writes `text` to dir/file and returns the path.
std::filesystem::path write_file(const std::filesystem::path& dir, const std::string& file, const std::string& text);

/// Reads a whole file; throws if it cannot be opened.
std::string read_text(const std::filesystem::path& file);

/// One invocation of the bdem executable.
struct Run {
  int exit_code = -1;             ///< exit status of bdem; -1 if it did not exit normally
  std::string out, err;           ///< what it wrote to stdout and stderr
  std::filesystem::path dir;      ///< the test folder (the working directory of the run)
  std::filesystem::path scene;    ///< the scene file, dir/scene.toml
  std::filesystem::path out_dir;  ///< the output folder of `bdem run`, dir/out
  /// Lines of stderr (without the trailing newline).
  [[nodiscard]] std::vector<std::string> err_lines() const;
};

/// Runs `BDEM_EXE args...` in `dir` (each argument quoted for the shell), stdout and stderr
/// redirected to dir/stdout.txt and dir/stderr.txt.
///
/// Open MPI's singleton start-up (no mpirun) spawns a helper daemon and probes every transport,
/// which costs about a second per launch on a busy machine; unless the caller's environment
/// already sets them, the run gets OMPI_MCA_ settings for an isolated one-rank process (they
/// change only how MPI starts, never a result). Each run keeps Open MPI's session folder in
/// `dir`, so that concurrent runs do not share one. Safe to call from several threads at once.
Run run_bdem(const std::filesystem::path& dir, const std::vector<std::string>& args);

/// fresh_dir(name), writes `scene` to scene.toml and runs
/// `bdem run scene.toml --out out --overwrite --quiet extra...`. Safe to call from several
/// threads at once (with different names).
Run run_scene(const std::string& name, const std::string& scene, const std::vector<std::string>& extra = {});

/// run_scene for several (name, scene) pairs at once, one thread each; results in order.
std::vector<Run> run_scenes(const std::vector<std::pair<std::string, std::string>>& scenes);

/// fresh_dir(name), writes `scene` to scene.toml and runs `bdem check scene.toml extra...`.
Run check_scene(const std::string& name, const std::string& scene, const std::vector<std::string>& extra = {});

/// A numeric CSV file, columns by header name.
class Csv {
 public:
  std::vector<std::string> header;

  [[nodiscard]] std::size_t rows() const { return rows_; }
  [[nodiscard]] bool has(const std::string& column) const { return cols_.count(column) != 0; }
  /// The column named `column`; throws std::out_of_range naming it if absent.
  [[nodiscard]] const std::vector<double>& operator[](const std::string& column) const;
  /// The rows whose `column` equals `value` (e.g. id == 2), as a new table.
  [[nodiscard]] Csv where(const std::string& column, double value) const;
  /// The rows whose columns a and b equal va and vb (e.g. a pair id1, id2).
  [[nodiscard]] Csv where(const std::string& a, double va, const std::string& b, double vb) const;

  /// Parses a file with a header line; every field must be a number or empty (no value: NaN).
  /// Throws on a bad file.
  static Csv read(const std::filesystem::path& file);

 private:
  Csv select(const std::vector<std::size_t>& rows) const;
  std::map<std::string, std::vector<double>> cols_;
  std::size_t rows_ = 0;
};

/// stages.csv of a run as numbers: every column by name but the text column `kind`.
Csv stages_csv(const Run& r);

/// The number printed after `label` on the line of `bdem check` output that starts with it,
/// e.g. check_value(out, "critical dt") for "critical dt      3.56175e-05 s (...)".
double check_value(const std::string& check_output, const std::string& label);

/// The rest of the line of `text` that starts with `label` (after the label and blanks).
std::string line_after(const std::string& text, const std::string& label);

/// 1-based number of the first line of `text` whose first non-blank characters are `prefix`;
/// 0 if none.
int line_of(const std::string& text, const std::string& prefix);

constexpr double kPi = 3.14159265358979323846;

/// Mass of a disk, rho pi r^2 t (docs/physics.md §1), kg.
inline double disk_mass(double r, double density, double thickness) { return density * kPi * r * r * thickness; }

/// A `[material]` table with every key given, so that a test does not depend on defaults.
std::string material_table(double density, double thickness, double kn, double ks, double mu);

/// A double in a form TOML reads back to the same value (shortest round trip, always with a
/// decimal point or exponent, so that it is a TOML float).
std::string num(double v);

}  // namespace bdem::testing
