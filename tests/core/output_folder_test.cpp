// prepare_output_folder(): the one check of an output folder before the work (core/json.hpp).
#include <gtest/gtest.h>
#include <unistd.h>
#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>

namespace compctl {
namespace {

namespace fs = std::filesystem;

TEST(OutputFolder, CreatesTheFolderLeavesNoProbeAndRemovesOnlyDeadProcessesTemporaries) {
  const fs::path dir = fs::temp_directory_path() / ("compctl_output_folder_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  // 999999999 is above any pid_max (2^22), so no process has it; this process's own temporary stays.
  const std::string dead = "run.json.tmp.999999999", alive = "run.json.tmp." + std::to_string(::getpid());
  fs::create_directories(dir);
  for (const auto& name : {dead, alive, std::string("notes.tmp.txt")}) std::ofstream(dir / name) << "x";
  prepare_output_folder((dir / "sub").string());
  EXPECT_TRUE(fs::is_directory(dir / "sub"));
  EXPECT_TRUE(fs::is_empty(dir / "sub"));  // the probe file is gone
  prepare_output_folder(dir.string());
  EXPECT_FALSE(fs::exists(dir / dead));
  EXPECT_TRUE(fs::exists(dir / alive));
  EXPECT_TRUE(fs::exists(dir / "notes.tmp.txt"));
  try {
    prepare_output_folder((dir / alive / "below").string(), "--out");
    ADD_FAILURE() << "a folder under a file was accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "--out");
    EXPECT_NE(std::string(e.what()).find("Not a directory"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace compctl
