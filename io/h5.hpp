#pragma once
/// \file h5.hpp
/// A thin layer over parallel HDF5 (MPI-IO) for bdem's snapshots and checkpoints.
///
/// Files are opened by every rank of a communicator. Tables are written collectively, each rank
/// giving a contiguous block of rows in global order; they are read whole by every rank. Every
/// table carries a checksum attribute over its rows (independent of how the rows were split
/// between ranks), so that a flipped byte is found on reading. HDF5's own error printing is off:
/// failures throw h5::Error with one line saying what failed.
#include <hdf5.h>
#include <mpi.h>

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "parallel/comm.hpp"

namespace bdem::h5 {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// HDF5 type of a C++ element type.
template <class T>
hid_t native();
template <>
inline hid_t native<double>() {
  return H5T_NATIVE_DOUBLE;
}
template <>
inline hid_t native<std::int64_t>() {
  return H5T_NATIVE_INT64;
}
template <>
inline hid_t native<std::uint64_t>() {
  return H5T_NATIVE_UINT64;
}
template <>
inline hid_t native<std::int32_t>() {
  return H5T_NATIVE_INT32;
}
template <>
inline hid_t native<std::int8_t>() {
  return H5T_NATIVE_INT8;
}
template <>
inline hid_t native<std::uint8_t>() {
  return H5T_NATIVE_UINT8;
}

/// How a value of the core is stored in bdem's files: an enumeration as its underlying type, a
/// global id (uint64) as int64, as readers such as numpy's expect ids; anything else as it is.
template <class T, bool = std::is_enum_v<T>>
struct Stored {
  using type = T;
};
template <class T>
struct Stored<T, true> {
  using type = std::underlying_type_t<T>;
};
template <>
struct Stored<std::uint64_t, false> {
  using type = std::int64_t;
};
template <class T>
using stored_t = typename Stored<T>::type;

/// An open HDF5 file, shared by all ranks of `comm`.
class File {
 public:
  /// Creates (truncates) a file. Collective.
  static File create(const std::string& path, const Comm& comm);
  /// Opens a file read-only. Collective. Throws Error if it is not a readable HDF5 file.
  static File open(const std::string& path, const Comm& comm);
  File(const File&) = delete;
  File& operator=(const File&) = delete;
  File(File&& o) noexcept : id_(o.id_), comm_(o.comm_), path_(std::move(o.path_)) { o.id_ = -1; }
  ~File();
  /// Closes the file (collective); errors throw, unlike in the destructor.
  void close();
  [[nodiscard]] hid_t id() const { return id_; }
  [[nodiscard]] const std::string& path() const { return path_; }

  /// Creates a group (and its parents). Collective.
  void group(const std::string& name) const;
  [[nodiscard]] bool exists(const std::string& name) const;

  /// Writes rows [offset, offset + local_rows) of a (total x cols) table collectively; `data`
  /// holds this rank's rows, row-major. cols = 0 writes a 1-D dataset of `total` elements.
  /// \pre every rank calls it with the same name, total and cols; the ranks' blocks tile [0, total).
  template <class T>
  void write_rows(const std::string& name, const T* data, std::uint64_t local_rows, std::uint64_t offset,
                  std::uint64_t total, std::uint64_t cols = 0) const;
  /// A table every rank holds whole (rank 0 writes it).
  template <class T>
  void write_all(const std::string& name, const std::vector<T>& data, std::uint64_t cols = 0) const;
  /// Reads a whole table on every rank; `dims` receives its shape. Checks the checksum.
  template <class T>
  std::vector<T> read(const std::string& name, std::vector<std::uint64_t>* dims = nullptr) const;

  // Attributes of the root group (or of the object named `on`). Written by every rank with the
  // same value (collective metadata).
  void attr(const std::string& name, const std::string& value, const std::string& on = "/") const;
  void attr(const std::string& name, std::int64_t value, const std::string& on = "/") const;
  void attr(const std::string& name, const std::vector<double>& value, const std::string& on = "/") const;
  void attr(const std::string& name, const std::vector<std::int64_t>& value, const std::string& on = "/") const;
  [[nodiscard]] bool has_attr(const std::string& name, const std::string& on = "/") const;
  [[nodiscard]] std::string attr_string(const std::string& name, const std::string& on = "/") const;
  [[nodiscard]] std::int64_t attr_int(const std::string& name, const std::string& on = "/") const;
  [[nodiscard]] std::vector<double> attr_doubles(const std::string& name, const std::string& on = "/") const;
  [[nodiscard]] std::vector<std::int64_t> attr_ints(const std::string& name, const std::string& on = "/") const;

 private:
  File(hid_t id, const Comm& comm, std::string path) : id_(id), comm_(comm), path_(std::move(path)) {}
  void write_raw(const std::string& name, hid_t type, std::size_t elem, const void* data, std::uint64_t local_rows,
                 std::uint64_t offset, std::uint64_t total, std::uint64_t cols) const;
  void read_raw(const std::string& name, hid_t type, std::size_t elem, std::vector<char>* out,
                std::vector<std::uint64_t>* dims) const;
  void attr_array(const std::string& name, hid_t type, const void* data, std::size_t n, const std::string& on) const;
  template <class T>
  std::vector<T> attr_array(const std::string& name, hid_t type, const std::string& on) const;
  hid_t id_ = -1;
  Comm comm_;
  std::string path_;
};

/// Checksum of table rows: the wrapping sum over rows of a hash of (row index, row bytes), so
/// that it can be summed over ranks holding different blocks of rows.
std::uint64_t rows_checksum(const void* data, std::size_t row_bytes, std::uint64_t rows, std::uint64_t first_row);

template <class T>
void File::write_rows(const std::string& name, const T* data, std::uint64_t local_rows, std::uint64_t offset,
                      std::uint64_t total, std::uint64_t cols) const {
  write_raw(name, native<T>(), sizeof(T), data, local_rows, offset, total, cols);
}

template <class T>
void File::write_all(const std::string& name, const std::vector<T>& data, std::uint64_t cols) const {
  const std::uint64_t rows = cols ? data.size() / cols : data.size();
  write_rows(name, data.data(), comm_.root() ? rows : 0, 0, rows, cols);
}

template <class T>
std::vector<T> File::read(const std::string& name, std::vector<std::uint64_t>* dims) const {
  std::vector<char> raw;
  read_raw(name, native<T>(), sizeof(T), &raw, dims);
  std::vector<T> out(raw.size() / sizeof(T));
  if (!raw.empty()) std::memcpy(out.data(), raw.data(), raw.size());
  return out;
}

}  // namespace bdem::h5
