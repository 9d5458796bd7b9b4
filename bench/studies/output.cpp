#include "output.hpp"

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>

namespace compctl {

void prepare_output_folder(const std::string& dir, const std::string& field) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir))
    throw ConfigError(field, "'" + dir + "'",
                      "cannot be created as a folder" + (ec ? ": " + ec.message() : std::string()));
}

void write_output(const std::string& dir, const std::string& name, const std::string& text) {
  write_file_atomically((std::filesystem::path(dir) / name).string(), text);
}

nlohmann::json build_info() {
  return {{"compctl", COMPCTL_VERSION},
          {"compiler", __VERSION__},
          {"eigen", std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "." +
                        std::to_string(EIGEN_MINOR_VERSION)},
#ifdef __AVX512F__
          {"native_avx512", true},
#endif
          {"build_type", COMPCTL_BUILD_TYPE}};
}

}  // namespace compctl
