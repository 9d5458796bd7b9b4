#include "output.hpp"

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>

namespace compctl {

void begin_results(const std::string& dir, const std::string& command, const std::string& field) {
  prepare_output_folder(dir, field);
  end_results(dir, command, "running");
  std::error_code ec;
  std::filesystem::remove(std::filesystem::path(dir) / kPartialFile, ec);
}

void end_results(const std::string& dir, const std::string& command, const std::string& status) {
  write_output(dir, kStatusFile, nlohmann::json{{"command", command}, {"status", status}}.dump() + "\n");
}

void write_output(const std::string& dir, const std::string& name, const std::string& text) {
  write_file_atomically((std::filesystem::path(dir) / name).string(), text);
}

void tell(const std::function<void(const std::string&)>& callback, const std::string& text) {
  if (callback) callback(text);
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
