#include "core/json_doc.h"

#include <sys/stat.h>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

namespace simip {
namespace {

constexpr int kMaxDepth = 64;

class Parser {
 public:
  Parser(std::string_view text, const std::string& file) : s_(text), file_(file) {}

  JsonNode ParseDocument() {
    SkipSpace();
    if (pos_ >= s_.size()) Fail("empty document");
    JsonNode root = ParseValue(0);
    SkipSpace();
    if (pos_ < s_.size()) Fail("unexpected text after the JSON value");
    return root;
  }

 private:
  [[noreturn]] void Fail(const std::string& what) { throw InputError(file_, line_, "json", what); }

  void SkipSpace() {
    while (pos_ < s_.size()) {
      char c = s_[pos_];
      if (c == '\n') {
        ++line_;
      } else if (c != ' ' && c != '\t' && c != '\r') {
        break;
      }
      ++pos_;
    }
  }

  bool Consume(std::string_view word) {
    if (s_.substr(pos_, word.size()) == word) {
      pos_ += word.size();
      return true;
    }
    return false;
  }

  JsonNode ParseValue(int depth) {
    if (depth > kMaxDepth) Fail("nesting deeper than 64");
    SkipSpace();
    if (pos_ >= s_.size()) Fail("unexpected end of file");
    JsonNode n;
    n.line = line_;
    char c = s_[pos_];
    if (c == '{') {
      ParseObject(n, depth);
    } else if (c == '[') {
      ParseArray(n, depth);
    } else if (c == '"') {
      n.type = JsonNode::Type::kString;
      n.string = ParseString();
    } else if (c == 't' || c == 'f' || c == 'n') {
      if (Consume("true")) {
        n.type = JsonNode::Type::kBool;
        n.boolean = true;
      } else if (Consume("false")) {
        n.type = JsonNode::Type::kBool;
      } else if (Consume("null")) {
        n.type = JsonNode::Type::kNull;
      } else {
        Fail("invalid literal");
      }
    } else if (c == '-' || (c >= '0' && c <= '9')) {
      n.type = JsonNode::Type::kNumber;
      n.number = ParseNumber();
    } else {
      Fail(std::string("unexpected character '") +
           (std::isprint(static_cast<unsigned char>(c)) ? std::string(1, c) : "?") + "'");
    }
    return n;
  }

  void ParseObject(JsonNode& n, int depth) {
    n.type = JsonNode::Type::kObject;
    ++pos_;
    SkipSpace();
    if (pos_ < s_.size() && s_[pos_] == '}') {
      ++pos_;
      return;
    }
    while (true) {
      SkipSpace();
      if (pos_ >= s_.size() || s_[pos_] != '"') Fail("expected a quoted key");
      int key_line = line_;
      std::string key = ParseString();
      for (const auto& m : n.members) {
        if (m.first == key) Fail("duplicate key \"" + key + "\"");
      }
      SkipSpace();
      if (pos_ >= s_.size() || s_[pos_] != ':') Fail("expected ':' after key \"" + key + "\"");
      ++pos_;
      JsonNode v = ParseValue(depth + 1);
      n.members.emplace_back(std::move(key), std::move(v));
      n.member_lines.push_back(key_line);
      SkipSpace();
      if (pos_ >= s_.size()) Fail("unexpected end of file in an object");
      if (s_[pos_] == ',') {
        ++pos_;
        continue;
      }
      if (s_[pos_] == '}') {
        ++pos_;
        return;
      }
      Fail("expected ',' or '}' in an object");
    }
  }

  void ParseArray(JsonNode& n, int depth) {
    n.type = JsonNode::Type::kArray;
    ++pos_;
    SkipSpace();
    if (pos_ < s_.size() && s_[pos_] == ']') {
      ++pos_;
      return;
    }
    while (true) {
      n.items.push_back(ParseValue(depth + 1));
      SkipSpace();
      if (pos_ >= s_.size()) Fail("unexpected end of file in an array");
      if (s_[pos_] == ',') {
        ++pos_;
        continue;
      }
      if (s_[pos_] == ']') {
        ++pos_;
        return;
      }
      Fail("expected ',' or ']' in an array");
    }
  }

  static void AppendUtf8(std::string& out, unsigned cp) {
    if (cp < 0x80) {
      out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      out += static_cast<char>(0xC0 | (cp >> 6));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += static_cast<char>(0xE0 | (cp >> 12));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (cp >> 18));
      out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }

