// `compctl bbob`: the real program on a small campaign; COCO's file layout (the bbob logger's .info, .dat,
// .tdat, .rdat as cocopp reads them), the same bytes for any thread count, resume, bad flags.
#include <gtest/gtest.h>

#include <regex>

#include "cli_test_support.hpp"

namespace {

using compctl_cli_test::fresh_dir;
using compctl_cli_test::read_json;
using compctl_cli_test::read_text;
using compctl_cli_test::run_compctl;

const std::string kSmall = " --functions 1,8,15 --dims 2,3 --instances 1-3 --budget-multiplier 500 --quiet";

TEST(BbobCommand, WritesCocoLayoutAndReport) {
  const auto dir = fresh_dir("bbob", "layout");
  const auto outcome = run_compctl("bbob --optimizers cma-es,random-search --threads 2 --out " + dir.string() + kSmall);
  ASSERT_EQ(outcome.exit_code, 0) << outcome.output;
  const auto info = read_text(dir / "coco" / "cma-es" / "bbobexp_f8.info");
  // One block per dimension: header, comment line, data file with instance:evaluations|best f - f_opt entries.
  const std::regex block(
      "suite = 'bbob', funcId = 8, DIM = (2|3), Precision = 1\\.000e-08, algId = 'cma-es', logger = 'bbob', "
      "data_format = 'bbob-new2'\n%[^\n]*\ndata_f8/bbobexp_f8_DIM\\1\\.dat(, "
      "[1-3]:[0-9]+\\|[0-9]\\.[0-9]e[-+][0-9]+){3}\n");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(info, m, block)) << info;
  EXPECT_EQ(std::distance(std::sregex_iterator(info.begin(), info.end(), block), std::sregex_iterator()), 2) << info;

  for (const char* kind : {".dat", ".tdat", ".rdat"}) {
    const auto text = read_text(dir / "coco" / "cma-es" / "data_f8" / (std::string("bbobexp_f8_DIM2") + kind));
    // One header per run (instance), f_opt of the instance in it.
    const std::regex header(
        "% f evaluations \\| g evaluations \\| best noise-free fitness - Fopt \\([-+ "
        "]?[0-9]\\.[0-9]{12}e[-+][0-9]{2}\\) \\+ sum g_i\\+ \\| measured fitness \\| best measured fitness or "
        "single-digit g-values \\| x1 \\| x2\\.\\.\\.\n");
    EXPECT_EQ(std::distance(std::sregex_iterator(text.begin(), text.end(), header), std::sregex_iterator()), 3) << kind;
  }
  // Data lines: evaluations, 0, best - f_opt, f, best f, then x (2 coordinates).
  const auto dat = read_text(dir / "coco" / "cma-es" / "data_f8" / "bbobexp_f8_DIM2.dat");
  const std::regex line(
      "\n1 0 [-+][0-9]\\.[0-9]{9}e[-+][0-9]{2} [-+][0-9]\\.[0-9]{9}e[-+][0-9]{2} [-+][0-9]\\.[0-9]{9}e[-+][0-9]{2} "
      "[-+][0-9]\\.[0-9]{4}e[-+][0-9]{2} [-+][0-9]\\.[0-9]{4}e[-+][0-9]{2}\n");
  EXPECT_TRUE(std::regex_search(dat, line)) << dat.substr(0, 600);

  // Budget: never more than 500 x dimension evaluations logged; the sphere is solved by CMA-ES in 2-D.
  const auto runs = read_json(dir / "bbob-runs.json");
  ASSERT_EQ(runs["runs"].size(), 2u * 3u * 2u * 3u);
  for (const auto& r : runs["runs"]) {
    EXPECT_LE(r["evaluations"].get<int>(), 500 * r["dimension"].get<int>());
    ASSERT_EQ(r["hits"].size(), 51u);
    if (r["optimizer"] == "cma-es" && r["function"] == 1) {
      EXPECT_GT(r["hits"][50].get<int>(), 0) << r.dump();
    }
  }
  EXPECT_NE(read_text(dir / "report.md").find("figures/ecdf_d2_g0.png"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir / "figures" / "ecdf_d3_g4.gp"));
  EXPECT_NE(read_text(dir / "aRT.csv").find("cma-es,1,2,"), std::string::npos);
}

TEST(BbobCommand, SameBytesForAnyThreadCountAndOnResume) {
  const auto one = fresh_dir("bbob", "one"), two = fresh_dir("bbob", "two");
  ASSERT_EQ(run_compctl("bbob --threads 1 --out " + one.string() + kSmall).exit_code, 0);
  ASSERT_EQ(run_compctl("bbob --threads 2 --out " + two.string() + kSmall).exit_code, 0);
  for (const char* file : {"coco/cma-es/bbobexp_f15.info", "coco/cma-es/data_f15/bbobexp_f15_DIM3.dat",
                           "coco/cma-es/data_f15/bbobexp_f15_DIM3.tdat", "bbob-runs.json"})
    EXPECT_EQ(read_text(one / file), read_text(two / file)) << file;
  // Resume: remove one problem's part file; the rerun recomputes only it and gives the same bytes.
  std::filesystem::remove(two / "coco" / "cma-es" / ".parts" / "f8_d3_i2.json");
  const auto resumed = run_compctl("bbob --threads 2 --resume --out " + two.string() + kSmall);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("17 taken from the previous run"), std::string::npos) << resumed.output;
  EXPECT_EQ(read_text(one / "coco/cma-es/data_f8/bbobexp_f8_DIM3.dat"),
            read_text(two / "coco/cma-es/data_f8/bbobexp_f8_DIM3.dat"));
}

TEST(BbobCommand, BadFlagsExitWithCode2BeforeAnyWork) {
  const auto dir = fresh_dir("bbob", "bad");
  for (const std::string flags :
       {"--functions 0-3", "--dims 1", "--instances 3-1", "--optimizers nope", "--budget-multiplier 0",
        "--evaluator gpu", "--optimizer-params '{\"cma-es\":{\"sigma0\":-1}}'"}) {
    const auto outcome = run_compctl("bbob --quiet --out " + dir.string() + " " + flags);
    EXPECT_EQ(outcome.exit_code, 2) << flags << ": " << outcome.output;
    EXPECT_FALSE(std::filesystem::exists(dir)) << flags;
  }
}

}  // namespace
