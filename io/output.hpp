#pragma once
/// \file output.hpp
/// Plain-text outputs of a run (history.csv, traces, breakage.csv, summary.json).
///
/// Numbers are written in the shortest form that reads back to the same double, so two runs
/// that agree bit for bit give byte-identical files. Files are written by one writer (rank 0).
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "core/particle_fields.hpp"

namespace bdem {

/// Error creating or writing an output file.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A CSV file with a fixed header, written line by line; the writer flushes it after each output
/// step, so that a crash loses at most the step being written (and a run continued from a
/// checkpoint cuts it back to its length at the checkpoint).
class CsvFile {
 public:
  CsvFile() = default;
  CsvFile(const std::string& path, const std::vector<std::string>& columns);
  CsvFile(const CsvFile&) = delete;
  CsvFile& operator=(const CsvFile&) = delete;
  CsvFile(CsvFile&& o) noexcept : f_(o.f_), path_(std::move(o.path_)) { o.f_ = nullptr; }
  CsvFile& operator=(CsvFile&& o) noexcept;
  ~CsvFile();

  [[nodiscard]] bool open() const { return f_ != nullptr; }
  /// Writes one row; the fields are already formatted.
  void row(const std::string& line);
  void flush();
  /// Flushes and asks the operating system to put the bytes on disk (before a checkpoint
  /// records the file's length).
  void sync();
  /// Bytes written so far (after flush()).
  [[nodiscard]] std::int64_t tell() const;
  /// Reopens a file written before, cut back to its first `length` bytes, for appending.
  /// Throws OutputError if the file is missing, shorter than `length`, or does not start with the
  /// header of `columns` (a file of a bdem that writes other columns: appending would misalign
  /// them).
  static CsvFile resume(const std::string& path, std::int64_t length, const std::vector<std::string>& columns);

 private:
  std::FILE* f_ = nullptr;
  std::string path_;
};

/// A number as the CSV outputs write it: the shortest form that reads back to the same value.
std::string csv_number(double v);
std::string csv_number(std::int64_t v);
std::string csv_number(std::uint64_t v);
/// A field's value as the CSV outputs write it (an enumeration as its number).
template <class T>
std::string csv_value(const T& v) {
  if constexpr (std::is_floating_point_v<T>)
    return csv_number(static_cast<double>(v));
  else if constexpr (std::is_enum_v<T> || std::is_signed_v<T>)
    return csv_number(static_cast<std::int64_t>(v));
  else
    return csv_number(static_cast<std::uint64_t>(v));
}

/// The CSV column names of the fields of Record<R> (core/particle_fields.hpp), in order.
template <unsigned R>
std::vector<std::string> csv_columns() {
  std::vector<std::string> names;
  const Record<R> q{};
  for_each_value(q, [&](auto f, const auto&) { names.emplace_back(f.name); });
  return names;
}

/// A record's values as CSV columns, comma-separated, in the order of csv_columns<R>().
template <unsigned R>
std::string csv_row(const Record<R>& q) {
  std::string line;
  for_each_value(q, [&](auto, const auto& v) {
    if (!line.empty()) line += ',';
    line += csv_value(v);
  });
  return line;
}

/// Prepares an output folder: creates it if needed and refuses one that already holds a run's
/// outputs unless `overwrite` is set, in which case the earlier run's checkpoints, snapshots and
/// summary.json are removed (its other files are replaced as the new run writes them).
void prepare_output_dir(const std::string& dir, bool overwrite);

/// Writes text to path atomically (write to path.tmp, then rename).
void write_file_atomic(const std::string& path, const std::string& text);

}  // namespace bdem
