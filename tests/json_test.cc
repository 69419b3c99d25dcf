#include "io/json.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace orientrack {
namespace {

using nlohmann::ordered_json;
using ::testing::HasSubstr;
using ::testing::StartsWith;

ordered_json Parse(const std::string& text) {
  ordered_json object;
  std::string error;
  EXPECT_TRUE(ParseJsonObject(text, "test.json", &object, &error)) << error << "\n" << text;
  return object;
}

std::string ParseError(const std::string& text) {
  ordered_json object;
  std::string error;
  EXPECT_FALSE(ParseJsonObject(text, "bad.json", &object, &error)) << "accepted: " << text;
  return error;
}

ordered_json SampleSummary() {
  ordered_json summary;
  summary["backend"] = "ceres";
  summary["cost"] = 0.1;
  summary["third"] = 1.0 / 3.0;
  summary["tiny"] = 1e-300;
  summary["negative_zero"] = -0.0;
  summary["big_integer"] = std::numeric_limits<int64_t>::max();
  summary["small_integer"] = std::numeric_limits<int64_t>::min();
  summary["samples"] = size_t{5645};
  summary["gyro_bias_rad_s"] = std::vector<double>{1e-3, -2.5e-4, 0.0};
  summary["empty_array"] = ordered_json::array();
  summary["solver"] = {{"iterations", 12}, {"converged", true}};
  summary["empty_object"] = ordered_json::object();
  summary["text"] = "quote \" backslash \\ tab \t newline \n bell \x07 utf8 \xc3\xa9";
  summary["nothing"] = nullptr;
  return summary;
}

void ExpectSampleSummary(const ordered_json& object) {
  ASSERT_EQ(object.size(), 14u);
  EXPECT_EQ(object.begin().key(), "backend");
  EXPECT_EQ((--object.end()).key(), "nothing");
  EXPECT_EQ(object["backend"], "ceres");
  EXPECT_EQ(object["cost"].get<double>(), 0.1);
  EXPECT_EQ(object["third"].get<double>(), 1.0 / 3.0);
  EXPECT_EQ(object["tiny"].get<double>(), 1e-300);
  EXPECT_TRUE(std::signbit(object["negative_zero"].get<double>()));
  EXPECT_EQ(object["big_integer"].get<int64_t>(), std::numeric_limits<int64_t>::max());
  EXPECT_EQ(object["small_integer"].get<int64_t>(), std::numeric_limits<int64_t>::min());
  size_t samples = 0;
  std::string error;
  EXPECT_TRUE(ReadJsonField(object, "samples", &samples, &error)) << error;
  EXPECT_EQ(samples, 5645u);
  std::vector<double> bias;
  ASSERT_TRUE(ReadJsonField(object, "gyro_bias_rad_s", &bias, &error)) << error;
  EXPECT_EQ(bias, (std::vector<double>{1e-3, -2.5e-4, 0.0}));
  std::vector<double> empty = {1.0};
  ASSERT_TRUE(ReadJsonField(object, "empty_array", &empty, &error)) << error;
  EXPECT_TRUE(empty.empty());
  EXPECT_EQ(object["solver"]["iterations"], 12);
  EXPECT_EQ(object["solver"]["converged"], true);
  EXPECT_TRUE(object["empty_object"].is_object());
  EXPECT_TRUE(object["empty_object"].empty());
  EXPECT_EQ(object["text"], "quote \" backslash \\ tab \t newline \n bell \x07 utf8 \xc3\xa9");
  EXPECT_TRUE(object["nothing"].is_null());
  EXPECT_FALSE(object.contains("missing"));
}

TEST(JsonToText, OneLineRoundTripKeepsOrderTypesAndExactNumbers) {
  const std::string text = JsonToText(SampleSummary(), /*one_line=*/true);
  EXPECT_EQ(text.find('\n'), std::string::npos) << text;
  ExpectSampleSummary(Parse(text));
}

TEST(JsonToText, IndentedRoundTripGivesTheSameObject) {
  const std::string text = JsonToText(SampleSummary(), /*one_line=*/false);
  EXPECT_NE(text.find("\n  \"backend\": \"ceres\""), std::string::npos) << text;
  // Arrays of numbers stay on one line; objects are indented.
  EXPECT_NE(text.find("\"gyro_bias_rad_s\": [0.001, -0.00025, 0.0],\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\"solver\": {\n    \"iterations\": 12,"), std::string::npos) << text;
  EXPECT_NE(text.find("\"empty_array\": [],"), std::string::npos) << text;
  EXPECT_NE(text.find("\"empty_object\": {},"), std::string::npos) << text;
  ExpectSampleSummary(Parse(text));
  EXPECT_EQ(Parse(text), SampleSummary());
}

TEST(JsonToText, WritesExpectedText) {
  ordered_json object;
  object["name"] = "a\"b";
  object["n"] = 3;
  object["ok"] = false;
  object["v"] = std::vector<double>{0.1, 2.0};
  object["p"] = {{"x", 1.5}};
  EXPECT_EQ(JsonToText(object, true),
            R"({"name":"a\"b","n":3,"ok":false,"v":[0.1,2.0],"p":{"x":1.5}})");
  EXPECT_EQ(JsonToText(ordered_json::object(), true), "{}");
}

