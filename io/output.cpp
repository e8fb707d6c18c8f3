#include "io/output.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace bdem {

std::string csv_number(double v) { return fmt::format("{}", v); }
std::string csv_number(std::int64_t v) { return fmt::format("{}", v); }
std::string csv_number(std::uint64_t v) { return fmt::format("{}", v); }

CsvFile::CsvFile(const std::string& path, const std::vector<std::string>& columns) : path_(path) {
  f_ = std::fopen(path.c_str(), "w");
  if (!f_) throw OutputError(fmt::format("cannot create {}: {}", path, std::strerror(errno)));
  row(fmt::format("{}", fmt::join(columns, ",")));
}

CsvFile& CsvFile::operator=(CsvFile&& o) noexcept {
  if (this != &o) {
    if (f_) std::fclose(f_);
    f_ = o.f_;
    path_ = std::move(o.path_);
    o.f_ = nullptr;
  }
  return *this;
}

CsvFile::~CsvFile() {
  if (f_) std::fclose(f_);
}

void CsvFile::row(const std::string& line) {
  if (std::fputs(line.c_str(), f_) < 0 || std::fputc('\n', f_) == EOF)
    throw OutputError(fmt::format("cannot write {}: {}", path_, std::strerror(errno)));
}

void CsvFile::flush() {
  if (f_ && std::fflush(f_) != 0) throw OutputError(fmt::format("cannot write {}: {}", path_, std::strerror(errno)));
}

void CsvFile::sync() {
  if (!f_) return;
  flush();
  ::fsync(fileno(f_));
}

std::int64_t CsvFile::tell() const { return f_ ? static_cast<std::int64_t>(std::ftell(f_)) : -1; }

CsvFile CsvFile::resume(const std::string& path, std::int64_t length, const std::vector<std::string>& columns) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec) throw OutputError(fmt::format("cannot continue {}: {}", path, ec.message()));
  if (static_cast<std::int64_t>(size) < length)
    throw OutputError(fmt::format("cannot continue {}: it holds {} bytes, fewer than the {} it had at the checkpoint",
                                  path, size, length));
  const std::string header = fmt::format("{}", fmt::join(columns, ","));
  std::string first;
  {
    std::ifstream in(path);
    std::getline(in, first);
  }
  if (first != header)
    throw OutputError(
        fmt::format("cannot continue {}: its columns are not the ones this bdem writes (the file has "
                    "'{}', this version writes '{}'): it was written by another version of bdem; "
                    "continue with that version, or start the run anew",
                    path, first, header));
  fs::resize_file(path, static_cast<std::uintmax_t>(length), ec);
  if (ec) throw OutputError(fmt::format("cannot continue {}: {}", path, ec.message()));
  CsvFile f;
  f.f_ = std::fopen(path.c_str(), "r+");
  if (!f.f_ || std::fseek(f.f_, 0, SEEK_END) != 0)
    throw OutputError(fmt::format("cannot continue {}: {}", path, std::strerror(errno)));
  f.path_ = path;
  return f;
}

void prepare_output_dir(const std::string& dir, bool overwrite) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw OutputError(fmt::format("--out {}: exists and is not a folder", dir));
  if (!overwrite)
    for (const char* f : {"history.csv", "summary.json"})
      if (fs::exists(fs::path(dir) / f, ec))
        throw OutputError(
            fmt::format("--out {}: already holds the output of a run ({}); choose another folder "
                        "or pass --overwrite",
                        dir, f));
  fs::create_directories(dir, ec);
  if (ec) throw OutputError(fmt::format("--out {}: cannot create the folder: {}", dir, ec.message()));
  // The checkpoints and snapshots of an earlier run in the folder belong to that run: a new run
  // must neither resume from them nor prune its own in their favour; and its summary.json, the
  // mark of a finished run, must not stand for this one before it ends.
  if (overwrite)
    for (const char* sub : {"checkpoints", "snapshots", "snapshots.xdmf", "summary.json"}) {
      fs::remove_all(fs::path(dir) / sub, ec);
      if (ec)
        throw OutputError(fmt::format("--out {}: cannot remove the earlier run's {}: {}", dir, sub, ec.message()));
    }
}

void write_file_atomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw OutputError(fmt::format("cannot create {}", tmp));
    out << text;
    out.flush();
    if (!out) throw OutputError(fmt::format("cannot write {}", tmp));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw OutputError(fmt::format("cannot rename {} to {}: {}", tmp, path, ec.message()));
}

}  // namespace bdem
