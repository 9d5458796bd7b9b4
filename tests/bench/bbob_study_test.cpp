// Tests of the bbob study's report as a library call (bench/studies/bbob.hpp): the anchors, published facts
// printed beside our runs, appear where a campaign covers them and say whether our runs agree.
#include <gtest/gtest.h>

#include <compctl/studies/bbob.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;
using compctl::BbobResult;
using compctl::BbobRun;
using compctl::BbobSpec;

std::string report_of(const BbobSpec& spec, const BbobResult& result, const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("bbob_study_" + name);
  fs::remove_all(dir);
  compctl::write_bbob_report(spec, result, dir.string());
  std::ifstream in(dir / "report.md");
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Two instances each of f1 and f10 in 20-D: f1 solved on both, f10 on one of them.
BbobResult runs_of(const std::string& optimizer) {
  BbobResult result;
  for (int f : {1, 10})
    for (int instance : {1, 2}) {
      BbobRun run{optimizer, f, 20, instance, 200000, 0, 1.0, std::vector<std::uint64_t>(51, 0)};
      if (f == 1 || instance == 1) {
        run.hits.assign(51, 1000);
        run.best_delta = 1e-9;
      }
      result.runs.push_back(run);
    }
  return result;
}

BbobSpec spec_of(const std::string& optimizer, double budget_multiplier) {
  BbobSpec spec;
  spec.optimizers = {optimizer};
  spec.functions = {1, 10};
  spec.dimensions = {20};
  spec.instances = {1, 2};
  spec.budget_multiplier = budget_multiplier;
  return spec;
}

TEST(BbobReport, AnchorsSayWhetherOurRunsAgreeWithThePublishedFacts) {
  const std::string report = report_of(spec_of("cma-es", 1e4), runs_of("cma-es"), "agree");
  ASSERT_NE(report.find("## Anchors"), std::string::npos) << report;
  EXPECT_NE(report.find("| cma-es | f1 sphere | 2/2 | agrees |"), std::string::npos) << report;
  EXPECT_NE(report.find("Known, in 20-D: CMA-ES with restarts solves f1"), std::string::npos) << report;
  EXPECT_NE(report.find("| cma-es | f10 ellipsoid-rotated | 1/2 | **differs** |"), std::string::npos) << report;
}

TEST(BbobReport, NoAnchorBelowItsBudgetOrForAnotherOptimizer) {
  EXPECT_EQ(report_of(spec_of("cma-es", 1e3), runs_of("cma-es"), "budget").find("## Anchors"), std::string::npos);
  EXPECT_EQ(report_of(spec_of("random-search", 1e4), runs_of("random-search"), "other").find("## Anchors"),
            std::string::npos);
}

}  // namespace
