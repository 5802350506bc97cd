#include "core/json_doc.h"

#include <gtest/gtest.h>

#include <string>

#include "core/errors.h"

namespace simip {
namespace {

std::string ParseError(const std::string& text) {
  try {
    ParseJson(text, "doc.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(JsonDoc, ParsesValuesWithLines) {
  const JsonNode root = ParseJson(
      "{\n"
      "  \"a\": 1.5e2,\n"
      "  \"b\": [true, false, null],\n"
      "  \"c\": {\"d\": \"x\\u00e9\\n\\\"\"},\n"
      "  \"e\": -0\n"
      "}\n",
      "doc.json");
  ASSERT_EQ(root.type, JsonNode::Type::kObject);
  EXPECT_EQ(root.line, 1);
  ASSERT_EQ(root.members.size(), 4u);
  EXPECT_EQ(root.members[0].first, "a");  // file order
  EXPECT_EQ(root.member_lines[1], 3);
  EXPECT_DOUBLE_EQ(root.Find("a")->number, 150);
  const JsonNode* b = root.Find("b");
  ASSERT_NE(b, nullptr);
  ASSERT_EQ(b->items.size(), 3u);
  EXPECT_TRUE(b->items[0].boolean);
  EXPECT_EQ(b->items[2].type, JsonNode::Type::kNull);
  EXPECT_EQ(b->line, 3);
  EXPECT_EQ(root.Find("c")->Find("d")->string, "x\xc3\xa9\n\"");
  EXPECT_EQ(root.Find("c")->line, 4);
  EXPECT_EQ(root.Find("zzz"), nullptr);
  EXPECT_EQ(ParseJson("[]", "f").items.size(), 0u);
  EXPECT_EQ(ParseJson(" {} ", "f").members.size(), 0u);
  EXPECT_EQ(ParseJson("\"\\ud83d\\ude00\"", "f").string, "\xf0\x9f\x98\x80");
}

struct Malformed {
  const char* text;
  const char* expected;
};

class JsonMalformed : public ::testing::TestWithParam<Malformed> {};

TEST_P(JsonMalformed, ReportsTheLine) {
  EXPECT_EQ(ParseError(GetParam().text), GetParam().expected);
}

// clang-format off
const Malformed kMalformed[] = {
    {"", "doc.json:1: json: empty document"},
    {"\n\n  ", "doc.json:3: json: empty document"},
    {"{\n\"a\": 1\n", "doc.json:3: json: unexpected end of file in an object"},
    {"{\n\"a\" 1}", "doc.json:2: json: expected ':' after key \"a\""},
    {"{\n\n a: 1}", "doc.json:3: json: expected a quoted key"},
    {"{\"a\": 1,\n\"a\": 2}", "doc.json:2: json: duplicate key \"a\""},
    {"[1,\n2\n3]", "doc.json:3: json: expected ',' or ']' in an array"},
    {"[1,\n2,\n", "doc.json:3: json: unexpected end of file"},
    {"{\"a\": 1 \"b\": 2}", "doc.json:1: json: expected ',' or '}' in an object"},
    {"\n\"abc", "doc.json:2: json: unterminated string"},
    {"\"a\nb\"", "doc.json:1: json: control character in a string"},
    {"\"\\q\"", "doc.json:1: json: bad escape in a string"},
    {"\"\\u12g4\"", "doc.json:1: json: bad \\u escape"},
    {"\"\\u12", "doc.json:1: json: truncated \\u escape"},
    {"\"\\ud800\"", "doc.json:1: json: unpaired surrogate in \\u escape"},
    {"\"\\udc00\"", "doc.json:1: json: unpaired surrogate in \\u escape"},
    {"\n\ntru", "doc.json:3: json: invalid literal"},
    {"nul", "doc.json:1: json: invalid literal"},
    {"-", "doc.json:1: json: malformed number"},
    {"1.", "doc.json:1: json: malformed number"},
    {"1e+", "doc.json:1: json: malformed number"},
    {"01", "doc.json:1: json: unexpected text after the JSON value"},
    {"\n1e400", "doc.json:2: json: number out of range: 1e400"},
    {"NaN", "doc.json:1: json: unexpected character 'N'"},
    {"{} {}", "doc.json:1: json: unexpected text after the JSON value"},
    {"[1,]", "doc.json:1: json: unexpected character ']'"},
    {"\x01", "doc.json:1: json: unexpected character '?'"},
};
// clang-format on

INSTANTIATE_TEST_SUITE_P(Cases, JsonMalformed, ::testing::ValuesIn(kMalformed));

TEST(JsonDoc, DepthLimit) {
  const std::string ok = std::string(64, '[') + std::string(64, ']');
  EXPECT_NO_THROW(ParseJson(ok, "doc.json"));
  const std::string deep = std::string(66, '[') + std::string(66, ']');
  EXPECT_EQ(ParseError(deep), "doc.json:1: json: nesting deeper than 64");
  // Deep enough to overflow a naive recursive parser's stack.
  EXPECT_EQ(ParseError(std::string(100000, '[')), "doc.json:1: json: nesting deeper than 64");
}

TEST(JsonDoc, LoadFileTellsProblemsApart) {
  const std::string dir = std::string(SIMIP_SOURCE_DIR) + "/tests/data/scenes/";
  auto err = [](const std::string& path) -> std::string {
    try {
      LoadJsonFile(path);
    } catch (const InputError& e) {
      return e.what();
    }
    return "(no error)";
  };
  EXPECT_EQ(err(dir + "nope.json"), dir + "nope.json: no such file");
  EXPECT_EQ(err(dir + "empty.json"), dir + "empty.json: file is empty");
  EXPECT_EQ(err(dir + "malformed.json"), dir + "malformed.json:4: json: expected a quoted key");
  EXPECT_EQ(err(dir + "not_object.json"), "(no error)");  // valid JSON; the reader rejects it
}

class ReaderTest : public ::testing::Test {
 protected:
  JsonNode node_ = ParseJson(
      "{\n"
      "  \"s\": \"text\",\n"
      "  \"n\": 2.5,\n"
      "  \"i\": 3,\n"
      "  \"b\": true,\n"
      "  \"v\": [1, 2, 3],\n"
      "  \"extra\": 0\n"
      "}",
      "r.json");
  ProblemList problems_;
};

TEST_F(ReaderTest, TypedReadsAndUnknownKeys) {
  JsonObjectReader r(node_, "r.json", "obj", problems_);
  EXPECT_EQ(r.String("s", true), "text");
  EXPECT_EQ(r.Number("n", true, 0, 10), 2.5);
  EXPECT_EQ(r.Int("i", true, 0, 10), 3);
  EXPECT_EQ(r.Bool("b", true), true);
  EXPECT_EQ(r.Numbers("v", true, 3, 0, 5), (std::vector<double>{1, 2, 3}));
  EXPECT_FALSE(r.String("absent", false).has_value());
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(r.LineOf("b"), 5);
  EXPECT_EQ(r.Field("s"), "obj.s");
  r.Finish();
  EXPECT_FALSE(r.ok());
  try {
    problems_.ThrowIfAny();
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "r.json:7: obj.extra: unknown key");
  }
}

TEST_F(ReaderTest, WrongTypesRangesAndMissing) {
  JsonObjectReader r(node_, "r.json", "", problems_);
  EXPECT_FALSE(r.Number("s", true, 0, 1).has_value());
  EXPECT_FALSE(r.Number("n", true, 0, 1).has_value());
  EXPECT_FALSE(r.Int("n", true, 0, 10).has_value());
  EXPECT_FALSE(r.Numbers("v", true, 2, 0, 5).has_value());
  EXPECT_FALSE(r.String("missing", true).has_value());
  r.Bool("b", true);
  r.Int("i", true, 0, 1);
  r.Number("extra", false, 0, 1);
  r.Finish();
  try {
    problems_.ThrowIfAny();
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "r.json:2: s: expected a number, got a string\n"
              "r.json:3: n: 2.5 is outside [0, 1]\n"
              "r.json:3: n: expected an integer, got 2.5\n"
              "r.json:6: v: expected 2 numbers, got 3 items\n"
              "r.json:1: missing: missing\n"
              "r.json:4: i: 3 is outside [0, 1]");
  }
}

TEST(JsonReader, NotAnObject) {
  ProblemList problems;
  const JsonNode n = ParseJson("\n[1]", "a.json");
  JsonObjectReader r(n, "a.json", "", problems);
  EXPECT_FALSE(r.ok());
  EXPECT_FALSE(r.String("x", true).has_value());
  try {
    problems.ThrowIfAny();
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "a.json:2: document: expected an object, got an array");
  }
}

}  // namespace
}  // namespace simip