  unsigned ParseHex4() {
    if (pos_ + 4 > s_.size()) Fail("truncated \\u escape");
    unsigned v = 0;
    for (int i = 0; i < 4; ++i) {
      char c = s_[pos_++];
      v <<= 4;
      if (c >= '0' && c <= '9') {
        v |= static_cast<unsigned>(c - '0');
      } else if (c >= 'a' && c <= 'f') {
        v |= static_cast<unsigned>(c - 'a' + 10);
      } else if (c >= 'A' && c <= 'F') {
        v |= static_cast<unsigned>(c - 'A' + 10);
      } else {
        Fail("bad \\u escape");
      }
    }
    return v;
  }

  std::string ParseString() {
    ++pos_;  // opening quote
    std::string out;
    while (true) {
      if (pos_ >= s_.size()) Fail("unterminated string");
      char c = s_[pos_++];
      if (c == '"') return out;
      if (static_cast<unsigned char>(c) < 0x20) Fail("control character in a string");
      if (c != '\\') {
        out += c;
        continue;
      }
      if (pos_ >= s_.size()) Fail("unterminated string");
      char e = s_[pos_++];
      switch (e) {
        case '"':
          out += '"';
          break;
        case '\\':
          out += '\\';
          break;
        case '/':
          out += '/';
          break;
        case 'b':
          out += '\b';
          break;
        case 'f':
          out += '\f';
          break;
        case 'n':
          out += '\n';
          break;
        case 'r':
          out += '\r';
          break;
        case 't':
          out += '\t';
          break;
        case 'u': {
          unsigned cp = ParseHex4();
          if (cp >= 0xD800 && cp < 0xDC00) {
            if (!Consume("\\u")) Fail("unpaired surrogate in \\u escape");
            unsigned lo = ParseHex4();
            if (lo < 0xDC00 || lo >= 0xE000) Fail("unpaired surrogate in \\u escape");
            cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
          } else if (cp >= 0xDC00 && cp < 0xE000) {
            Fail("unpaired surrogate in \\u escape");
          }
          AppendUtf8(out, cp);
          break;
        }
        default:
          Fail("bad escape in a string");
      }
    }
  }

  double ParseNumber() {
    size_t start = pos_;
    if (s_[pos_] == '-') ++pos_;
    auto digits = [&] {
      size_t d = pos_;
      while (pos_ < s_.size() && s_[pos_] >= '0' && s_[pos_] <= '9') ++pos_;
      return pos_ - d;
    };
    if (pos_ < s_.size() && s_[pos_] == '0') {
      ++pos_;
    } else if (digits() == 0) {
      Fail("malformed number");
    }
    if (pos_ < s_.size() && s_[pos_] == '.') {
      ++pos_;
      if (digits() == 0) Fail("malformed number");
    }
    if (pos_ < s_.size() && (s_[pos_] == 'e' || s_[pos_] == 'E')) {
      ++pos_;
      if (pos_ < s_.size() && (s_[pos_] == '+' || s_[pos_] == '-')) ++pos_;
      if (digits() == 0) Fail("malformed number");
    }
    std::string token(s_.substr(start, pos_ - start));
    errno = 0;
    double v = std::strtod(token.c_str(), nullptr);
    if (!std::isfinite(v) || errno == ERANGE) {
      if (!std::isfinite(v)) Fail("number out of range: " + token);
    }
    return v;
  }

