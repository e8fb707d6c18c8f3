#include "io/h5.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace bdem::h5 {

namespace {

/// Throws Error when an HDF5 call failed (negative id or status).
template <class R>
R must(R r, const std::string& what) {
  if (r < 0) throw Error(what);
  return r;
}

/// RAII for HDF5 identifiers of any kind.
struct Id {
  hid_t id = -1;
  herr_t (*close)(hid_t) = nullptr;
  Id(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  ~Id() {
    if (id >= 0 && close) close(id);
  }
  operator hid_t() const { return id; }  // NOLINT: used as an hid_t in calls
};

std::uint64_t mix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

hid_t open_object(hid_t file, const std::string& on) { return H5Oopen(file, on.c_str(), H5P_DEFAULT); }

}  // namespace

std::uint64_t rows_checksum(const void* data, std::size_t row_bytes, std::uint64_t rows, std::uint64_t first_row) {
  const auto* b = static_cast<const unsigned char*>(data);
  std::uint64_t sum = 0;
  for (std::uint64_t r = 0; r < rows; ++r) {
    std::uint64_t h = mix(first_row + r);
    const unsigned char* row = b + r * row_bytes;
    std::size_t k = 0;
    for (; k + 8 <= row_bytes; k += 8) {
      std::uint64_t w;
      std::memcpy(&w, row + k, 8);
      h = mix(h ^ w);
    }
    if (k < row_bytes) {
      std::uint64_t w = 0;
      std::memcpy(&w, row + k, row_bytes - k);
      h = mix(h ^ w ^ (static_cast<std::uint64_t>(row_bytes - k) << 56));
    }
    sum += h;
  }
  return sum;
}

File File::create(const std::string& path, const Comm& comm) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  Id fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  must(H5Pset_fapl_mpio(fapl, comm.raw(), MPI_INFO_NULL), "cannot set MPI-IO access");
  H5Pset_all_coll_metadata_ops(fapl, true);
  H5Pset_coll_metadata_write(fapl, true);
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
  if (f < 0) throw Error(fmt::format("cannot create {}", path));
  return File(f, comm, path);
}

File File::open(const std::string& path, const Comm& comm) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  Id fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  must(H5Pset_fapl_mpio(fapl, comm.raw(), MPI_INFO_NULL), "cannot set MPI-IO access");
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl);
  if (f < 0) throw Error(fmt::format("{}: not a readable HDF5 file (truncated or damaged?)", path));
  return File(f, comm, path);
}

File::~File() {
  if (id_ >= 0) H5Fclose(id_);
}

void File::close() {
  if (id_ < 0) return;
  const herr_t s = H5Fclose(id_);
  id_ = -1;
  if (s < 0) throw Error(fmt::format("cannot close {}", path_));
}

void File::group(const std::string& name) const {
  if (exists(name)) return;
  Id lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl, 1);
  Id g(must(H5Gcreate2(id_, name.c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT), "cannot create group " + name), H5Gclose);
}

bool File::exists(const std::string& name) const {
  // Every component of the path must exist for H5Lexists on the last one.
  std::size_t pos = 0;
  while (true) {
    pos = name.find('/', pos + 1);
    const std::string part = name.substr(0, pos);
    if (!part.empty() && part != "/" && H5Lexists(id_, part.c_str(), H5P_DEFAULT) <= 0) return false;
    if (pos == std::string::npos) return true;
  }
}

void File::write_raw(const std::string& name, hid_t type, std::size_t elem, const void* data, std::uint64_t local_rows,
                     std::uint64_t offset, std::uint64_t total, std::uint64_t cols) const {
  const int rank_n = cols ? 2 : 1;
  const std::uint64_t width = cols ? cols : 1;
  const hsize_t dims[2] = {total, width};
  Id fspace(must(H5Screate_simple(rank_n, dims, nullptr), "dataspace " + name), H5Sclose);
  Id dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (total > 0) {
    // Chunks of about 1 MiB, whatever the writers' blocks, so that a reader on any number of
    // ranks reads whole chunks.
    const std::uint64_t row_bytes = width * elem;
    const hsize_t chunk[2] = {std::max<hsize_t>(1, std::min<hsize_t>(total, (1u << 20) / row_bytes)), width};
    must(H5Pset_chunk(dcpl, rank_n, chunk), "chunk " + name);
  }
  Id ds(must(H5Dcreate2(id_, name.c_str(), type, fspace, H5P_DEFAULT, dcpl, H5P_DEFAULT), "cannot create " + name),
        H5Dclose);
  const hsize_t start[2] = {offset, 0}, count[2] = {local_rows, width};
  const hsize_t one[2] = {1, width};
  Id mspace(H5Screate_simple(rank_n, local_rows > 0 ? count : one, nullptr), H5Sclose);
  if (local_rows > 0) {
    must(H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, nullptr, count, nullptr), "select " + name);
  } else {
    H5Sselect_none(fspace);
    H5Sselect_none(mspace);
  }
  Id dxpl(H5Pcreate(H5P_DATASET_XFER), H5Pclose);
  H5Pset_dxpl_mpio(dxpl, H5FD_MPIO_COLLECTIVE);
  if (total > 0) must(H5Dwrite(ds, type, mspace, fspace, dxpl, data), "cannot write " + name);
  const std::uint64_t sum = comm_.sum(rows_checksum(data, width * elem, local_rows, offset));
  Id aspace(H5Screate(H5S_SCALAR), H5Sclose);
  Id a(must(H5Acreate2(ds, "checksum", H5T_NATIVE_UINT64, aspace, H5P_DEFAULT, H5P_DEFAULT), "checksum " + name),
       H5Aclose);
  must(H5Awrite(a, H5T_NATIVE_UINT64, &sum), "checksum " + name);
}

