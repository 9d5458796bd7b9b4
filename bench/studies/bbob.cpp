#include "bbob.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <stdexcept>

#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <compctl/core/json.hpp>
#include <compctl/core/names.hpp>
#include <compctl/core/rng.hpp>
#include <compctl/core/run.hpp>
#include <compctl/core/stop.hpp>
#include <compctl/core/units.hpp>
#include <compctl/optimizers/registry.hpp>
#include <compctl/tasks/bbob_task.hpp>

#include "format.hpp"
#include "output.hpp"

namespace compctl {
namespace {

constexpr double kFinalTarget = 1e-8;

std::string printf_text(const char* format, auto... values) {
  char buffer[128];
  std::snprintf(buffer, sizeof buffer, format, values...);
  return buffer;
}

// One problem's log in the format of COCO's bbob logger (data_format bbob-new2): a .dat line each time the
// best f - f_opt passes one of 100 levels per decade (and at evaluation 1), a .tdat line at evaluations
// floor(10^(k/20)) and {1, 2, 5} x dimension x 10^k (and at the last one). Evaluations past the budget
// are not logged: an optimiser may overshoot it by part of a generation.
class CocoLog {
 public:
  CocoLog(double f_opt, int dimension, std::uint64_t budget) : f_opt_(f_opt), n_(dimension), budget_(budget) {
    const auto targets = bbob_targets();
    target_levels_ = targets;
    hits_.assign(targets.size(), 0);
    next_count2_ = static_cast<std::uint64_t>(dimension) * kBases[0];
  }

  void record(const double* x, double f) {
    if (evaluations_ >= budget_) return;
    ++evaluations_;
    const double logged = std::isnan(f) ? 2e21 : std::isinf(f) ? 3e21 : f;
    last_f_ = logged;
    written_last_ = false;
    const double floored = std::max(logged, f_opt_);
    if (evaluations_ == 1 || floored < best_) {
      best_ = floored;
      best_x_.assign(x, x + n_);
      const double delta = best_ - f_opt_;
      for (std::size_t k = 0; k < target_levels_.size(); ++k)
        if (hits_[k] == 0 && delta <= target_levels_[k]) hits_[k] = evaluations_;
      if (level_trigger(delta) || evaluations_ == 1) line(dat_, logged, x);
    }
    if (count_trigger()) {
      line(tdat_, logged, x);
      written_last_ = true;
    }
  }

  // The .tdat line of the last evaluation (COCO writes it when the problem is closed).
  void finish() {
    if (!written_last_ && evaluations_ > 0) line(tdat_, best_, best_x_.data());
    written_last_ = true;
  }

  std::uint64_t evaluations() const { return evaluations_; }
  bool exhausted() const { return evaluations_ >= budget_; }
  double best_delta() const { return evaluations_ == 0 ? INFINITY : best_ - f_opt_; }
  bool solved() const { return evaluations_ > 0 && best_delta() <= kFinalTarget; }
  const std::vector<std::uint64_t>& hits() const { return hits_; }
  const std::string& dat() const { return dat_; }
  const std::string& tdat() const { return tdat_; }

 private:
  static constexpr std::uint64_t kBases[] = {1, 2, 5};

  // COCO's target trigger: a new level ceil(100 log10(delta)), deltas below 1e-8 counting as 1e-8.
  bool level_trigger(double delta) {
    const double value = delta == 0.0 ? kFinalTarget / 10.0 : std::max(delta, kFinalTarget);
    const int level = static_cast<int>(std::ceil(std::log10(value) * 100.0));
    if (level >= level_) return false;
    level_ = level;
    return true;
  }

  bool count_trigger() {
    bool first = false, second = false;
    if (evaluations_ == next_count1_) {
      while (static_cast<std::uint64_t>(std::floor(std::pow(10.0, exponent1_ / 20.0))) <= next_count1_) ++exponent1_;
      next_count1_ = static_cast<std::uint64_t>(std::floor(std::pow(10.0, exponent1_ / 20.0)));
      first = true;
    }
    if (evaluations_ == next_count2_) {
      if (base_index_ + 1 < std::size(kBases)) {
        ++base_index_;
      } else {
        base_index_ = 0;
        ++exponent2_;
      }
      next_count2_ = static_cast<std::uint64_t>(std::pow(10.0, exponent2_) * static_cast<double>(n_) *
                                                static_cast<double>(kBases[base_index_]));
      second = true;
    }
    return first || second;
  }

