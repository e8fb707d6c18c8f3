#pragma once
/// \file run_state.hpp
/// The driver's state in a checkpoint (io/checkpoint.hpp, DriverState): every value under a name
/// of its own, written and read by the same list of fields, so that the list is written once and
/// a value is never taken by its place in an array.
#include <cstdint>
#include <string>
#include <vector>

#include "io/checkpoint.hpp"

namespace bdem {

/// Writes named values into a DriverState or reads them back. A state type lists its fields once,
/// in a function that takes a StateArchive& and calls field() for each; the same function then
/// saves and restores it.
class StateArchive {
 public:
  /// An archive that stores every field() into `d`.
  static StateArchive writer(DriverState& d) { return StateArchive(&d, nullptr); }
  /// An archive that loads every field() from `d`.
  /// \throws CheckpointError naming a field `d` lacks (or holds with another length)
  static StateArchive reader(const DriverState& d) { return StateArchive(nullptr, &d); }

  [[nodiscard]] bool reading() const { return in_ != nullptr; }

  void field(const std::string& name, double& v);
  void field(const std::string& name, std::int64_t& v);
  void field(const std::string& name, bool& v);
  void field(const std::string& name, std::vector<double>& v);
  /// A field a reader may not find (a state added later than the schema): keeps `v` if absent.
  void optional_field(const std::string& name, double& v);

 private:
  StateArchive(DriverState* out, const DriverState* in) : out_(out), in_(in) {}
  DriverState* out_;
  const DriverState* in_;
};

}  // namespace bdem