  std::string_view s_;
  const std::string& file_;
  size_t pos_ = 0;
  int line_ = 1;
};

std::string TypeNameWithArticle(JsonNode::Type t) {
  switch (t) {
    case JsonNode::Type::kArray:
    case JsonNode::Type::kObject:
      return std::string("an ") + JsonNode::TypeName(t);
    default:
      return std::string("a ") + JsonNode::TypeName(t);
  }
}

std::string FormatNumber(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace

JsonNode::JsonNode() = default;

const JsonNode* JsonNode::Find(std::string_view key) const {
  for (const auto& m : members) {
    if (m.first == key) return &m.second;
  }
  return nullptr;
}

const char* JsonNode::TypeName(Type t) {
  switch (t) {
    case Type::kNull:
      return "null";
    case Type::kBool:
      return "boolean";
    case Type::kNumber:
      return "number";
    case Type::kString:
      return "string";
    case Type::kArray:
      return "array";
    case Type::kObject:
      return "object";
  }
  return "?";
}

JsonNode ParseJson(std::string_view text, const std::string& file) {
  return Parser(text, file).ParseDocument();
}

JsonNode LoadJsonFile(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    throw InputError(path, 0, "", errno == ENOENT ? "no such file" : std::strerror(errno));
  }
  if (S_ISDIR(st.st_mode)) throw InputError(path, 0, "", "is a directory, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "", "cannot be read (permission denied?)");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(path, 0, "", "read error");
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) {
    throw InputError(path, 0, "", "file is empty");
  }
  return ParseJson(text, path);
}

JsonObjectReader::JsonObjectReader(const JsonNode& node, std::string file, std::string context,
                                   ProblemList& problems)
    : node_(node), file_(std::move(file)), context_(std::move(context)), problems_(problems) {
  used_.assign(node.members.size(), false);
  if (node.type != JsonNode::Type::kObject) {
    ok_ = false;
    problems_.Add(file_, node.line, context_.empty() ? "document" : context_,
                  "expected an object, got " + TypeNameWithArticle(node.type));
  }
}

std::string JsonObjectReader::Field(std::string_view key) const {
  if (context_.empty()) return std::string(key);
  return context_ + "." + std::string(key);
}

bool JsonObjectReader::Has(std::string_view key) const { return node_.Find(key) != nullptr; }

int JsonObjectReader::LineOf(std::string_view key) const {
  for (size_t i = 0; i < node_.members.size(); ++i) {
    if (node_.members[i].first == key) return node_.member_lines[i];
  }
  return node_.line;
}

void JsonObjectReader::Problem(std::string_view key, std::string what) {
  ok_ = false;
  problems_.Add(file_, LineOf(key), key.empty() ? context_ : Field(key), std::move(what));
}

const JsonNode* JsonObjectReader::Get(std::string_view key, bool required, JsonNode::Type type) {
  if (node_.type != JsonNode::Type::kObject) return nullptr;
  for (size_t i = 0; i < node_.members.size(); ++i) {
    if (node_.members[i].first != key) continue;
    used_[i] = true;
    const JsonNode& v = node_.members[i].second;
    if (v.type != type) {
      Problem(key,
              "expected " + TypeNameWithArticle(type) + ", got " + TypeNameWithArticle(v.type));
      return nullptr;
    }
    return &v;
  }
  if (required) {
    ok_ = false;
    problems_.Add(file_, node_.line, Field(key), "missing");
  }
  return nullptr;
}

std::optional<std::string> JsonObjectReader::String(std::string_view key, bool required) {
  const JsonNode* v = Get(key, required, JsonNode::Type::kString);
  if (!v) return std::nullopt;
  return v->string;
}

std::optional<double> JsonObjectReader::Number(std::string_view key, bool required, double lo,
                                               double hi) {
  const JsonNode* v = Get(key, required, JsonNode::Type::kNumber);
  if (!v) return std::nullopt;
  if (!(v->number >= lo && v->number <= hi)) {
    Problem(key, FormatNumber(v->number) + " is outside [" + FormatNumber(lo) + ", " +
                     FormatNumber(hi) + "]");
    return std::nullopt;
  }
  return v->number;
}

std::optional<int> JsonObjectReader::Int(std::string_view key, bool required, int lo, int hi) {
  auto v = Number(key, required, lo, hi);
  if (!v) return std::nullopt;
  if (*v != std::floor(*v)) {
    Problem(key, "expected an integer, got " + FormatNumber(*v));
    return std::nullopt;
  }
  return static_cast<int>(*v);
}

std::optional<bool> JsonObjectReader::Bool(std::string_view key, bool required) {
  const JsonNode* v = Get(key, required, JsonNode::Type::kBool);
  if (!v) return std::nullopt;
  return v->boolean;
}

const JsonNode* JsonObjectReader::Node(std::string_view key, bool required, JsonNode::Type type) {
  return Get(key, required, type);
}

std::optional<std::vector<double>> JsonObjectReader::Numbers(std::string_view key, bool required,
                                                             size_t count, double lo, double hi) {
  const JsonNode* v = Get(key, required, JsonNode::Type::kArray);
  if (!v) return std::nullopt;
  if (v->items.size() != count) {
    Problem(key, "expected " + std::to_string(count) + " numbers, got " +
                     std::to_string(v->items.size()) + " items");
    return std::nullopt;
  }
  std::vector<double> out;
  for (const auto& item : v->items) {
    if (item.type != JsonNode::Type::kNumber) {
      Problem(key, "expected numbers, got " + TypeNameWithArticle(item.type));
      return std::nullopt;
    }
    if (!(item.number >= lo && item.number <= hi)) {
      Problem(key, FormatNumber(item.number) + " is outside [" + FormatNumber(lo) + ", " +
                       FormatNumber(hi) + "]");
      return std::nullopt;
    }
    out.push_back(item.number);
  }
  return out;
}

void JsonObjectReader::Finish() {
  for (size_t i = 0; i < node_.members.size(); ++i) {
    if (!used_[i]) {
      ok_ = false;
      problems_.Add(file_, node_.member_lines[i], Field(node_.members[i].first), "unknown key");
    }
  }
}

}  // namespace simip
