#pragma once
/// Experiment 1's sensitivity table: reached fraction and median epochs of RBM-ES (per sigma2) and CMA-ES (its
/// defaults) over the readings, scratch, on a few functions; `compctl paper` computes it beside experiment 1.
#include <compctl/tasks/experiments/fitting_experiment.hpp>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace compctl {

class UnitExecutor;

/// RBM-ES's fixed sampling variances the table tries: the paper's 0.4, then 10 and 40 times smaller.
inline const std::vector<double> kSensitivityVariances = {0.4, 0.1, 0.01};

/// What a sensitivity table asks for.
struct SensitivitySpec {
  FittingExperiment experiment;       ///< network, threshold, tau; samples, optimiser, functions and limit set per cell
  std::vector<std::string> readings;  ///< names of fitting_readings(); empty: all of them
  std::vector<double> variances = kSensitivityVariances;  ///< RBM-ES's sigma2, one row each
  std::vector<std::string> functions;  ///< learnt from scratch, each on a fresh controller; empty: B1, T1-T4
  int trials = 3;                      ///< per cell, trial i (0-based) uses seed first_seed + i
  std::uint64_t first_seed = 1;
  std::uint64_t max_epochs = 300;  ///< the table's epoch limit per function (a miss counts with it)
  int threads = 2;                 ///< units (a configuration's trial) in parallel; same bits for any count
  /// A resume: per unit (unit_count(), in the order the table runs them), its result from a checkpoint, or nullopt
  /// to run it (read_sensitivity_checkpoint()); empty: start afresh.
  std::vector<std::optional<nlohmann::json>> resume;

  /// The readings and functions as run (the defaults filled in).
  std::vector<std::string> reading_names() const;
  std::vector<std::string> function_names() const;
  /// The optimisers of the rows: rbm-es with each variance, then cma-es with its defaults: {name, parameters}.
  std::vector<std::pair<std::string, nlohmann::json>> optimizers() const;
  /// The units of the table: one per row (reading, then optimiser) and trial.
  std::size_t unit_count() const;
  /// The experiment one row runs under one reading.
  FittingExperiment cell_experiment(const std::string& reading, const std::string& optimizer,
                                    const nlohmann::json& parameters) const;
};

/// One cell: an optimiser configuration under a reading on one function, over the trials.
struct SensitivityCell {
  std::string reading;
  std::string optimizer;                ///< "rbm-es" | "cma-es"
  nlohmann::json optimizer_parameters;  ///< rbm-es: {"variance": sigma2}; cma-es: {} (its defaults)
  std::string function;
  std::vector<std::uint64_t> epochs;  ///< per trial in the order of seeds; a miss: the epochs it used (the limit)
  std::vector<bool> reached;          ///< per trial

  int reached_count() const;
  /// median(epochs), a miss counting with its epochs (the limit).
  double median_epochs() const;
  /// The median is a miss's (at least half the trials missed): a lower bound only.
  bool median_censored() const;
  nlohmann::json to_json() const;
};

/// The table's results.
struct SensitivityResult {
  SensitivitySpec spec;                ///< as run (without resume)
  std::vector<SensitivityCell> cells;  ///< reading, then optimiser (optimizers()' order), then function
  double seconds = 0;

  /// {"settings", "cells": [...]}: what decides the results (without threads and seconds, which do not).
  nlohmann::json to_json() const;
};

/// What sensitivity_study() tells as it goes; each may be empty, and is called by one thread at a time.
struct SensitivityCallbacks {
  std::function<void(const std::string&)> progress;  ///< "k/n" lines as units end
  /// After each unit ends, the whole state ({"units": [result or null, ...]}) for read_sensitivity_checkpoint().
  std::function<void(const nlohmann::json& state)> checkpoint;
};

/// Throws ConfigError naming the field (bad counts, reading, function, variance, resume's size, or the
/// experiment's settings).
void check_sensitivity_spec(const SensitivitySpec& spec);
/// Reads a state that SensitivityCallbacks::checkpoint wrote, for SensitivitySpec::resume. Throws StateError or a
/// JSON error when it does not fit spec.
std::vector<std::optional<nlohmann::json>> read_sensitivity_checkpoint(const SensitivitySpec& spec,
                                                                       const nlohmann::json& state);
/// Runs every cell's trials not in spec.resume (check_sensitivity_spec() first) on spec.threads threads, or on
/// executor when given: the same bits for any thread count, and for a resume as for an uninterrupted run.
SensitivityResult sensitivity_study(const SensitivitySpec& spec, const SensitivityCallbacks& callbacks = {},
                                    UnitExecutor* executor = nullptr);
/// One unit ({"kind": "fit-sensitivity-trial", "experiment", "seed"}): the scratch trial's per-function epochs
/// and reached flags, what run_study_unit runs.
nlohmann::json run_sensitivity_unit(const nlohmann::json& unit);

}  // namespace compctl
