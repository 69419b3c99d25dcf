#include "io/json.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace orientrack {
namespace {

using ::testing::HasSubstr;

JsonObject Parse(const std::string& text) {
  JsonObject object;
  std::string error;
  EXPECT_TRUE(ParseJsonObject(text, "test.json", &object, &error)) << error << "\n" << text;
  return object;
}

std::string ParseError(const std::string& text) {
  JsonObject object;
  std::string error;
  EXPECT_FALSE(ParseJsonObject(text, "bad.json", &object, &error)) << "accepted: " << text;
  return error;
}

JsonObject SampleSummary() {
  JsonObject inner;
  inner.Add("iterations", 12).Add("converged", true);
  JsonObject summary;
  summary.Add("backend", "ceres")
      .Add("cost", 0.1)
      .Add("third", 1.0 / 3.0)
      .Add("tiny", 1e-300)
      .Add("negative_zero", -0.0)
      .Add("big_integer", std::numeric_limits<int64_t>::max())
      .Add("small_integer", std::numeric_limits<int64_t>::min())
      .Add("samples", size_t{5645})
      .Add("gyro_bias_rad_s", std::vector<double>{1e-3, -2.5e-4, 0.0})
      .Add("empty_array", std::vector<double>{})
      .Add("solver", inner)
      .Add("empty_object", JsonObject())
      .Add("text", std::string("quote \" backslash \\ tab \t newline \n bell \x07 utf8 \xc3\xa9"))
      .AddNull("nothing");
  return summary;
}

void ExpectSampleSummary(const JsonObject& object) {
  ASSERT_EQ(object.size(), 14u);
  EXPECT_EQ(object.entries()[0].first, "backend");
  EXPECT_EQ(object.entries()[13].first, "nothing");
  EXPECT_EQ(object.Find("backend")->AsString(), "ceres");
  EXPECT_EQ(object.Find("cost")->AsNumber(), 0.1);
  EXPECT_EQ(object.Find("third")->AsNumber(), 1.0 / 3.0);
  EXPECT_EQ(object.Find("tiny")->AsNumber(), 1e-300);
  EXPECT_TRUE(std::signbit(object.Find("negative_zero")->AsNumber()));
  EXPECT_EQ(object.Find("big_integer")->AsInteger(), std::numeric_limits<int64_t>::max());
  EXPECT_EQ(object.Find("small_integer")->AsInteger(), std::numeric_limits<int64_t>::min());
  EXPECT_EQ(object.Find("samples")->AsInteger(), 5645);
  std::vector<double> bias;
  ASSERT_TRUE(object.Find("gyro_bias_rad_s")->GetNumberArray(&bias));
  EXPECT_EQ(bias, (std::vector<double>{1e-3, -2.5e-4, 0.0}));
  std::vector<double> empty;
  ASSERT_TRUE(object.Find("empty_array")->GetNumberArray(&empty));
  EXPECT_TRUE(empty.empty());
  const JsonObject& solver = object.Find("solver")->AsObject();
  EXPECT_EQ(solver.Find("iterations")->AsInteger(), 12);
  EXPECT_TRUE(solver.Find("converged")->AsBool());
  EXPECT_TRUE(object.Find("empty_object")->AsObject().empty());
  EXPECT_EQ(object.Find("text")->AsString(),
            "quote \" backslash \\ tab \t newline \n bell \x07 utf8 \xc3\xa9");
  EXPECT_TRUE(object.Find("nothing")->is_null());
  EXPECT_EQ(object.Find("missing"), nullptr);
}

TEST(JsonObject, OneLineRoundTripKeepsOrderTypesAndExactNumbers) {
  const std::string text = SampleSummary().ToString(/*one_line=*/true);
  EXPECT_EQ(text.find('\n'), std::string::npos) << text;
  ExpectSampleSummary(Parse(text));
}

TEST(JsonObject, IndentedRoundTripGivesTheSameObject) {
  const std::string text = SampleSummary().ToString(/*one_line=*/false);
  EXPECT_NE(text.find("\n  \"backend\": \"ceres\""), std::string::npos) << text;
  EXPECT_NE(text.find("[0.001, -0.00025, 0]"), std::string::npos) << text;
  ExpectSampleSummary(Parse(text));
}

TEST(JsonObject, WritesExpectedText) {
  JsonObject position;
  position.Add("x", 1.5);
  JsonObject object;
  object.Add("name", "a\"b")
      .Add("n", 3)
      .Add("ok", false)
      .Add("v", std::vector<double>{0.1, 2.0})
      .Add("p", position);
  EXPECT_EQ(object.ToString(true),
            R"({"name": "a\"b", "n": 3, "ok": false, "v": [0.1, 2], "p": {"x": 1.5}})");
  EXPECT_EQ(JsonObject().ToString(true), "{}");
}

TEST(JsonObject, NonFiniteNumbersAreWrittenAsNull) {
  JsonObject object;
  object.Add("nan", std::nan(""))
      .Add("inf", std::numeric_limits<double>::infinity())
      .Add("costs", std::vector<double>{1.0, -std::numeric_limits<double>::infinity(), 2.0});
  const std::string text = object.ToString(true);
  EXPECT_EQ(text, R"({"nan": null, "inf": null, "costs": [1, null, 2]})");
  std::vector<double> costs;
  ASSERT_TRUE(Parse(text).Find("costs")->GetNumberArray(&costs));
  ASSERT_EQ(costs.size(), 3u);
  EXPECT_TRUE(std::isnan(costs[1]));
}

