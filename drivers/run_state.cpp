#include "drivers/run_state.hpp"

#include <fmt/format.h>

namespace bdem {

namespace {
template <class T>
const std::vector<T>& find(const std::map<std::string, std::vector<T>>& m, const std::string& name, std::size_t n) {
  const auto it = m.find(name);
  if (it == m.end() || (n > 0 && it->second.size() != n))
    throw CheckpointError(fmt::format("the checkpoint's driver state lacks {}", name));
  return it->second;
}
}  // namespace

void StateArchive::field(const std::string& name, double& v) {
  if (in_)
    v = find(in_->reals, name, 1)[0];
  else
    out_->reals[name] = {v};
}

void StateArchive::field(const std::string& name, std::int64_t& v) {
  if (in_)
    v = find(in_->ints, name, 1)[0];
  else
    out_->ints[name] = {v};
}

void StateArchive::field(const std::string& name, bool& v) {
  std::int64_t i = v ? 1 : 0;
  field(name, i);
  v = i != 0;
}

void StateArchive::field(const std::string& name, std::vector<double>& v) {
  if (in_)
    v = find(in_->reals, name, 0);
  else
    out_->reals[name] = v;
}

void StateArchive::optional_field(const std::string& name, double& v) {
  if (in_) {
    if (const auto it = in_->reals.find(name); it != in_->reals.end() && it->second.size() == 1) v = it->second[0];
  } else {
    out_->reals[name] = {v};
  }
}

}  // namespace bdem
