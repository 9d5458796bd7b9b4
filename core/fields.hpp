#pragma once
/// One field list per settings struct, `template <class V> void visit(S&, V&& v)` calling v("name", s.name[, rule])
/// for each field, gives the struct's JSON writer, its reader (unknown keys, wrong types and broken rules are
/// ConfigErrors naming "<owner>.<name>" and the value) and its range check. docs/settings.md shows an example.
#include <cstdint>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "error.hpp"
#include "json.hpp"

namespace compctl {

/// A condition on a numeric field and the words an error shows when it fails ("must be finite and > 0").
struct Rule {
  std::function<bool(double)> ok;
  std::string text;
};

/// finite and > 0.
Rule positive();
/// finite and >= 0.
Rule non_negative();
/// not inf or nan.
Rule finite();
/// lo <= x <= hi ("must be between lo and hi").
Rule between(double lo, double hi);
/// x >= lo ("must be >= lo", or the caller's words).
Rule at_least(double lo, std::string text = {});
/// lo < x < hi, finite, with the caller's words.
Rule open_interval(double lo, double hi, std::string text);

/// The names of an enum's values, in the order an error lists them: {{"none", E::none}, ...}.
template <typename E>
using EnumNames = std::vector<std::pair<const char*, E>>;

/// A value as a settings error shows it: numbers so that they read back as the same double, text quoted.
std::string setting_text(const nlohmann::json& value);

/// ConfigError "<field>" = value: rule, unless ok.
template <typename T>
void require(bool ok, const std::string& field, const T& value, const std::string& rule) {
  if (!ok) throw ConfigError(field, setting_text(nlohmann::json(value)), rule);
}

/// The machine's physical memory in bytes (what no allocation can exceed).
double physical_memory_bytes();

/// ConfigError field = value: "needs about X GB of memory, this machine has Y GB" (then hint) when bytes is
/// more than the machine's physical memory: checked before allocating, instead of std::bad_alloc naming nothing.
void require_memory(double bytes, const std::string& field, const std::string& value, const std::string& hint);

namespace detail {

template <typename T>
struct is_optional : std::false_type {};
template <typename T>
struct is_optional<std::optional<T>> : std::true_type {};

// One field's value as JSON: infinities as "inf"/"-inf" (JSON has none), unset optionals as null.
template <typename T>
nlohmann::json field_json(const T& value) {
  if constexpr (is_optional<T>::value) {
    return value ? field_json(*value) : nlohmann::json();
  } else if constexpr (std::is_floating_point_v<T>) {
    return double_to_json(value);
  } else {
    return value;
  }
}

template <typename T>
bool integer_fits(const nlohmann::json& j) {
  if (j.is_number_unsigned())
    return j.get<std::uint64_t>() <= static_cast<std::uint64_t>(std::numeric_limits<T>::max());
  const auto v = j.get<std::int64_t>();
  return v >= static_cast<std::int64_t>(std::numeric_limits<T>::min()) &&
         (v < 0 || static_cast<std::uint64_t>(v) <= static_cast<std::uint64_t>(std::numeric_limits<T>::max()));
}

template <typename T>
void read_value(const nlohmann::json& j, const std::string& field, T& target) {
  if constexpr (is_optional<T>::value) {
    if (j.is_null()) {
      target.reset();
      return;
    }
    typename T::value_type value{};
    read_value(j, field, value);
    target = value;
  } else if constexpr (std::is_same_v<T, bool>) {
    if (!j.is_boolean()) throw ConfigError(field, j.dump(), "must be true or false");
    target = j.get<bool>();
  } else if constexpr (std::is_integral_v<T>) {
    // nlohmann converts 2.5 to the int 2 and 1e10 to garbage without complaint; a settings file with either
    // is a mistake worth naming.
    if (!j.is_number_integer()) throw ConfigError(field, j.dump(), "must be an integer");
    if (!integer_fits<T>(j)) throw ConfigError(field, j.dump(), "is out of range");
    target = j.get<T>();
  } else if constexpr (std::is_floating_point_v<T>) {
    if (j.is_number()) {
      target = j.get<T>();
    } else if (j == "inf" || j == "-inf") {
      target = j == "inf" ? std::numeric_limits<T>::infinity() : -std::numeric_limits<T>::infinity();
    } else {
      throw ConfigError(field, j.dump(), "must be a number (or \"inf\", \"-inf\")");
    }
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (!j.is_string()) throw ConfigError(field, j.dump(), "must be a string");
    target = j.get<std::string>();
  } else {
    try {
      target = j.get<T>();
    } catch (const nlohmann::json::exception&) {
      throw ConfigError(field, j.dump(), "has the wrong type");
    }
  }
}

template <typename E>
std::string enum_choices(const EnumNames<E>& names) {
  std::string text = "must be ";
  for (std::size_t i = 0; i < names.size(); ++i)
    text += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + std::string("\"") + names[i].first + "\"";
  return text;
}

template <typename E>
const char* enum_name(E value, const EnumNames<E>& names) {
  for (const auto& [name, e] : names)
    if (e == value) return name;
  return "";
}

// Writes each field into an object.
class FieldWriter {
 public:
  template <typename T>
  void operator()(const char* name, const T& value, const Rule& = {}) {
    json_[name] = field_json(value);
  }
  template <typename E>
  void operator()(const char* name, const E& value, const EnumNames<E>& names) {
    json_[name] = enum_name(value, names);
  }
  nlohmann::json take() { return std::move(json_); }