TEST(JsonObject, AddingAnExistingKeyReplacesItInPlace) {
  JsonObject object;
  object.Add("a", 1).Add("b", 2).Add("a", "three");
  EXPECT_EQ(object.ToString(true), R"({"a": "three", "b": 2})");
}

TEST(JsonObject, StringsAreEscapedAndInvalidUtf8Replaced) {
  EXPECT_EQ(QuoteJsonString(std::string("\x01\x1f/\r", 4)), R"("\u0001\u001f/\r")");
  EXPECT_EQ(QuoteJsonString("caf\xc3\xa9"), "\"caf\xc3\xa9\"");
  EXPECT_EQ(QuoteJsonString("bad \xff byte"), R"("bad \ufffd byte")");
  EXPECT_EQ(QuoteJsonString("cut \xe2\x82"), R"("cut \ufffd\ufffd")");
  // Whatever goes in, the output parses.
  JsonObject object;
  object.Add("key \xc0\x80", std::string("\xed\xa0\x80 surrogate"));
  const std::string text = object.ToString(true);
  JsonObject parsed;
  std::string error;
  EXPECT_TRUE(ParseJsonObject(text, "x", &parsed, &error)) << error;
}

TEST(JsonObject, FormatsNumbersShortestRoundTrip) {
  EXPECT_EQ(FormatJsonNumber(0.1), "0.1");
  EXPECT_EQ(FormatJsonNumber(2.0), "2");
  EXPECT_EQ(FormatJsonNumber(1e21), "1e+21");
  EXPECT_EQ(FormatJsonNumber(std::nan("")), "null");
  const double value = 1.3e9 + 0.123456789;
  EXPECT_EQ(std::stod(FormatJsonNumber(value)), value);
}

TEST(ParseJsonObject, ReadsEscapesAndSurrogatePairs) {
  const JsonObject object =
      Parse(R"({"s": "\u00e9\ud83d\ude00\/\b\f\n\r\t", "e": -1.5E+2, "z": 0, "f": 0.25e-1})");
  EXPECT_EQ(object.Find("s")->AsString(), "\xc3\xa9\xf0\x9f\x98\x80/\b\f\n\r\t");
  EXPECT_EQ(object.Find("e")->AsNumber(), -150.0);
  EXPECT_TRUE(object.Find("z")->is_integer());
  EXPECT_EQ(object.Find("f")->AsNumber(), 0.025);
  // An integer beyond int64 is still a number.
  EXPECT_EQ(Parse(R"({"n": 123456789012345678901234})").Find("n")->AsNumber(),
            1.2345678901234568e23);
}

TEST(ParseJsonObject, RejectsMalformedInput) {
  const std::vector<std::string> bad = {
      "",
      "   ",
      "[]",
      "\"text\"",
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
      "{\"a\":1,\"a\":2}",
      "{\"a\":[1,2,]}",
      "{\"a\":[1 2]}",
      "{\"a\":{\"b\":}}",
      "/* comment */ {}",
      "{} // comment",
  };
  for (const std::string& text : bad) {
    const std::string error = ParseError(text);
    EXPECT_THAT(error, HasSubstr("bad.json: line ")) << text;
  }
}

TEST(ParseJsonObject, ErrorsGiveLineAndColumn) {
  EXPECT_EQ(ParseError("{\n  \"a\": 1,\n  \"b\": x\n}"),
            "bad.json: line 3, column 8: expected a value, got 'x'");
  EXPECT_THAT(ParseError("{\"a\": 1, \"a\": 2}"), HasSubstr("column 10: duplicate key \"a\""));
}

TEST(ParseJsonObject, DeepNestingIsRejectedWithoutCrashing) {
  const std::string deep_arrays = "{\"a\":" + std::string(1000000, '[');
  EXPECT_THAT(ParseError(deep_arrays), HasSubstr("nesting deeper than"));
  std::string deep_objects = "{";
  for (int k = 0; k < 100000; ++k) deep_objects += "\"a\":{";
  EXPECT_THAT(ParseError(deep_objects), HasSubstr("nesting deeper than"));
  // Exactly at the limit is fine: the top-level object is level 1.
  std::string at_limit = "{\"a\":";
  for (int k = 1; k < kMaxJsonDepth; ++k) at_limit += "[";
  at_limit += "1";
  for (int k = 1; k < kMaxJsonDepth; ++k) at_limit += "]";
  at_limit += "}";
  Parse(at_limit);
  std::string over_limit =
      "{\"a\":" + std::string(kMaxJsonDepth, '[') + "1" + std::string(kMaxJsonDepth, ']') + "}";
  EXPECT_THAT(ParseError(over_limit), HasSubstr("nesting deeper than"));
}

TEST(JsonValue, GetNumberArrayRejectsNonNumbers) {
  const JsonObject object = Parse(R"({"mixed": [1, "two"], "scalar": 3, "nested": [[1]]})");
  std::vector<double> values = {42.0};
  EXPECT_FALSE(object.Find("mixed")->GetNumberArray(&values));
  EXPECT_FALSE(object.Find("scalar")->GetNumberArray(&values));
  EXPECT_FALSE(object.Find("nested")->GetNumberArray(&values));
  EXPECT_EQ(values, std::vector<double>{42.0});  // untouched on failure
  EXPECT_EQ(object.Find("nested")->AsArray()[0].AsArray()[0].AsInteger(), 1);
}

TEST(ReadJsonObjectFile, MissingFileNamesThePath) {
  JsonObject object;
  std::string error;
  EXPECT_FALSE(ReadJsonObjectFile("/nonexistent/summary.json", &object, &error));
  EXPECT_THAT(error, HasSubstr("/nonexistent/summary.json"));
}

}  // namespace
}  // namespace orientrack
