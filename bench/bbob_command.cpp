// `compctl bbob`: the flags into a BbobSpec, one run_bbob call, then the report.
#include <cstdio>
#include <memory>
#include <sstream>

#include <compctl/core/error.hpp>
#include <compctl/core/stop.hpp>
#include <compctl/studies/output.hpp>

#include <compctl/studies/bbob.hpp>
#include "commands.hpp"
#include "flags.hpp"
#include "problem.hpp"
#include "progress.hpp"

namespace compctl::cli {
namespace {

// "1-5,7,10-12" -> 1 2 3 4 5 7 10 11 12. Throws ConfigError naming the flag.
std::vector<int> integer_list(const Settings& settings, const std::string& key, const std::string& fallback) {
  const std::string text = settings.has(key) && settings.values().at(key).is_number_integer()
                               ? std::to_string(settings.values().at(key).get<long long>())
                               : settings.text(key, fallback);
  std::vector<int> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    if (item.empty()) continue;
    try {
      std::size_t used = 0;
      const int first = std::stoi(item, &used);
      int last = first;
      if (used < item.size()) {
        if (item[used] != '-') throw std::invalid_argument(item);
        std::size_t used2 = 0;
        last = std::stoi(item.substr(used + 1), &used2);
        if (used + 1 + used2 != item.size()) throw std::invalid_argument(item);
      }
      if (last < first || last - first > 100000) throw std::invalid_argument(item);
      for (int v = first; v <= last; ++v) out.push_back(v);
    } catch (const std::logic_error&) {
      throw ConfigError(settings.source(key), text, "must be integers and ranges such as 1-5,7");
    }
  }
  if (out.empty()) throw ConfigError(settings.source(key), text, "must name at least one number");
  return out;
}

struct BbobCommand {
  Flags flags;
  bool resume = false;
  bool quiet = false;

  void run() const {
    const Settings settings = flags.settings();
    BbobSpec spec;
    spec.optimizers = settings.names("optimizers", "cma-es");
    spec.optimizer_params = settings.object("optimizer_params");
    spec.functions = integer_list(settings, "functions", "1-24");
    spec.dimensions = integer_list(settings, "dims", "2,3,5,10,20");
    spec.instances = integer_list(settings, "instances", "1-15");
    spec.budget_multiplier = settings.number("budget_multiplier", 1e4);
    spec.seed = static_cast<std::uint64_t>(settings.integer("seed", 1, 0, INT64_MAX));
    spec.threads = static_cast<int>(settings.integer("threads", 2, 1, 1024));
    spec.out = settings.text("out", "results/bbob");
    spec.resume = resume;
    spec.validate();
    const std::unique_ptr<UnitExecutor> executor = resolve_unit_executor(settings);

    begin_results(spec.out, "bbob");

    Progress progress(quiet);
    BbobResult result;
    try {
      result = run_bbob(
          spec,
          [&](int done, int total) {
            progress.update("bbob: " + std::to_string(done) + "/" + std::to_string(total) + " problems");
          },
          executor.get());
    } catch (const Interrupted& e) {
      end_results(spec.out, "bbob", "interrupted");
      throw Interrupted(std::string(e.what()) + "; " + spec.out + "/" + kStatusFile + " says \"interrupted\"");
    }
    const auto written = write_bbob_report(spec, result, spec.out);
    end_results(spec.out, "bbob", "complete");
    int solved = 0;
    for (const auto& r : result.runs) solved += r.best_delta <= 1e-8;
    std::printf("bbob: %zu problems (%zu optimisers), %d reached f_opt + 1e-8, %.1f s%s\n", result.runs.size(),
                spec.optimizers.size(), solved, result.seconds,
                result.resumed ? (", " + std::to_string(result.resumed) + " taken from the previous run").c_str() : "");
    std::printf("written %s/coco/<optimiser>/ (COCO's bbob format: python -m cocopp %s/coco/*), bbob-runs.json",
                spec.out.c_str(), spec.out.c_str());
    for (const auto& name : written) std::printf(", %s", name.c_str());
    std::printf("\n");
  }
};

}  // namespace

void add_bbob_command(CLI::App& app) {
  auto state = std::make_shared<BbobCommand>();
  CLI::App* command = app.add_subcommand(
      "bbob",
      "COCO's bbob suite (24 functions x dimensions x instances) for any optimisers; COCO-format results, ECDFs, aRT");
  state->flags.add(*command, "optimizers", FlagType::text, "comma-separated optimiser names, default cma-es");
  state->flags.add(*command, "optimizer-params", FlagType::json,
                   "parameters per optimiser, a JSON object keyed by name");
  state->flags.add(*command, "functions", FlagType::text, "bbob functions, e.g. 1-24 (default) or 1,8,15");
  state->flags.add(*command, "dims", FlagType::text, "dimensions, default 2,3,5,10,20");
  state->flags.add(*command, "instances", FlagType::text, "COCO instance numbers, default 1-15");
  state->flags.add(*command, "budget-multiplier", FlagType::number,
                   "evaluations per problem = multiplier x dimension, default 1e4");
  state->flags.add(*command, "seed", FlagType::integer, "seed of every problem's restarts, default 1");
  state->flags.add(*command, "threads", FlagType::integer,
                   "problems run in parallel, default 2 (results do not depend on it)");
  state->flags.add(*command, "evaluator", FlagType::text,
                   "openmp (problems on --threads threads) or mpi (under mpiexec: problems on ranks 1..K-1, one "
                   "each at a time), default openmp");
  state->flags.add(*command, "out", FlagType::text, "results folder, default results/bbob");
  add_config_flag(*command, state->flags);
  command->add_flag("--resume", state->resume, "keep the problems finished by an earlier run into --out, run the rest");
  command->add_flag("--quiet", state->quiet, "no progress line");
  command->callback([state] { state->run(); });
}

}  // namespace compctl::cli
