// What compctl reads is bounded (core/json.hpp): depth, duplicate keys, number range, file size; error messages quote
// a short prefix of a value; unknown names get the closest known one.
#include <gtest/gtest.h>

#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <string>

namespace {

using compctl::ConfigError;

std::string why_of(const std::string& text) {
  try {
    compctl::parse_json(text, "--flag", text);
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "--flag");
    return e.why();
  }
  return "";
}

TEST(ParseJson, RefusesNestingBeyondTheLimitWithoutOverflowingTheStack) {
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  EXPECT_NE(why_of(deep).find("deeper than 512"), std::string::npos);
  const int limit = compctl::kMaxJsonDepth;
  const std::string at_limit = std::string(limit, '[') + std::string(limit, ']');
  EXPECT_EQ(compctl::parse_json(at_limit, "--flag", "").dump().size(), at_limit.size());
  EXPECT_NE(why_of("[" + at_limit + "]").find("deeper"), std::string::npos);
}

TEST(ParseJson, RefusesAKeyGivenTwiceInOneObjectOnly) {
  EXPECT_NE(why_of(R"({"a": 1, "a": 2})").find("\"a\" twice"), std::string::npos);
  EXPECT_NE(why_of(R"({"x": {"b": 1, "b": 1}})").find("\"b\" twice"), std::string::npos);
  // The same key in sibling objects is no duplicate.
  EXPECT_EQ(compctl::parse_json(R"([{"a": 1}, {"a": 2}, {"b": {"a": 3}}])", "--flag", "").size(), 3u);
}

TEST(ParseJson, NamesANumberBeyondADoublesRangeAndASyntaxError) {
  EXPECT_NE(why_of(R"({"n": 1e999})").find("beyond a double's range"), std::string::npos);
  EXPECT_EQ(why_of(R"({"n": 1e999})").find("json.exception"), std::string::npos);
  EXPECT_NE(why_of("{\"n\": ").find("not valid JSON"), std::string::npos);
}

TEST(ReadTextFile, StopsAtTheSizeLimit) {
  try {
    compctl::read_text_file("/dev/zero", "file");
    FAIL() << "/dev/zero was read whole";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("256 MiB"), std::string::npos) << e.what();
    EXPECT_EQ(e.value(), "'/dev/zero'");
  }
}

TEST(QuotedPrefix, CutsALongValue) {
  EXPECT_EQ(compctl::quoted_prefix("short"), "short");
  const std::string cut = compctl::quoted_prefix(std::string(50000000, 'x'));
  EXPECT_LT(cut.size(), 200u);
  EXPECT_NE(cut.find("(50000000 characters)"), std::string::npos);
  const ConfigError e("field", std::string(1000, 'v'), "is bad");
  EXPECT_LT(std::string(e.what()).size(), 200u);
}

TEST(DidYouMean, SuggestsOnlyACloseName) {
  const std::vector<std::string> known{"cma-es", "sep-cma-es", "random-search"};
  EXPECT_EQ(compctl::did_you_mean("cma-se", known), "; did you mean 'cma-es'?");
  EXPECT_EQ(compctl::did_you_mean("cmaes", known), "; did you mean 'cma-es'?");
  EXPECT_EQ(compctl::did_you_mean("nelder-mead", known), "");
  EXPECT_EQ(compctl::did_you_mean("", {}), "");
}

TEST(CountFromJson, RefusesANegativeOrFractionalCount) {
  EXPECT_EQ(compctl::count_from_json(nlohmann::json(7), "n"), 7u);
  EXPECT_THROW(compctl::count_from_json(nlohmann::json(-5), "n"), compctl::StateError);
  EXPECT_THROW(compctl::count_from_json(nlohmann::json(2.5), "n"), compctl::StateError);
}

}  // namespace