TEST(JsonToText, NonFiniteNumbersAreWrittenAsNull) {
  ordered_json object;
  object["nan"] = std::nan("");
  object["inf"] = std::numeric_limits<double>::infinity();
  object["costs"] = std::vector<double>{1.0, -std::numeric_limits<double>::infinity(), 2.0};
  const std::string text = JsonToText(object, true);
  EXPECT_EQ(text, R"({"nan":null,"inf":null,"costs":[1.0,null,2.0]})");
  const ordered_json parsed = Parse(text);
  std::vector<double> costs;
  std::string error;
  ASSERT_TRUE(ReadJsonField(parsed, "costs", &costs, &error)) << error;
  ASSERT_EQ(costs.size(), 3u);
  EXPECT_EQ(costs[0], 1.0);
  EXPECT_TRUE(std::isnan(costs[1]));
  double nan = 0.0;
  ASSERT_TRUE(ReadJsonField(parsed, "nan", &nan, &error)) << error;
  EXPECT_TRUE(std::isnan(nan));
}

TEST(JsonToText, NumbersAreShortestRoundTrip) {
  ordered_json object;
  object["tenth"] = 0.1;
  object["big"] = 1e21;
  object["timestamp"] = 1.3e9 + 0.123456789;
  object["third"] = 1.0 / 3.0;
  const std::string text = JsonToText(object, true);
  EXPECT_THAT(text, HasSubstr("\"tenth\":0.1,"));
  EXPECT_THAT(text, HasSubstr("\"big\":1e+21,"));
  EXPECT_THAT(text, HasSubstr("\"third\":0.3333333333333333}"));
  EXPECT_EQ(Parse(text)["timestamp"].get<double>(), 1.3e9 + 0.123456789);
}

TEST(JsonToText, InvalidUtf8IsReplacedAndTheOutputParses) {
  ordered_json object;
  object["bad"] = "bad \xff byte";
  object["key \xc0\x80"] = std::string("\xed\xa0\x80 surrogate");
  object["control"] = std::string("\x01\x1f/\r", 4);
  const std::string text = JsonToText(object, true);
  EXPECT_THAT(text, HasSubstr("\"bad \xef\xbf\xbd byte\""));
  EXPECT_THAT(text, HasSubstr(R"("\u0001\u001f/\r")"));
  Parse(text);
}

TEST(ParseJsonObject, ReadsEscapesAndSurrogatePairs) {
  const ordered_json object =
      Parse(R"({"s": "\u00e9\ud83d\ude00\/\b\f\n\r\t", "e": -1.5E+2, "z": 0, "f": 0.25e-1})");
  EXPECT_EQ(object["s"], "\xc3\xa9\xf0\x9f\x98\x80/\b\f\n\r\t");
  EXPECT_EQ(object["e"].get<double>(), -150.0);
  EXPECT_TRUE(object["z"].is_number_integer());
  EXPECT_EQ(object["f"].get<double>(), 0.025);
  // An integer beyond 64 bits is still a number.
  EXPECT_EQ(Parse(R"({"n": 123456789012345678901234})")["n"].get<double>(), 1.2345678901234568e23);
}

TEST(ParseJsonObject, RejectsMalformedInput) {
  const std::vector<std::string> bad = {
      "",
      "   ",
      "{",
      "{\"a\"",
      "{\"a\":}",
      "{\"a\":1,}",
      "{\"a\":1 \"b\":2}",
      "{,}",
      "{\"a\":01}",
      "{\"a\":1.}",
      "{\"a\":.5}",
      "{\"a\":-}",
      "{\"a\":1e}",
      "{\"a\":+1}",
      "{\"a\":NaN}",
      "{\"a\":Infinity}",
      "{\"a\":1e999}",
      "{\"a\":tru}",
      "{\"a\":nul}",
      "{\"a\":1}x",
      "{\"a\":1}{}",
      "{'a':1}",
      "{a:1}",
      "{\"a\":\"\\x\"}",
      "{\"a\":\"\\u12\"}",
      "{\"a\":\"\\ud800\"}",
      "{\"a\":\"\\ud800\\u0041\"}",
      "{\"a\":\"\\udc00\"}",
      "{\"a\":\"unterminated}",
      std::string("{\"a\":\"nul\0\"}", 11),
      "{\"a\":\"tab\tinside\"}",
      "{\"a\":\"\xff\"}",
      "{\"a\":\"\xc0\xaf\"}",
      "{\"a\":[1,2,]}",
      "{\"a\":[1 2]}",
      "{\"a\":{\"b\":}}",
      "/* comment */ {}",
      "{} // comment",
  };
  for (const std::string& text : bad) {
    EXPECT_THAT(ParseError(text), StartsWith("bad.json: ")) << text;
  }
}

