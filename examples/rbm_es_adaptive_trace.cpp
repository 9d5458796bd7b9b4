// The adapted quantities of rbm-es-adaptive over generations, for docs/rbm-es-adaptive-trace.gp:
//   example_rbm_es_adaptive_trace OUT_DIR [SEED [fit:NAME ...]]
// writes OUT_DIR/<problem>.dat (generation, evaluations, best fitness, sigma * min d, sigma * max d, hidden
// activity) and OUT_DIR/<problem>-end.dat (coordinate, final m_i, final sigma * d_i) for ellipsoid-20 (to 1e-8)
// and each fit task from scratch (to the 0.9 threshold or 20000 generations; default fit:B1).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <compctl/core/evaluator.hpp>
#include <compctl/core/run.hpp>
#include <compctl/optimizers/rbm_es_adaptive.hpp>
#include <compctl/tasks/task_family.hpp>
#include <compctl/tasks/test_functions.hpp>

namespace {

void trace(const compctl::Task& task, double target, std::uint64_t max_generations, std::uint64_t seed,
           const std::string& file) {
  compctl::RbmEsAdaptive es(task.search_space(), {}, seed);
  std::ofstream out(file);
  out << "# generation evaluations best sigma*min(d) sigma*max(d) hidden_activity\n";
  compctl::RunOptions options;
  options.budget.target = target;
  options.budget.max_generations = max_generations;
  options.record_history = false;
  options.callbacks.push_back([&](const compctl::GenerationRecord& r, const compctl::Optimizer&) {
    out << r.generation << ' ' << r.evaluations << ' ' << r.best_fitness << ' ' << es.sigma() * es.scales().minCoeff()
        << ' ' << es.sigma() * es.scales().maxCoeff() << ' ' << es.hidden_activity() << '\n';
    return true;
  });
  compctl::SerialEvaluator evaluator;
  const compctl::RunResult r = compctl::run(es, task, evaluator, options);
  std::ofstream end(file.substr(0, file.size() - 4) + "-end.dat");
  end << "# coordinate m sigma*d\n";
  for (Eigen::Index i = 0; i < es.mean().size(); ++i)
    end << i << ' ' << es.mean()[i] << ' ' << es.sigma() * es.scales()[i] << '\n';
  std::printf("%s: best %g after %llu evaluations (%s)\n", file.c_str(), r.best.fitness,
              static_cast<unsigned long long>(r.evaluations), std::string(compctl::stop_name(r.stop_reason)).c_str());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR [SEED]\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) {
    std::fprintf(stderr, "%s: cannot create %s: %s\n", argv[0], dir.c_str(), error.message().c_str());
    return 2;
  }
  const std::uint64_t seed = argc > 2 ? std::stoull(argv[2]) : 1;
  compctl::TestFunctionSettings s;
  s.dimension = 20;
  s.init_lower = -4;
  s.init_upper = 4;
  trace(compctl::TestFunction(compctl::TestFunctionKind::ellipsoid, s), 1e-8, 1000000, seed, dir + "/ellipsoid-20.dat");
  compctl::SerialEvaluator evaluator;
  std::vector<std::string> fits(argv + std::min(argc, 3), argv + argc);
  if (fits.empty()) fits = {"fit:B1"};
  for (const std::string& name : fits) {
    const auto family = compctl::make_task_family(name, {{"basis", "none"}});
    std::string stem = name;
    std::replace(stem.begin(), stem.end(), ':', '-');
    trace(*family->problem(seed, evaluator).task, 0.9, 20000, seed, dir + "/" + stem + ".dat");
  }
  return 0;
}
