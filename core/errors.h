#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace simip {

/// One problem with external input: `file:line: field: what`.
struct InputProblem {
  std::string file;
  int line = 0;  ///< 1-based; 0 when the problem is not tied to a line.
  std::string field;
  std::string what;

  std::string ToString() const;
};

/// Bad external input (scene, asset, dataset file, CLI value). Holds every problem found;
/// `what()` is all of them, one per line, without the `error: ` prefix the CLI adds.
class InputError : public std::runtime_error {
 public:
  explicit InputError(std::vector<InputProblem> problems);
  InputError(std::string file, int line, std::string field, std::string what);

  const std::vector<InputProblem>& problems() const { return problems_; }

 private:
  std::vector<InputProblem> problems_;
};

/// Collects problems while validating and throws them all at once.
class ProblemList {
 public:
  void Add(std::string file, int line, std::string field, std::string what);
  bool empty() const { return problems_.empty(); }
  /// Throws InputError if any problem was added.
  void ThrowIfAny() const;

 private:
  std::vector<InputProblem> problems_;
};

}  // namespace simip
