#include "core/errors.h"

#include <utility>

namespace simip {
namespace {

std::string Join(const std::vector<InputProblem>& problems) {
  std::string out;
  for (const auto& p : problems) {
    if (!out.empty()) out += '\n';
    out += p.ToString();
  }
  return out;
}

}  // namespace

std::string InputProblem::ToString() const {
  std::string out = file;
  if (line > 0) out.append(":").append(std::to_string(line));
  if (!field.empty()) out.append(": ").append(field);
  out.append(": ").append(what);
  return out;
}

InputError::InputError(std::vector<InputProblem> problems)
    : std::runtime_error(Join(problems)), problems_(std::move(problems)) {}

InputError::InputError(std::string file, int line, std::string field, std::string what)
    : InputError(
          std::vector<InputProblem>{{std::move(file), line, std::move(field), std::move(what)}}) {}

void ProblemList::Add(std::string file, int line, std::string field, std::string what) {
  problems_.push_back({std::move(file), line, std::move(field), std::move(what)});
}

void ProblemList::ThrowIfAny() const {
  if (!problems_.empty()) throw InputError(problems_);
}

}  // namespace simip
