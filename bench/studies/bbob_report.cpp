// write_bbob_report (bbob.hpp): runtime ECDFs, the aRT table and report.md from a bbob campaign.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include <compctl/tasks/bbob_functions.hpp>

#include "bbob.hpp"
#include "format.hpp"
#include "gnuplot.hpp"
#include "output.hpp"

namespace compctl {
namespace {

constexpr const char* kGroupNames[] = {"all functions",         "separable (f1-f5)",
                                       "moderate (f6-f9)",      "ill-conditioned (f10-f14)",
                                       "multi-modal (f15-f19)", "weakly structured (f20-f24)"};

bool in_group(int function, int group) { return group == 0 || BbobFunction::group_of(function) == group; }

// The runtime ECDF of one optimiser: the fraction of (function, instance, target) pairs whose target was
// reached within x evaluations / dimension, as a step curve from 1 to the budget multiplier.
std::string ecdf_data(const std::vector<BbobRun>& runs, double budget_multiplier, std::size_t& pairs,
                      double& final_fraction) {
  std::vector<double> times;
  pairs = 0;
  for (const auto& r : runs)
    for (std::uint64_t hit : r.hits) {
      ++pairs;
      if (hit > 0) times.push_back(static_cast<double>(hit) / r.dimension);
    }
  std::sort(times.begin(), times.end());
  std::string out = "1 0\n";
  for (std::size_t k = 0; k < times.size(); ++k)
    out += std::to_string(std::max(1.0, times[k])) + " " +
           std::to_string(static_cast<double>(k + 1) / static_cast<double>(pairs)) + "\n";
  final_fraction = pairs ? static_cast<double>(times.size()) / static_cast<double>(pairs) : 0.0;
  out += std::to_string(budget_multiplier) + " " + std::to_string(final_fraction) + "\n";
  return out;
}

// aRT at target index k: evaluations of all runs (to the hit, or all of them) / successes.
struct Art {
  double art = INFINITY;
  int successes = 0, runs = 0;
};

Art average_runtime(const std::vector<const BbobRun*>& runs, std::size_t k) {
  Art a;
  double spent = 0.0;
  for (const BbobRun* r : runs) {
    ++a.runs;
    if (r->hits[k] > 0) {
      ++a.successes;
      spent += static_cast<double>(r->hits[k]);
    } else {
      spent += static_cast<double>(r->evaluations);
    }
  }
  if (a.successes > 0) a.art = spent / a.successes;
  return a;
}

std::string file_safe(const std::string& s) {
  std::string out = s;
  for (char& c : out)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-') c = '_';
  return out;
}

// One dimension's and function group's ECDF figure, every optimiser's curve in it; returns its file name in
// figures (.png, or .gp without gnuplot), empty when no run falls in the group.
std::string ecdf_figure(const BbobSpec& spec, const BbobResult& result, int d, int group, const std::string& figures) {
  std::string plots;
  for (const auto& o : spec.optimizers) {
    std::vector<BbobRun> runs;
    for (const auto& r : result.runs)
      if (r.optimizer == o && r.dimension == d && in_group(r.function, group)) runs.push_back(r);
    if (runs.empty()) continue;
    std::size_t pairs = 0;
    double fraction = 0.0;
    const std::string data = "ecdf_d" + std::to_string(d) + "_g" + std::to_string(group) + "_" + file_safe(o) + ".dat";
    write_output(figures, data, ecdf_data(runs, spec.budget_multiplier, pairs, fraction));
    plots += std::string(plots.empty() ? "plot " : ", ") + "'" + data + "' using 1:2 with steps lw 2 title '" + o +
             " (" + short_number(100.0 * fraction) + "%)' noenhanced";
  }
  if (plots.empty()) return "";
  const std::string stem = "ecdf_d" + std::to_string(d) + "_g" + std::to_string(group);
  const std::string script =
      "set title 'bbob " + std::string(kGroupNames[group]) + ", " + std::to_string(d) +
      "-D, 51 targets 10^{2..-8}'\nset logscale x\nset xrange [1:" + short_number(spec.budget_multiplier) +
      "]\nset yrange [0:1]\nset xlabel 'evaluations / dimension'\nset ylabel 'fraction of "
      "(function, instance, target) pairs'\nset key left top\nset grid\n" +
      plots + "\n";
  return stem + (render_figure(figures, stem, script, 700, 500) ? ".png" : ".gp");
}

// The aRT table at the final target 1e-8 (aRT / dimension and successes per optimiser) as markdown; writes
// dir/aRT.csv with the same table in evaluations and aRT to 1e-1.
std::string art_table(const BbobSpec& spec, const BbobResult& result, const std::string& dir) {
  const std::size_t final_target = bbob_targets().size() - 1;
  const std::size_t target_1e_1 = 15;  // 10^(2 - 15/5) = 1e-1
  std::ostringstream md, csv;
  md << "## Average runtime (aRT) to f_opt + 1e-8, in evaluations / dimension, with successes / runs\n\n| f | D |";
  csv << "optimizer,function,dimension,art_evaluations,successes,runs,art_1e-1_evaluations\n";
  for (const auto& o : spec.optimizers) md << " " << o << " |";
  md << "\n|---|---|";
  for (std::size_t o = 0; o < spec.optimizers.size(); ++o) md << "---|";
  md << "\n";
  for (int f : spec.functions)
    for (int d : spec.dimensions) {
      md << "| f" << f << " " << BbobFunction::name_of(f) << " | " << d << " |";
      for (const auto& o : spec.optimizers) {
        std::vector<const BbobRun*> runs;
        for (const auto& r : result.runs)
          if (r.optimizer == o && r.function == f && r.dimension == d) runs.push_back(&r);
        const Art a = average_runtime(runs, final_target);
        const Art loose = average_runtime(runs, target_1e_1);
        md << " " << (a.successes ? short_number(a.art / d) : std::string("inf")) << " (" << a.successes << "/"
           << a.runs << ") |";
        csv << o << "," << f << "," << d << "," << (a.successes ? short_number(a.art) : "inf") << "," << a.successes
            << "," << a.runs << "," << (loose.successes ? short_number(loose.art) : "inf") << "\n";
      }
      md << "\n";
    }
  write_output(dir, "aRT.csv", csv.str());
  return md.str();
}

// Known facts to read our numbers against: what published BBOB results say an optimiser does on a problem
// set, within a budget. CMA-ES with restarts (IPOP and BIPOP, BBOB-2009/2010 workshops) solves these
// functions to 1e-8 in 20-D on all instances within 1e4 x n evaluations.
struct Anchor {
  std::vector<std::string> optimizers;  ///< ours that the fact is about
  int dimension;
  double min_budget_multiplier;  ///< the fact holds at this budget or more
  std::vector<int> functions;
  const char* fact;
};

const std::vector<Anchor>& anchors() {
  static const std::vector<Anchor> list = {
      {{"cma-es", "bipop-cma-es"},
       20,
       1e4,
       {1, 2, 5, 8, 9, 10, 11, 12, 14},
       "CMA-ES with restarts solves f1, f2, f5, f8, f9, f10, f11, f12 and f14 to 1e-8 on every instance within "
       "1e4 x n evaluations (the BBOB-2009/2010 results of IPOP- and BIPOP-CMA-ES)"},
  };
  return list;
}

// The anchors that apply to this campaign, each fact once and then our runs beside it; empty when none applies.
std::string anchor_table(const BbobSpec& spec, const BbobResult& result) {
  const std::size_t final_target = bbob_targets().size() - 1;
  std::ostringstream md;
  for (const Anchor& anchor : anchors()) {
    if (spec.budget_multiplier < anchor.min_budget_multiplier ||
        std::find(spec.dimensions.begin(), spec.dimensions.end(), anchor.dimension) == spec.dimensions.end())
      continue;
    std::ostringstream rows;
    for (const auto& o : spec.optimizers) {
      if (std::find(anchor.optimizers.begin(), anchor.optimizers.end(), o) == anchor.optimizers.end()) continue;
      for (int f : anchor.functions) {
        int solved = 0, runs = 0;
        for (const auto& r : result.runs)
          if (r.optimizer == o && r.function == f && r.dimension == anchor.dimension) {
            ++runs;
            solved += r.hits[final_target] > 0 ? 1 : 0;
          }
        if (runs > 0)
          rows << "| " << o << " | f" << f << " " << BbobFunction::name_of(f) << " | " << solved << "/" << runs << " | "
               << (solved == runs ? "agrees" : "**differs**") << " |\n";
      }
    }
    if (!rows.str().empty())
      md << "Known, in " << anchor.dimension << "-D: " << anchor.fact << ".\n\n| optimiser | function | "
         << "ours: solved to 1e-8 | |\n|---|---|---|---|\n"
         << rows.str() << "\n";
  }
  return md.str().empty() ? "" : "## Anchors: published facts beside our runs\n\n" + md.str();
}

}  // namespace

std::vector<std::string> write_bbob_report(const BbobSpec& spec, const BbobResult& result, const std::string& dir) {
  std::vector<std::string> written;
  const std::string figures = dir + "/figures";
  prepare_output_folder(figures);
  std::ostringstream md;
  md << "# bbob campaign\n\n"
     << "Optimisers: ";
  for (std::size_t o = 0; o < spec.optimizers.size(); ++o) md << (o ? ", " : "") << "`" << spec.optimizers[o] << "`";
  md << ". Functions: " << spec.functions.size() << ", dimensions:";
  for (int d : spec.dimensions) md << " " << d;
  md << ", instances: " << spec.instances.size() << ", budget " << short_number(spec.budget_multiplier)
     << " x dimension evaluations per problem with independent restarts, seed " << spec.seed << ". Wall time "
     << short_number(result.seconds) << " s.\n\n"
     << "Runtime ECDFs: the fraction of (function, instance, target) pairs, 51 targets f - f_opt = 10^2 .. 10^-8, "
        "reached within x evaluations / dimension. Each run counts once (no bootstrapped simulated restarts, unlike "
        "cocopp); the COCO-format data in the optimiser folders gives cocopp's own figures.\n\n";
  for (int d : spec.dimensions) {
    md << "## " << d << "-D\n\n";
    for (int group = 0; group <= 5; ++group) {
      const std::string figure = ecdf_figure(spec, result, d, group, figures);
      if (figure.empty()) continue;
      written.push_back("figures/" + figure);
      if (figure.ends_with(".png")) md << "![" << kGroupNames[group] << ", " << d << "-D](figures/" << figure << ")\n";
    }
    md << "\n";
  }
  md << art_table(spec, result, dir);
  md << "\naRT.csv has the same table in evaluations, and aRT to 1e-1.\n\n"
     << anchor_table(spec, result)
     << "## COCO's format\n\nEach optimiser's folder holds `bbobexp_f<F>.info` and "
        "`data_f<F>/bbobexp_f<F>_DIM<D>.{dat,tdat,rdat}` "
        "as COCO's bbob logger writes them, under coco/; on a machine with cocopp: `python -m cocopp "
     << dir << "/coco/*`.\n";
  write_output(dir, "report.md", md.str());
  written.push_back("aRT.csv");
  written.push_back("report.md");
  return written;
}

}  // namespace compctl