 private:
  nlohmann::json json_ = nlohmann::json::object();
};

// Reads the fields an object has, remembering every name for the unknown-key check.
class FieldReader {
 public:
  FieldReader(const nlohmann::json& j, const std::string& owner) : j_(j), owner_(owner) {}
  template <typename T>
  void operator()(const char* name, T& target, const Rule& = {}) {
    if (const nlohmann::json* value = find(name)) read_value(*value, owner_ + "." + name, target);
  }
  template <typename E>
  void operator()(const char* name, E& target, const EnumNames<E>& names) {
    const nlohmann::json* value = find(name);
    if (!value) return;
    for (const auto& [text, e] : names)
      if (*value == text) {
        target = e;
        return;
      }
    throw ConfigError(owner_ + "." + name, value->dump(), enum_choices(names));
  }
  const std::vector<std::string>& known() const { return known_; }

 private:
  const nlohmann::json* find(const char* name) {
    known_.push_back(name);
    const auto it = j_.find(name);
    return it == j_.end() ? nullptr : &*it;
  }
  const nlohmann::json& j_;
  const std::string& owner_;
  std::vector<std::string> known_;
};

// Checks each field's rule.
class FieldChecker {
 public:
  explicit FieldChecker(const std::string& owner) : owner_(owner) {}
  template <typename T>
  void operator()(const char* name, const T& value, const Rule& rule = {}) {
    if constexpr (is_optional<T>::value) {
      if (value) (*this)(name, *value, rule);
    } else if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) {
      if (rule.ok) require(rule.ok(static_cast<double>(value)), owner_ + "." + name, value, rule.text);
    }
  }
  template <typename E>
  void operator()(const char*, const E&, const EnumNames<E>&) {}

 private:
  const std::string& owner_;
};

}  // namespace detail

/// Throws ConfigError "<owner>.<key>" for a key of the object j that is not in known (for objects that are read
/// in parts, such as a task family's settings); read_fields() does this itself.
void reject_unknown_keys(const nlohmann::json& j, const std::string& owner, const std::vector<std::string>& known);

/// Every field of s as a JSON object (visit's order).
template <typename S>
nlohmann::json fields_to_json(const S& s) {
  S copy = s;  // visit() takes a mutable reference so that one list serves reading too
  detail::FieldWriter writer;
  visit(copy, writer);
  return writer.take();
}

/// Reads j (an object, or null for all defaults) over s. Throws ConfigError "<owner>.<key>" for a key that
/// is neither in visit's list nor in also_known (keys the caller reads itself), or a value of the wrong type.
/// Does not check the rules: check_fields() does, once the caller has read everything.
template <typename S>
void read_fields(const nlohmann::json& j, const std::string& owner, S& s,
                 const std::vector<std::string>& also_known = {}) {
  if (j.is_null()) return;
  if (!j.is_object()) throw ConfigError(owner, j.dump(), "must be a JSON object");
  detail::FieldReader reader(j, owner);
  visit(s, reader);
  std::vector<std::string> known = reader.known();
  known.insert(known.end(), also_known.begin(), also_known.end());
  reject_unknown_keys(j, owner, known);
}

/// Throws ConfigError "<owner>.<name>" for the first field that breaks its rule.
template <typename S>
void check_fields(const S& s, const std::string& owner) {
  S copy = s;
  detail::FieldChecker checker(owner);
  visit(copy, checker);
}

}  // namespace compctl
