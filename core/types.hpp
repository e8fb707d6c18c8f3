#pragma once
/// \file types.hpp
/// Identity types shared by every bdem layer.
///
/// Everything that lasts longer than one step is keyed by global particle ids, never by a
/// local index or a storage order (docs/determinism.md, point 1).
#include <compare>
#include <cstddef>
#include <cstdint>
#include <functional>

namespace bdem {

/// 64-bit global particle id, unique in a scene and stable for the whole run.
using Gid = std::uint64_t;

/// Local index into a ParticleStore (owned particles first, ghosts after). Valid only until
/// the next neighbour rebuild.
using Index = std::uint32_t;

/// A disk's wall slot (ParticleColumns::wall_a): 0 when free, else 1 + the index of the wall it
/// holds the contact of (Engine::walls), so that a disk appended with zeros has none.
using WallSlot = std::uint8_t;
/// The most walls a scene can have: the largest index a WallSlot holds.
inline constexpr std::size_t kMaxWalls = 254;

/// Ordered pair of global ids, `lo < hi`: the identity of a contact or a bond.
struct PairKey {
  Gid lo = 0;  ///< smaller global id
  Gid hi = 0;  ///< larger global id

  /// Builds the key of the unordered pair {a, b}. \pre a != b.
  static constexpr PairKey of(Gid a, Gid b) noexcept { return a < b ? PairKey{a, b} : PairKey{b, a}; }
  friend constexpr auto operator<=>(const PairKey&, const PairKey&) = default;
};

}  // namespace bdem

template <>
struct std::hash<bdem::PairKey> {
  std::size_t operator()(const bdem::PairKey& k) const noexcept {
    return std::hash<std::uint64_t>{}(k.lo * 0x9E3779B97F4A7C15ull ^ k.hi);
  }
};
