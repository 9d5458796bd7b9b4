#include <compctl/core/fields.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>

namespace compctl {
namespace {

enum class Mode { slow, fast };

struct Example {
  int count = 3;
  double rate = 0.5;
  double bound = std::numeric_limits<double>::infinity();
  std::optional<int> size;
  bool flag = false;
  std::string label = "a";
  Mode mode = Mode::slow;
};

template <typename V>
void visit(Example& e, V&& v) {
  v("count", e.count, between(1, 10));
  v("rate", e.rate, positive());
  v("bound", e.bound);
  v("size", e.size, between(2, 100));
  v("flag", e.flag);
  v("label", e.label);
  v("mode", e.mode, EnumNames<Mode>{{"slow", Mode::slow}, {"fast", Mode::fast}});
}

std::string message_of_read(const nlohmann::json& j) {
  try {
    Example e;
    read_fields(j, "example", e);
    check_fields(e, "example");
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

TEST(Fields, WritesEveryFieldAndReadsItBack) {
  Example e;
  e.size = 7;
  e.mode = Mode::fast;
  const nlohmann::json j = fields_to_json(e);
  EXPECT_EQ(j.dump(), R"({"bound":"inf","count":3,"flag":false,"label":"a","mode":"fast","rate":0.5,"size":7})");
  Example back;
  read_fields(j, "example", back);
  EXPECT_EQ(back.size, 7);
  EXPECT_EQ(back.mode, Mode::fast);
  EXPECT_TRUE(std::isinf(back.bound));
  EXPECT_TRUE(fields_to_json(Example{})["size"].is_null());
}

TEST(Fields, MissingFieldsKeepTheirDefaults) {
  Example e;
  read_fields(nlohmann::json::object({{"rate", 2.0}}), "example", e);
  EXPECT_EQ(e.rate, 2.0);
  EXPECT_EQ(e.count, 3);
  read_fields(nlohmann::json(), "example", e);  // null: all defaults
  EXPECT_EQ(e.rate, 2.0);
}

TEST(Fields, ErrorsNameTheFieldAndTheValue) {
  EXPECT_EQ(message_of_read({{"colour", 1}}),
            "'example.colour' = 1: unknown setting; known: count, rate, bound, size, flag, label, mode");
  EXPECT_EQ(message_of_read({{"count", 2.5}}), "'example.count' = 2.5: must be an integer");
  EXPECT_EQ(message_of_read({{"count", 1e10}}), "'example.count' = 10000000000.0: must be an integer");
  EXPECT_EQ(message_of_read({{"count", 10000000000}}), "'example.count' = 10000000000: is out of range");
  EXPECT_EQ(message_of_read({{"count", 11}}), "'example.count' = 11: must be between 1 and 10");
  EXPECT_EQ(message_of_read({{"rate", 0.0}}), "'example.rate' = 0: must be finite and > 0");
  EXPECT_EQ(message_of_read({{"rate", "x"}}), "'example.rate' = \"x\": must be a number (or \"inf\", \"-inf\")");
  EXPECT_EQ(message_of_read({{"size", 1}}), "'example.size' = 1: must be between 2 and 100");
  EXPECT_EQ(message_of_read({{"flag", 1}}), "'example.flag' = 1: must be true or false");
  EXPECT_EQ(message_of_read({{"label", 2}}), "'example.label' = 2: must be a string");
  EXPECT_EQ(message_of_read({{"mode", "medium"}}), "'example.mode' = \"medium\": must be \"slow\" or \"fast\"");
  EXPECT_EQ(message_of_read(nlohmann::json::array()), "'example' = []: must be a JSON object");
  EXPECT_EQ(message_of_read({{"size", nullptr}, {"bound", "-inf"}}), "");
}

TEST(Fields, RequireShowsNumbersExactly) {
  EXPECT_THROW(require(false, "a.b", 0.1, "rule"), ConfigError);
  try {
    require(false, "a.b", 0.1, "must be more");
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "'a.b' = 0.10000000000000001: must be more");
  }
}

}  // namespace
}  // namespace compctl
