#pragma once
/// The studies' units of work by kind: the one UnitRunner (core/units.hpp) that every MPI rank runs, so that
/// rank 0 can hand any study's units to the others (MpiUnitExecutor).
#include <nlohmann/json.hpp>

namespace compctl {

/// Runs unit by its "kind" ("bbob-problem", "compare-trial", "fit-trial", "fit-sensitivity-trial", "snake-seed");
/// throws ConfigError for an unknown kind.
nlohmann::json run_study_unit(const nlohmann::json& unit);

}  // namespace compctl
