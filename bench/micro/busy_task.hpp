#pragma once
/// BusyTask: a benchmark task of about 200 microseconds per candidate, the same for every candidate, so that
/// its cost is a property of the code and not of a timer.
#include <compctl/core/task.hpp>
#include <memory>
#include <nlohmann/json.hpp>

namespace compctl::bench {

/// 11800 passes over a 10-vector: 118000 dependent multiply-adds (no FMA: the build uses -ffp-contract=off),
/// about 200 us of CPU time per evaluation on this project's machines (measured once, 130 us for 7680 passes,
/// and scaled); benchmarks report the measured time per item.
class BusyTask final : public Task {
 public:
  static constexpr int kRepetitions = 11800;
  std::string name() const override { return "busy"; }
  SearchSpace search_space() const override { return SearchSpace::unbounded(10, -4, 4); }
  double evaluate(const Genotype& x, const EvalContext&) const override {
    double acc = 0.0;
    for (int r = 0; r < kRepetitions; ++r)
      for (Eigen::Index j = 0; j < x.size(); ++j) acc = acc * 0.999999 + x[j];
    return acc;
  }
  std::unique_ptr<Task> clone() const override { return std::make_unique<BusyTask>(*this); }
  nlohmann::json describe() const override { return {{"name", name()}}; }
};

}  // namespace compctl::bench