  void line(std::string& out, double f, const double* x) const {
    out += printf_text("%llu 0 %+10.9e %+10.9e %+10.9e", static_cast<unsigned long long>(evaluations_), best_ - f_opt_,
                       f, best_);
    if (n_ < 22)
      for (int i = 0; i < n_; ++i) out += printf_text(" %+5.4e", x[i]);
    out += "\n";
  }

  double f_opt_;
  int n_;
  std::uint64_t budget_;
  std::uint64_t evaluations_ = 0;
  double best_ = INFINITY, last_f_ = INFINITY;
  std::vector<double> best_x_;
  bool written_last_ = false;
  int level_ = INT_MAX;
  std::uint64_t next_count1_ = 1, next_count2_ = 0;
  int exponent1_ = 0, exponent2_ = 0;
  std::size_t base_index_ = 0;
  std::vector<double> target_levels_;
  std::vector<std::uint64_t> hits_;
  std::string dat_, tdat_;
};

// The bbob task seen through the log: every evaluation, in the order the serial evaluator makes them.
class LoggedTask final : public Task {
 public:
  LoggedTask(const BbobTask& task, CocoLog& log) : task_(task), log_(log) {}
  std::string name() const override { return task_.name(); }
  SearchSpace search_space() const override { return task_.search_space(); }
  double evaluate(const Genotype& x, const EvalContext& context) const override {
    const double f = task_.evaluate(x, context);
    log_.record(x.data(), f);
    return f;
  }
  ThreadSafety thread_safety() const override { return ThreadSafety::none; }
  std::unique_ptr<Task> clone() const override { return std::make_unique<LoggedTask>(task_, log_); }
  nlohmann::json describe() const override { return task_.describe(); }
  std::optional<double> known_optimum() const override { return task_.known_optimum(); }

