#pragma once
/// The bbob functions as tasks "bbob:f1" .. "bbob:f24" with settings dimension (2..44, default 10) and
/// instance (COCO's instance number, default 1); initial region [-5, 5]^n, no hard bounds.
#include <memory>
#include <string>
#include <vector>

#include <compctl/core/task.hpp>

#include "bbob_functions.hpp"
#include "registry.hpp"

namespace compctl {

class BbobTask final : public Task {
 public:
  /// Throws ConfigError ("bbob:f<f>.dimension" / ".instance") for settings out of range.
  BbobTask(int function, int dimension, int instance);

  std::string name() const override;
  SearchSpace search_space() const override;
  double evaluate(const Genotype& x, const EvalContext& context) const override;
  std::unique_ptr<Task> clone() const override { return std::make_unique<BbobTask>(*this); }
  nlohmann::json describe() const override;
  std::optional<double> known_optimum() const override { return problem_.f_opt(); }

  const BbobFunction& problem() const { return problem_; }

 private:
  static BbobFunction checked(int function, int dimension, int instance);
  BbobFunction problem_;
};

/// The 24 TaskInfos "bbob:f1" .. "bbob:f24".
std::vector<TaskInfo> bbob_task_infos();

}  // namespace compctl
