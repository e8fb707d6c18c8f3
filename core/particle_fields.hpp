#pragma once
/// \file particle_fields.hpp
/// The disk fields, each declared once: its column (ParticleColumns) and its entry in
/// kParticleFields, which says what parts the field takes in carrying a disk between ranks and
/// into files (after LAMMPS's `AtomVecSphere` constructor, whose fields_* lists say the same per
/// field).
///
/// What follows from the entries, and is written nowhere by name: the records that carry a
/// disk (ParticleRecord, GhostRecord, GhostKinematics), the particle store's append, resize and
/// compaction, the ghost and migration packing (parallel/), the checkpoint's particle datasets,
/// the snapshot's particle arrays and the columns of final.csv and particles.csv (io/, drivers/).
/// A new field is its column, its entry and its use; a column without an entry, or with two, does
/// not compile. The list is for packing and copying only: the pair loop and the integrator read
/// the columns by name.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/params.hpp"
#include "core/types.hpp"

namespace bdem {

/// How a disk moves.
enum class Motion : std::uint8_t {
  Free = 0,        ///< integrated from its forces
  Prescribed = 1,  ///< velocity and spin held at their given values (0 for a fixed disk)
};

/// The columns of the particle store (ParticleStore), one a disk field, in SI units. Angles in
/// rad, counter-clockwise positive; torque about +z.
struct ParticleColumns {
  std::vector<Gid> id;         ///< global id
  std::vector<double> x, y;    ///< centre, m
  std::vector<double> r;       ///< radius, m
  std::vector<double> vx, vy;  ///< velocity, m/s
  std::vector<double> w;       ///< spin omega, rad/s
  std::vector<double> theta;   ///< accumulated rotation, rad
  // Inertia: 0 for prescribed motion, so that integration leaves velocity unchanged.
  std::vector<double> m;      ///< mass rho*pi*r^2*t, kg (also for prescribed disks)
  std::vector<double> inv_m;  ///< 1/m, or 0
  std::vector<double> inv_I;  ///< 1/(m r^2/2), or 0
  std::vector<Motion> motion;
  std::vector<TypeId> type;  ///< the disk's type, an index of ModelParams::types (0 with one type)
  // Net force and torque of the last evaluation (before local damping), N and N m.
  std::vector<double> fx, fy, tq;
  // Position at the last neighbour rebuild (owned only), for the Verlet-skin criterion.
  std::vector<double> x_ref, y_ref;
  // The shear springs of the disk's contacts with frictional walls (core/laws/wall.hpp): a disk
  // touches at most two such walls at once, each in a slot of its own: the wall (WallSlot) and
  // the spring's accumulated shear displacement u_s, m. Kept by the disk, they migrate with it.
  std::vector<WallSlot> wall_a, wall_b;
  std::vector<double> wall_us_a, wall_us_b;
};

/// The parts a field takes (bits of Field::roles). A field with none is derived: the store sets
/// it from the others when a disk is appended (ParticleStore::derive).
enum FieldRole : unsigned {
  kState = 1u << 0,       ///< the full state of a disk (ParticleRecord): it migrates with the disk
  kGhost = 1u << 1,       ///< copied into a ghost when the ghost layer is built (GhostRecord)
  kKinematics = 1u << 2,  ///< refreshed in every ghost each step (GhostKinematics)
  kCheckpoint = 1u << 3,  ///< written to checkpoints and restored from them (a kState field)
  kOutput = 1u << 4,      ///< written to snapshots and to final.csv
  kTrace = 1u << 5,       ///< written to the particle traces, particles.csv
};

/// The declaration of one field: its column and the parts it takes.
template <class T>
struct Field {
  using value_type = T;
  std::vector<T> ParticleColumns::*column;
  unsigned roles = 0;  ///< FieldRole bits
  /// Its column name in final.csv and particles.csv; a checkpoint field that is not a double has
  /// a dataset /particles/<name> of its own.
  const char* name = "";
  int state_column = -1;      ///< a checkpointed double's column of the table /particles/state
  const char* snapshot = "";  ///< an output field's snapshot dataset, /particles/<snapshot>
  int component = 0;          ///< its component there (position, velocity and force are vectors)
};

// clang-format off
/// Every disk field, in the order of records, final.csv and the snapshot's datasets.
inline constexpr std::tuple kParticleFields{
    //    column                    roles                                                              name   state snapshot, component
    Field{&ParticleColumns::id,     kState | kGhost |              kCheckpoint | kOutput | kTrace,     "id",     -1, "id"},
    Field{&ParticleColumns::x,      kState | kGhost | kKinematics | kCheckpoint | kOutput | kTrace,    "x",       1, "position", 0},
    Field{&ParticleColumns::y,      kState | kGhost | kKinematics | kCheckpoint | kOutput | kTrace,    "y",       2, "position", 1},
    Field{&ParticleColumns::r,      kState | kGhost |              kCheckpoint | kOutput,              "r",       0, "radius"},
    Field{&ParticleColumns::vx,     kState | kGhost | kKinematics | kCheckpoint | kOutput | kTrace,    "vx",      3, "velocity", 0},
    Field{&ParticleColumns::vy,     kState | kGhost | kKinematics | kCheckpoint | kOutput | kTrace,    "vy",      4, "velocity", 1},
    Field{&ParticleColumns::w,      kState | kGhost | kKinematics | kCheckpoint | kOutput | kTrace,    "omega",   5, "omega"},
    Field{&ParticleColumns::theta,  kState |                       kCheckpoint | kOutput,              "theta",   6, "theta"},
    Field{&ParticleColumns::m,      kState | kGhost |              kCheckpoint,                        "m",       7},
    Field{&ParticleColumns::inv_m,  0u},
    Field{&ParticleColumns::inv_I,  0u},
    Field{&ParticleColumns::motion, kState | kGhost |              kCheckpoint,                        "motion"},
    Field{&ParticleColumns::type,   kState | kGhost |              kCheckpoint,                        "type"},
    Field{&ParticleColumns::fx,     kState |                       kCheckpoint | kOutput | kTrace,     "fx",      8, "force", 0},
    Field{&ParticleColumns::fy,     kState |                       kCheckpoint | kOutput | kTrace,     "fy",      9, "force", 1},
    Field{&ParticleColumns::tq,     kState |                       kCheckpoint | kOutput | kTrace,     "torque", 10, "torque"},
    Field{&ParticleColumns::x_ref,  0u},
    Field{&ParticleColumns::y_ref,  0u},
    Field{&ParticleColumns::wall_a,    kState |                    kCheckpoint,                        "wall_a"},
    Field{&ParticleColumns::wall_b,    kState |                    kCheckpoint,                        "wall_b"},
    Field{&ParticleColumns::wall_us_a, kState |                    kCheckpoint,                        "wall_us_a", 11},
    Field{&ParticleColumns::wall_us_b, kState |                    kCheckpoint,                        "wall_us_b", 12},
};
// clang-format on

inline constexpr std::size_t kFieldCount = std::tuple_size_v<std::remove_cvref_t<decltype(kParticleFields)>>;

/// Field I of kParticleFields as a type, its entry's members as constants, so that a visitor can
/// branch on them at compile time (`if constexpr (f.roles & kGhost)`).
template <std::size_t I>
struct FieldAt {
  static constexpr const auto& decl = std::get<I>(kParticleFields);
  using value_type = typename std::remove_cvref_t<decltype(decl)>::value_type;
  static constexpr std::size_t index = I;
  static constexpr auto column = decl.column;
  static constexpr unsigned roles = decl.roles;
  static constexpr std::string_view name = decl.name;
  static constexpr int state_column = decl.state_column;
  static constexpr std::string_view snapshot = decl.snapshot;
  static constexpr int component = decl.component;
};

/// Calls f(FieldAt<I>{}) for every field, in declaration order.
template <class F>
constexpr void for_each_field(F&& f) {
  [&]<std::size_t... I>(std::index_sequence<I...>) { (f(FieldAt<I>{}), ...); }
  (std::make_index_sequence<kFieldCount>{});
}

/// Number of fields that take every part in `roles`.
constexpr std::size_t count_fields(unsigned roles) {
  std::size_t n = 0;
  for_each_field([&](auto f) { n += (f.roles & roles) == roles ? 1 : 0; });
  return n;
}

/// Bytes of one disk's values of the fields that take every part in `roles` (of every column for 0).
constexpr std::size_t field_bytes(unsigned roles) {
  std::size_t n = 0;
  for_each_field([&](auto f) {
    if ((f.roles & roles) == roles) n += sizeof(typename decltype(f)::value_type);
  });
  return n;
}

namespace detail {

/// An aggregate of values of the types T..., in order (trivially copyable if they are).
template <class... T>
struct Pack {};
template <class T, class... R>
struct Pack<T, R...> {
  T head;
  [[no_unique_address]] Pack<R...> tail;
};
template <std::size_t J, class P>
constexpr auto& at(P& p) {
  if constexpr (J == 0)
    return p.head;
  else
    return at<J - 1>(p.tail);
}

/// The indices of the fields that take every part in `roles`, in declaration order.
template <unsigned R>
constexpr auto indices() {
  std::array<std::size_t, count_fields(R)> out{};
  std::size_t n = 0;
  for_each_field([&](auto f) {
    if ((f.roles & R) == R) out[n++] = f.index;
  });
  return out;
}
template <unsigned R>
inline constexpr auto kIndices = indices<R>();

template <unsigned R, class = std::make_index_sequence<kIndices<R>.size()>>
struct ValuesOf;
template <unsigned R, std::size_t... J>
struct ValuesOf<R, std::index_sequence<J...>> {
  using type = Pack<typename FieldAt<kIndices<R>[J]>::value_type...>;
};

/// The index of the field whose column is `Column` (kFieldCount if none).
template <auto Column>
constexpr std::size_t index_of() {
  std::size_t found = kFieldCount;
  for_each_field([&](auto f) {
    if constexpr (std::is_same_v<std::remove_cv_t<decltype(f.column)>, decltype(Column)>)
      if (f.column == Column) found = f.index;
  });
  return found;
}

constexpr bool each_column_once() {
  bool ok = true;
  for_each_field([&](auto f) { ok = ok && index_of<decltype(f)::column>() == f.index; });
  return ok;
}

}  // namespace detail

static_assert(sizeof(ParticleColumns) == kFieldCount * sizeof(std::vector<double>),
              "every column of ParticleColumns needs its entry in kParticleFields");
static_assert(detail::each_column_once(), "a column of ParticleColumns has two entries in kParticleFields");
static_assert(count_fields(kCheckpoint) == count_fields(kCheckpoint | kState), "a checkpoint field is a state field");

/// One disk's values of the fields that take every part in `roles`, in declaration order.
/// Trivially copyable: it travels between ranks as bytes.
template <unsigned R>
struct Record {
  static constexpr unsigned roles = R;
  typename detail::ValuesOf<R>::type values;
};

/// The full state of one disk, as it migrates between ranks and into checkpoints.
using ParticleRecord = Record<kState>;
/// What a ghost copy of a disk is built from (shape, mass, kinematics).
using GhostRecord = Record<kGhost>;
/// The part of a ghost's state refreshed every step.
using GhostKinematics = Record<kKinematics>;

/// The value of the field whose column is `Column` in a record (`get<&ParticleStore::x>(rec)`).
template <auto Column, class Rec>
requires std::is_same_v<std::remove_const_t<Rec>, Record<Rec::roles>>
constexpr auto& get(Rec& rec) {
  constexpr std::size_t I = detail::index_of<Column>();
  constexpr auto& idx = detail::kIndices<Rec::roles>;
  constexpr std::size_t J = [] {
    std::size_t j = 0;
    while (j < idx.size() && idx[j] != I) ++j;
    return j;
  }();
  static_assert(J < idx.size(), "the record does not hold this field");
  return detail::at<J>(rec.values);
}

/// Calls f(FieldAt<I>{}, value) for every field of a record in declaration order, `value` a
/// reference to the record's value of field I.
template <class Rec, class F>
constexpr void for_each_value(Rec& rec, F&& f) {
  constexpr auto& idx = detail::kIndices<Rec::roles>;
  [&]<std::size_t... J>(std::index_sequence<J...>) { (f(FieldAt<idx[J]>{}, detail::at<J>(rec.values)), ...); }
  (std::make_index_sequence<idx.size()>{});
}

}  // namespace bdem
