#pragma once
/// \file loader.hpp
/// The reading of a scene, section by section (load_scene, io/scene/scene.cpp): what the
/// sections share while a scene is read, and the sections' tables of keys.
///
/// The sections are read in this order, each from what the ones before it found: the model
/// ([material], [damping], [bond]), the types ([[types]], [[type_pairs]]), the disks (particles, [packing] or
/// [specimen]), the walls
/// ([box], [[walls]]), the bonded pairs, [run] (the time step needs the stiffest spring and the
/// lightest disk), [[stages]] (a stage's global damping needs the time step), [output],
/// [checkpoint], [start], [parallel].
#include <cstddef>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "io/scene.hpp"
#include "io/scene/keys.hpp"
#include "io/scene/toml_reader.hpp"

namespace bdem::scene_io {

/// A bond's shear strength where a scene gives only its tensile strength: Rs = kRsPerRt Rt.
inline constexpr double kRsPerRt = 1.75;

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
  [[nodiscard]] Origin operator[](std::size_t k) const;

 private:
  std::vector<Origin> listed_;
  std::string csv_file_;
  std::vector<std::size_t> csv_line_;
};

/// What [run] needs of the stages before they are read: whether one forms bonds (the time step
/// then allows for the bonds' stiffness) and the strongest bond one forms (the skin must hold it).
/// Taken from the stages' `kind` and `Rt` as given, unchecked: the stages are checked when they
/// are read, after [run].
struct StagePreview {
  bool forms_bonds = false;
  double rt_max = 0;                   ///< N, the largest Rt a stage gives (0: none)
  const toml::value* rt_at = nullptr;  ///< where that Rt is
  std::size_t rt_stage = 0;            ///< and in which stage
  bool rolls = false;                  ///< a stage gives a positive rolling_friction
};

/// The state of one reading of a scene, shared by its sections.
struct Loader {
  Loader(const Source& source, const toml::value& root, Scene& scene, bool unstable_dt)
      : src(source), top(source, root, ""), s(scene), allow_unstable_dt(unstable_dt) {}

  const Source& src;
  const Tab top;  ///< the top level
  Scene& s;
  bool allow_unstable_dt;
  std::filesystem::path dir;  ///< the scene file's folder
  StagePreview stages;
  Origins origin;
  std::vector<std::size_t> by_id;              ///< the listed particles' indices, in id order
  double specimen_rmin = 0;                    ///< a generated specimen's smallest radius, m
  std::optional<Tab> bond;                     ///< [bond], if given
  std::vector<const toml::value*> pair_at;     ///< where each of bond.pairs is
  std::map<std::string, std::string> wall_at;  ///< wall name -> where it was defined
  std::map<std::string, TypeId> type_of;       ///< [[types]] name -> its index

  /// Index of the particle with id `g` (a generated specimen's disk g is index g - 1).
  [[nodiscard]] std::optional<std::size_t> index_of(Gid g) const;
  /// "c dt = ... : global damping needs c dt < 1 ...", for a global damping c refused.
  [[nodiscard]] std::string too_much_global(double c) const;
};

// The sections, in the order load_scene reads them (each in io/scene/<section>.cpp).

/// model.cpp: [material], [damping] and [bond] (its law and listed pairs).
void read_model(Loader& l);
/// types.cpp: [[types]] and [[type_pairs]] (after the model, whose defaults they take).
void read_types(Loader& l);
/// The type a particle's table `t` names with its key `type` (0 without one), refused with
/// FILE:LINE: KEY if [[types]] has no such name.
TypeId particle_type(const Tab& t, const Loader& l);
/// particles.cpp: particles = [...] and [packing], or [specimen] (walls.cpp), then the
/// particles' ids and overlaps.
void read_particles(Loader& l);
void check_particles(Loader& l);
/// walls.cpp: [specimen] with its box of walls; [box] and [[walls]].
void read_specimen(Loader& l);
void read_walls(Loader& l);
/// model.cpp: bond.pairs name existing particles within a bond's reach.
void check_bond_pairs(Loader& l);
/// run.cpp: [run] (time step, length, skin), then [damping] global against the time step.
void read_run(Loader& l);
/// stages.cpp: what [run] needs of the stages, and [[stages]] themselves.
StagePreview preview_stages(const Tab& top);
void read_stages(Loader& l);
/// run.cpp: [output], [checkpoint] and [parallel].
void read_outputs(Loader& l);
/// stages.cpp: [start].
void read_start(Loader& l);

/// particles_csv.cpp: the disks of a CSV packing, appended to `out`.
void read_particle_csv(const std::string& file, const MaterialParams& mat, std::vector<ParticleSpec>& out,
                       Origins& origin);
/// Refuses a radius whose disk has no usable mass or moment of inertia: the reason, or nullopt.
std::optional<std::string> mass_problem(const MaterialParams& mat, double r);
/// The material of type t: [material] with the type's density (the one a mass check needs).
inline MaterialParams material_of(const ModelParams& m, TypeId t) {
  MaterialParams mat = m.material;
  mat.density = m.density(t);
  return mat;
}

/// The box of four walls around [x0, x1] x [y0, y1], named bottom, top, left and right.
std::vector<WallSpec> box_walls(double x0, double y0, double x1, double y1, double kn, double mu = 0, double ks = 0);

// The tables whose keys `bdem check` lists (describe.cpp) and the docs test reads.
const Table<Scene, Loader>& material_table();
const Table<Scene, Loader>& bond_table();
const Table<Scene, Loader>& damping_table();
const Table<Scene, Loader>& parallel_table();
// The others, for the registry (keys.cpp).
const TableInfo& particles_info();
const TableInfo& packing_info();
const TableInfo& box_info();
const TableInfo& walls_info();
const TableInfo& types_info();
const TableInfo& type_pairs_info();
const TableInfo& specimen_info();
const TableInfo& run_info();
const TableInfo& output_info();
const TableInfo& checkpoint_info();
const TableInfo& stages_info();
const TableInfo& start_info();

/// What a stage does, in words (bdem check; stages.cpp).
std::string stage_summary(const StageSpec& g);

}  // namespace bdem::scene_io
