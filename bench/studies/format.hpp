#pragma once
/// Numbers in the studies' tables and messages.
#include <string>

namespace compctl {

/// "%.3g"-style short number for tables; "-" for NaN.
std::string short_number(double x);

}  // namespace compctl