void File::read_raw(const std::string& name, hid_t type, std::size_t elem, std::vector<char>* out,
                    std::vector<std::uint64_t>* dims) const {
  if (!exists(name)) throw Error(fmt::format("{}: no dataset {}", path_, name));
  Id ds(must(H5Dopen2(id_, name.c_str(), H5P_DEFAULT), fmt::format("{}: cannot open {}", path_, name)), H5Dclose);
  Id space(H5Dget_space(ds), H5Sclose);
  const int nd = H5Sget_simple_extent_ndims(space);
  if (nd < 1 || nd > 2) throw Error(fmt::format("{}: {} is not a table", path_, name));
  hsize_t d[2] = {0, 1};
  H5Sget_simple_extent_dims(space, d, nullptr);
  if (dims) dims->assign(d, d + nd);
  const std::uint64_t width = nd == 2 ? d[1] : 1;
  out->assign(d[0] * width * elem, 0);
  if (!out->empty())
    must(H5Dread(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out->data()),
         fmt::format("{}: cannot read {} (damaged file?)", path_, name));
  std::uint64_t stored = 0;
  if (H5Aexists(ds, "checksum") <= 0) throw Error(fmt::format("{}: {} has no checksum", path_, name));
  Id a(must(H5Aopen(ds, "checksum", H5P_DEFAULT), "checksum " + name), H5Aclose);
  must(H5Aread(a, H5T_NATIVE_UINT64, &stored), fmt::format("{}: cannot read the checksum of {}", path_, name));
  if (rows_checksum(out->data(), width * elem, d[0], 0) != stored)
    throw Error(fmt::format("{}: {} fails its checksum: the file is damaged", path_, name));
}

void File::attr(const std::string& name, const std::string& value, const std::string& on) const {
  Id obj(must(open_object(id_, on), "open " + on), H5Oclose);
  Id type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type, value.size() + 1);
  H5Tset_strpad(type, H5T_STR_NULLTERM);
  Id space(H5Screate(H5S_SCALAR), H5Sclose);
  Id a(must(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), "attribute " + name), H5Aclose);
  must(H5Awrite(a, type, value.c_str()), "attribute " + name);
}

void File::attr(const std::string& name, std::int64_t value, const std::string& on) const {
  attr(name, std::vector<std::int64_t>{value}, on);
}

void File::attr_array(const std::string& name, hid_t type, const void* data, std::size_t n,
                      const std::string& on) const {
  Id obj(must(open_object(id_, on), "open " + on), H5Oclose);
  const hsize_t dims[1] = {n};
  Id space(n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, dims, nullptr), H5Sclose);
  Id a(must(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), "attribute " + name), H5Aclose);
  must(H5Awrite(a, type, data), "attribute " + name);
}

void File::attr(const std::string& name, const std::vector<double>& value, const std::string& on) const {
  attr_array(name, H5T_NATIVE_DOUBLE, value.data(), value.size(), on);
}

void File::attr(const std::string& name, const std::vector<std::int64_t>& value, const std::string& on) const {
  attr_array(name, H5T_NATIVE_INT64, value.data(), value.size(), on);
}

bool File::has_attr(const std::string& name, const std::string& on) const {
  Id obj(open_object(id_, on), H5Oclose);
  return obj.id >= 0 && H5Aexists(obj, name.c_str()) > 0;
}

std::string File::attr_string(const std::string& name, const std::string& on) const {
  if (!has_attr(name, on)) throw Error(fmt::format("{}: no attribute {}", path_, name));
  Id obj(must(open_object(id_, on), "open " + on), H5Oclose);
  Id a(must(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "attribute " + name), H5Aclose);
  Id type(H5Aget_type(a), H5Tclose);
  if (H5Tget_class(type) != H5T_STRING) throw Error(fmt::format("{}: attribute {} is not a string", path_, name));
  std::string s(H5Tget_size(type), '\0');
  must(H5Aread(a, type, s.data()), fmt::format("{}: cannot read attribute {}", path_, name));
  s.resize(std::strlen(s.c_str()));
  return s;
}

template <class T>
std::vector<T> File::attr_array(const std::string& name, hid_t type, const std::string& on) const {
  if (!has_attr(name, on)) throw Error(fmt::format("{}: no attribute {}", path_, name));
  Id obj(must(open_object(id_, on), "open " + on), H5Oclose);
  Id a(must(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "attribute " + name), H5Aclose);
  Id space(H5Aget_space(a), H5Sclose);
  std::vector<T> v(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
  must(H5Aread(a, type, v.data()), fmt::format("{}: cannot read attribute {}", path_, name));
  return v;
}

std::vector<double> File::attr_doubles(const std::string& name, const std::string& on) const {
  return attr_array<double>(name, H5T_NATIVE_DOUBLE, on);
}

std::vector<std::int64_t> File::attr_ints(const std::string& name, const std::string& on) const {
  return attr_array<std::int64_t>(name, H5T_NATIVE_INT64, on);
}

std::int64_t File::attr_int(const std::string& name, const std::string& on) const {
  const auto v = attr_ints(name, on);
  if (v.size() != 1) throw Error(fmt::format("{}: attribute {} is not one integer", path_, name));
  return v[0];
}

}  // namespace bdem::h5
