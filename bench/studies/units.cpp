#include "units.hpp"

#include <compctl/core/error.hpp>

#include "bbob.hpp"
#include "compare.hpp"
#include "fit.hpp"
#include "sensitivity.hpp"
#include "snake.hpp"

namespace compctl {

nlohmann::json run_study_unit(const nlohmann::json& unit) {
  const std::string kind = unit.value("kind", "");
  if (kind == "bbob-problem") return run_bbob_unit(unit);
  if (kind == "compare-trial") return run_compare_unit(unit);
  if (kind == "fit-sensitivity-trial") return run_sensitivity_unit(unit);
  if (kind == "fit-trial") return run_fit_trial_unit(unit);
  if (kind == "snake-seed") return run_snake_seed_unit(unit);
  throw ConfigError("unit.kind", "'" + kind + "'", "is not a kind of unit this compctl knows");
}

}  // namespace compctl