TEST(ParseJsonObject, TopLevelMustBeAnObject) {
  EXPECT_EQ(ParseError("[]"), "bad.json: the top level must be an object, got an array");
  EXPECT_EQ(ParseError("\"text\""), "bad.json: the top level must be an object, got a string");
  EXPECT_EQ(ParseError("3"), "bad.json: the top level must be an object, got a number");
}

TEST(ParseJsonObject, ErrorsGiveTheBytePosition) {
  const std::string error = ParseError("{\n  \"a\": 1,\n  \"b\": x\n}");
  EXPECT_THAT(error, StartsWith("bad.json: byte 20: "));
  EXPECT_THAT(error, HasSubstr("line 3, column 8"));
}

TEST(ParseJsonObject, RejectsDuplicateKeysAtAnyLevel) {
  EXPECT_EQ(ParseError(R"({"a": 1, "a": 2})"), "bad.json: duplicate key \"a\"");
  EXPECT_EQ(ParseError(R"({"a": {"b": 1, "c": [{"d": 0, "d": 1}]}})"),
            "bad.json: duplicate key \"d\"");
  // The same key in different objects is fine.
  const ordered_json object = Parse(R"({"a": {"a": 1}, "b": [{"a": 2}, {"a": 3}]})");
  EXPECT_EQ(object["b"][1]["a"], 3);
}

TEST(ParseJsonObject, DeepNestingIsRejectedWithoutCrashing) {
  const std::string deep_arrays = "{\"a\":" + std::string(1000000, '[');
  EXPECT_THAT(ParseError(deep_arrays), HasSubstr("nesting deeper than 64 levels"));
  std::string deep_objects = "{";
  for (int k = 0; k < 100000; ++k) deep_objects += "\"a\":{";
  EXPECT_THAT(ParseError(deep_objects), HasSubstr("nesting deeper than 64 levels"));
  // Exactly at the limit is fine: the top-level object is level 1.
  std::string at_limit = "{\"a\":";
  for (int k = 1; k < kMaxJsonDepth; ++k) at_limit += "[";
  at_limit += "1";
  for (int k = 1; k < kMaxJsonDepth; ++k) at_limit += "]";
  at_limit += "}";
  Parse(at_limit);
  const std::string over_limit =
      "{\"a\":" + std::string(kMaxJsonDepth, '[') + "1" + std::string(kMaxJsonDepth, ']') + "}";
  EXPECT_THAT(ParseError(over_limit), HasSubstr("nesting deeper than 64 levels"));
}

TEST(ReadJsonField, ErrorsNameTheKeyAndTheType) {
  const ordered_json object =
      Parse(R"({"mixed": [1, "two"], "scalar": 3, "negative": -2, "fraction": 2.5,
                "text": "x", "flag": true, "huge": 1e300})");
  std::string error;
  std::vector<double> values = {42.0};
  EXPECT_FALSE(ReadJsonField(object, "mixed", &values, &error));
  EXPECT_EQ(error, "key 'mixed': element 1: expected a number, got a string");
  EXPECT_FALSE(ReadJsonField(object, "scalar", &values, &error));
  EXPECT_EQ(error, "key 'scalar': expected an array of numbers, got a number");
  EXPECT_EQ(values, std::vector<double>{42.0});  // untouched on failure
  EXPECT_FALSE(ReadJsonField(object, "absent", &values, &error));
  EXPECT_EQ(error, "key 'absent': missing");

  size_t count = 7;
  EXPECT_FALSE(ReadJsonField(object, "negative", &count, &error));
  EXPECT_THAT(error, HasSubstr("key 'negative': -2 is out of range"));
  EXPECT_FALSE(ReadJsonField(object, "fraction", &count, &error));
  EXPECT_EQ(error, "key 'fraction': expected an unsigned integer, got a number");
  int integer = 0;
  EXPECT_TRUE(ReadJsonField(object, "negative", &integer, &error)) << error;
  EXPECT_EQ(integer, -2);
  EXPECT_FALSE(ReadJsonField(object, "huge", &integer, &error));
  EXPECT_EQ(error, "key 'huge': expected an integer, got a number");
  bool flag = false;
  EXPECT_FALSE(ReadJsonField(object, "text", &flag, &error));
  EXPECT_EQ(error, "key 'text': expected a boolean, got a string");
  EXPECT_TRUE(ReadJsonField(object, "flag", &flag, &error));
  EXPECT_TRUE(flag);
  std::string text;
  EXPECT_FALSE(ReadJsonField(object, "flag", &text, &error));
  EXPECT_EQ(error, "key 'flag': expected a string, got a boolean");
  double number = 0.0;
  EXPECT_FALSE(ReadJsonField(object, "text", &number, &error));
  EXPECT_EQ(error, "key 'text': expected a number, got a string");
  EXPECT_EQ(count, 7u);
}

TEST(ReadJsonObjectFile, MissingFileNamesThePath) {
  ordered_json object;
  std::string error;
  EXPECT_FALSE(ReadJsonObjectFile("/nonexistent/summary.json", &object, &error));
  EXPECT_THAT(error, HasSubstr("/nonexistent/summary.json"));
}

}  // namespace
}  // namespace orientrack