 private:
  const BbobTask& task_;
  CocoLog& log_;
};

// "nlopt:LN_BOBYQA" -> "nlopt_LN_BOBYQA": a folder name on every file system.
std::string folder_name(const std::string& optimizer) {
  std::string s = optimizer;
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') c = '_';
  return s;
}

std::string header_line(double f_opt) {
  return printf_text("%% f evaluations | g evaluations | best noise-free fitness - Fopt (%13.12e) + sum g_i+ | ",
                     f_opt) +
         "measured fitness | best measured fitness or single-digit g-values | x1 | x2...\n";
}

struct ProblemOutput {
  BbobRun run;
  std::string dat, tdat, rdat, info_entry;
  nlohmann::json to_json() const {
    return {{"run", run.to_json()}, {"dat", dat}, {"tdat", tdat}, {"rdat", rdat}, {"info", info_entry}};
  }
  static ProblemOutput from_json(const nlohmann::json& j) {
    return {BbobRun::from_json(j.at("run")), j.at("dat").get<std::string>(), j.at("tdat").get<std::string>(),
            j.at("rdat").get<std::string>(), j.at("info").get<std::string>()};
  }
};

// One problem with all its restarts; unit: what bbob_unit() writes.
ProblemOutput run_problem(const nlohmann::json& unit) {
  const auto optimizer = unit.at("optimizer").get<std::string>();
  const int function = unit.at("function").get<int>(), dimension = unit.at("dimension").get<int>(),
            instance = unit.at("instance").get<int>();
  const BbobTask base(function, dimension, instance);
  const double f_opt = base.problem().f_opt();
  const auto budget = static_cast<std::uint64_t>(std::llround(unit.at("budget_multiplier").get<double>() * dimension));
  CocoLog log(f_opt, dimension, budget);
  const LoggedTask task(base, log);
  SerialEvaluator evaluator;
  const nlohmann::json& params = unit.at("optimizer_params");
  const std::uint64_t problem_key =
      (static_cast<std::uint64_t>(function) * 100 + static_cast<std::uint64_t>(dimension)) * 100000 +
      static_cast<std::uint64_t>(instance);
  int started = 0;
  while (!log.exhausted() && !log.solved()) {
    const std::uint64_t seed =
        Rng::stream(unit.at("seed").get<std::uint64_t>(), problem_key, static_cast<std::uint64_t>(started)).next();
    auto opt = make_optimizer(optimizer, task.search_space(), params, seed);
    RunOptions options;
    options.budget.max_evaluations = budget - log.evaluations();
    options.budget.target = f_opt + kFinalTarget;
    options.record_history = false;
    const std::uint64_t before = log.evaluations();
    run(*opt, task, evaluator, options);
    ++started;
    if (log.evaluations() == before) break;  // an optimiser that evaluates nothing would restart forever
  }
  log.finish();
  ProblemOutput out;
  out.run = {optimizer,        function,  dimension, instance, log.evaluations(), std::max(0, started - 1),
             log.best_delta(), log.hits()};
  const std::string header = header_line(f_opt);
  out.dat = header + log.dat();
  out.tdat = header + log.tdat();
  out.rdat = header;
  out.info_entry =
      printf_text("%d:%llu|%.1e", instance, static_cast<unsigned long long>(log.evaluations()), log.best_delta());
  return out;
}

struct Job {
  std::string optimizer;
  int function, dimension, instance;
};

std::string part_path(const BbobSpec& spec, const Job& job) {
  return spec.out + "/coco/" + folder_name(job.optimizer) + "/.parts/" +
         printf_text("f%d_d%d_i%d.json", job.function, job.dimension, job.instance);
}

std::vector<int> range(int from, int to) {
  std::vector<int> v;
  for (int i = from; i <= to; ++i) v.push_back(i);
  return v;
}

// Every problem, in the order of the results: optimiser (spec order), function, dimension, instance.
std::vector<Job> jobs_of(const BbobSpec& spec) {
  std::vector<Job> jobs;
  for (const auto& o : spec.optimizers)
    for (int f : spec.functions)
      for (int d : spec.dimensions)
        for (int i : spec.instances) jobs.push_back({o, f, d, i});
  return jobs;
}

// A problem as a unit of work (core/units.hpp): everything run_problem needs, so that it runs the same anywhere.
nlohmann::json bbob_unit(const BbobSpec& spec, const Job& job) {
  return {{"kind", "bbob-problem"},
          {"optimizer", job.optimizer},
          {"optimizer_params", spec.optimizer_params.value(job.optimizer, nlohmann::json::object())},
          {"function", job.function},
          {"dimension", job.dimension},
          {"instance", job.instance},
          {"budget_multiplier", spec.budget_multiplier},
          {"seed", spec.seed}};
}

// A resume: the problems whose part files an earlier run left in out are taken from them.
void read_finished_parts(const BbobSpec& spec, const std::vector<Job>& jobs, std::vector<ProblemOutput>& outputs,
                         std::vector<char>& resumed) {
  for (std::size_t k = 0; k < jobs.size(); ++k) {
    const std::string path = part_path(spec, jobs[k]);
    if (!std::filesystem::exists(path)) continue;
    outputs[k] = ProblemOutput::from_json(read_json_file(path));
    resumed[k] = 1;
  }
}

// Runs the problems not resumed on executor, each saved to its part file as it ends; the first failure (in job
// order) is thrown once all have ended. After a stop request (core/stop.hpp) no problem begins, the ones under
// way end at their next generation without a part file (a resume runs them again), and Interrupted is thrown.
void run_open_jobs(const BbobSpec& spec, const std::vector<Job>& jobs, const std::vector<char>& resumed,
                   std::vector<ProblemOutput>& outputs, UnitExecutor& executor,
                   const std::function<void(int, int)>& progress) {
  std::vector<nlohmann::json> units;
  std::vector<std::size_t> job_of;  // units[u] is jobs[job_of[u]]
  for (std::size_t k = 0; k < jobs.size(); ++k)
    if (!resumed[k]) {
      units.push_back(bbob_unit(spec, jobs[k]));
      job_of.push_back(k);
    }
  std::vector<std::string> errors(jobs.size());
  const int total = static_cast<int>(jobs.size());
  int done = total - static_cast<int>(units.size());
  // Problems are independent and each one's seeds depend on the problem alone, so where and in what order they
  // run does not change a single bit of the results.
  executor.run(units, [&](std::size_t u, UnitOutcome& outcome) {
    const std::size_t k = job_of[u];
    if (!outcome.error.empty()) errors[k] = outcome.error;
    if (outcome.error.empty() && !outcome.interrupted) {
      outputs[k] = ProblemOutput::from_json(outcome.result);
      write_file_atomically(part_path(spec, jobs[k]), outcome.result.dump());
    }
    ++done;
    if (progress) progress(done, total);
  });
  if (stop_requested())
    throw Interrupted("stopped on request; the finished problems are kept in " + spec.out +
                      "/coco/*/.parts, go on with: compctl bbob --resume --out " + spec.out);
  for (std::size_t k = 0; k < jobs.size(); ++k)
    if (!errors[k].empty())
      throw EvaluationError(0, jobs[k].optimizer + " on bbob f" + std::to_string(jobs[k].function) + " " +
                                   std::to_string(jobs[k].dimension) + "-D instance " +
                                   std::to_string(jobs[k].instance) + ": " + errors[k]);
}

// COCO's layout, per optimiser: bbobexp_f<F>.info (one block per dimension) and data_f<F>/bbobexp_f<F>_DIM<n>.dat,
// .tdat, .rdat with one run (instance) after the other.
void write_coco_files(const BbobSpec& spec, const std::vector<Job>& jobs, const std::vector<ProblemOutput>& outputs) {
  for (const auto& o : spec.optimizers)
    for (int f : spec.functions) {
      std::string text;
      for (int d : spec.dimensions) {
        std::string dat, tdat, rdat, entries;
        for (std::size_t k = 0; k < jobs.size(); ++k) {
          const Job& job = jobs[k];
          if (job.optimizer != o || job.function != f || job.dimension != d) continue;
          dat += outputs[k].dat;
          tdat += outputs[k].tdat;
          rdat += outputs[k].rdat;
          entries += ", " + outputs[k].info_entry;
        }
        const std::string dir = spec.out + "/coco/" + folder_name(o) + "/data_f" + std::to_string(f);
        prepare_output_folder(dir);
        const std::string stem = "bbobexp_f" + std::to_string(f) + "_DIM" + std::to_string(d);
        write_output(dir, stem + ".dat", dat);
        write_output(dir, stem + ".tdat", tdat);
        write_output(dir, stem + ".rdat", rdat);
        if (!text.empty()) text += "\n";
        text += printf_text("suite = 'bbob', funcId = %d, DIM = %d, Precision = %.3e, algId = '", f, d, kFinalTarget) +
                o + "', logger = 'bbob', data_format = 'bbob-new2'\n";
        text += "% compctl bbob: " + o + ", independent restarts, budget " + short_number(spec.budget_multiplier) +
                " x dimension, seed " + std::to_string(spec.seed) + "\n";
        text += "data_f" + std::to_string(f) + "/" + stem + ".dat" + entries;
      }
      write_output(spec.out + "/coco/" + folder_name(o), "bbobexp_f" + std::to_string(f) + ".info", text + "\n");
    }
}

// out/bbob-runs.json: every problem's run, what the report is drawn from.
void write_runs_file(const BbobSpec& spec, const std::vector<BbobRun>& runs) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& r : runs) list.push_back(r.to_json());
  write_output(spec.out, "bbob-runs.json",
               nlohmann::json{{"budget_multiplier", spec.budget_multiplier},
                              {"seed", spec.seed},
                              {"targets", bbob_targets()},
                              {"runs", list}}
                       .dump(1) +
                   "\n");
}

}  // namespace

