#pragma once
/// Names in error messages: the field of a list's element, and a list of names that must not repeat one.
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace compctl {

/// "name[i]": the field of a list's element, as every error message names it.
std::string indexed(std::string_view name, std::size_t i);

/// Throws ConfigError(field, the names joined by commas, "names X twice") at the first name given twice: a
/// name listed twice would count its trials twice.
void require_distinct(const std::vector<std::string>& names, const std::string& field);

}  // namespace compctl
