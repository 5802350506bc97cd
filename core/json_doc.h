#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/errors.h"

namespace simip {

/// A parsed JSON value that remembers the line it started on, so that validation errors
/// can say `file:line`. Objects keep their members in file order.
struct JsonNode {
  enum class Type { kNull, kBool, kNumber, kString, kArray, kObject };

  JsonNode();

  Type type = Type::kNull;
  int line = 0;
  bool boolean = false;
  double number = 0.0;
  std::string string;
  std::vector<JsonNode> items;
  std::vector<std::pair<std::string, JsonNode>> members;
  std::vector<int> member_lines;  ///< line of each member's key

  const JsonNode* Find(std::string_view key) const;
  static const char* TypeName(Type t);
};

/// Parses `text`; `file` is used in error messages only. Throws InputError on malformed text
/// (with the line of the fault), duplicate keys, nesting deeper than 64, or non-finite numbers.
JsonNode ParseJson(std::string_view text, const std::string& file);

/// Reads and parses a file. Throws InputError telling apart a missing, unreadable, empty
/// and malformed file.
JsonNode LoadJsonFile(const std::string& path);

/// Reads the members of one JSON object with type checks. Every problem is collected in the
/// ProblemList; call Finish() to report members that were never asked for (unknown keys).
class JsonObjectReader {
 public:
  /// `context` prefixes field names in messages, e.g. "objects[2]".
  JsonObjectReader(const JsonNode& node, std::string file, std::string context,
                   ProblemList& problems);

  bool ok() const { return ok_; }
  bool Has(std::string_view key) const;
  int LineOf(std::string_view key) const;
  int line() const { return node_.line; }
  std::string Field(std::string_view key) const;

  std::optional<std::string> String(std::string_view key, bool required);
  /// Finite number within [lo, hi].
  std::optional<double> Number(std::string_view key, bool required, double lo, double hi);
  std::optional<int> Int(std::string_view key, bool required, int lo, int hi);
  std::optional<bool> Bool(std::string_view key, bool required);
  /// A member of any type (marked as known); nullptr if absent.
  const JsonNode* Node(std::string_view key, bool required, JsonNode::Type type);
  /// Fixed-length array of finite numbers.
  std::optional<std::vector<double>> Numbers(std::string_view key, bool required, size_t count,
                                             double lo, double hi);

  void Problem(std::string_view key, std::string what);
  /// Reports unknown keys.
  void Finish();

  const std::string& file() const { return file_; }
  ProblemList& problems() { return problems_; }

 private:
  const JsonNode* Get(std::string_view key, bool required, JsonNode::Type type);

  const JsonNode& node_;
  std::string file_;
  std::string context_;
  ProblemList& problems_;
  std::vector<bool> used_;
  bool ok_ = true;
};

}  // namespace simip