std::vector<double> bbob_targets() {
  std::vector<double> t;
  for (int k = 0; k <= 50; ++k) t.push_back(std::pow(10.0, (10.0 - static_cast<double>(k)) / 5.0));
  return t;
}

nlohmann::json BbobRun::to_json() const {
  return {{"optimizer", optimizer},
          {"function", function},
          {"dimension", dimension},
          {"instance", instance},
          {"evaluations", evaluations},
          {"restarts", restarts},
          {"best_delta", double_to_json(best_delta)},
          {"hits", hits}};
}

BbobRun BbobRun::from_json(const nlohmann::json& j) {
  try {
    BbobRun r;
    r.optimizer = j.at("optimizer").get<std::string>();
    r.function = j.at("function").get<int>();
    r.dimension = j.at("dimension").get<int>();
    r.instance = j.at("instance").get<int>();
    r.evaluations = j.at("evaluations").get<std::uint64_t>();
    r.restarts = j.at("restarts").get<int>();
    r.best_delta = double_from_json(j.at("best_delta"), "best_delta");
    r.hits = j.at("hits").get<std::vector<std::uint64_t>>();
    return r;
  } catch (const nlohmann::json::exception& e) {
    throw StateError(std::string("bbob run: ") + e.what());
  }
}

void BbobSpec::validate() {
  if (functions.empty()) functions = range(1, 24);
  if (instances.empty()) instances = range(1, 15);
  if (optimizers.empty()) throw ConfigError("optimizers", "", "name at least one optimiser");
  require_distinct(optimizers, "optimizers");
  std::vector<std::string> known;
  for (const auto& info : registered_optimizers()) known.push_back(info.name);
  for (const auto& o : optimizers)
    if (std::find(known.begin(), known.end(), o) == known.end())
      throw ConfigError("optimizers", o,
                        "unknown optimiser" + did_you_mean(o, known) + "; `compctl list` shows them all");
  for (int f : functions)
    if (f < 1 || f > 24) throw ConfigError("functions", std::to_string(f), "bbob functions are 1..24");
  for (int d : dimensions)
    if (d < 2 || d > 44) throw ConfigError("dims", std::to_string(d), "must be between 2 and 44");
  if (dimensions.empty()) throw ConfigError("dims", "", "name at least one dimension");
  for (int i : instances)
    if (i < 1 || i > 100000) throw ConfigError("instances", std::to_string(i), "must be between 1 and 100000");
  if (!(budget_multiplier >= 1.0) || !std::isfinite(budget_multiplier))
    throw ConfigError("budget_multiplier", std::to_string(budget_multiplier), "must be a finite number >= 1");
  if (threads < 1) throw ConfigError("threads", std::to_string(threads), "must be at least 1");
  if (out.empty()) throw ConfigError("out", "", "a results folder is required");
  if (!optimizer_params.is_object())
    throw ConfigError("optimizer_params", optimizer_params.dump(), "must be an object keyed by optimiser");
  // Each optimiser built once with its parameters, so that a bad one stops the campaign before any work.
  for (const auto& o : optimizers)
    make_optimizer(o, SearchSpace::unbounded(dimensions.front(), -5.0, 5.0),
                   optimizer_params.value(o, nlohmann::json::object()), seed);
}

nlohmann::json run_bbob_unit(const nlohmann::json& unit) { return run_problem(unit).to_json(); }

BbobResult run_bbob(const BbobSpec& spec, const std::function<void(int, int)>& progress, UnitExecutor* executor) {
  const auto start = std::chrono::steady_clock::now();
  const std::vector<Job> jobs = jobs_of(spec);
  for (const auto& o : spec.optimizers) prepare_output_folder(spec.out + "/coco/" + folder_name(o) + "/.parts");
  std::vector<ProblemOutput> outputs(jobs.size());
  std::vector<char> resumed(jobs.size(), 0);
  if (spec.resume) read_finished_parts(spec, jobs, outputs, resumed);
  ThreadUnitExecutor threads(run_bbob_unit, spec.threads);
  run_open_jobs(spec, jobs, resumed, outputs, executor ? *executor : threads, progress);
  write_coco_files(spec, jobs, outputs);

  BbobResult result;
  for (std::size_t k = 0; k < jobs.size(); ++k) {
    result.runs.push_back(outputs[k].run);
    result.resumed += resumed[k];
  }
  write_runs_file(spec, result.runs);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace compctl
