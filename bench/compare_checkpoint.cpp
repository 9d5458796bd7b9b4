#include "compare_checkpoint.hpp"

#include <compctl/core/error.hpp>
#include <compctl/core/run.hpp>
#include <optional>

namespace compctl::cli {

void restore_compare(CheckpointSession& session, const ComparePlan& plan, CompareSpec& spec, CompareCheckpoint& state) {
  session.checkpoint().restore([&](const nlohmann::json& saved) {
    for (const auto& j : saved.at("done")) {
      spec.finished.push_back({j.at("optimizer").get<std::string>(), j.at("trial").get<int>(),
                               j.at("seed").get<std::uint64_t>(), RunResult::from_json(j.at("result"))});
      state.done.push_back(j);
    }
    check_compare_finished(plan, spec.finished);
    state.current = saved.at("current");
    if (!state.current.is_null())
      state.resumed_generation = state.current.at("state").at("run").at("generations").get<std::uint64_t>();
  });
}

void add_compare_checkpoint_callbacks(CheckpointSession& session, CompareCheckpoint& state,
                                      CompareCallbacks& callbacks) {
  auto key_of = [](const CompareRun& r) {
    return nlohmann::json{{"optimizer", r.optimizer}, {"trial", r.trial}, {"seed", r.seed}};
  };
  callbacks.resume = [&session, &state](const std::string& name, int trial, Optimizer& optimizer) {
    std::optional<RunResult> resume;
    if (state.current.is_null()) return resume;
    session.checkpoint().restore([&](const nlohmann::json&) {
      if (state.current.at("optimizer") != name || state.current.at("trial") != trial)
        throw StateError("the run under way is " + state.current.at("optimizer").dump() + " trial " +
                         state.current.at("trial").dump() + ", expected " + name + " trial " + std::to_string(trial));
      resume = restore_run_state(state.current.at("state"), optimizer);
    });
    return resume;
  };
  callbacks.generation = [&session, &state, key_of](const CompareRun& run, const RunResult& so_far,
                                                    const Optimizer& o) {
    if (!session.due(so_far.generations) && !(session.active() && so_far.stop_reason == StopReason::interrupted))
      return;
    nlohmann::json under_way = key_of(run);
    under_way["state"] = run_state_json(so_far, o);
    session.write({{"done", state.done}, {"current", under_way}});
  };
  callbacks.finished = [&session, &state, key_of](const CompareRun& run) {
    nlohmann::json finished = key_of(run);
    finished["result"] = run.result.to_json();
    state.done.push_back(finished);  // also without a checkpoint: the partial results of an interruption
    session.write({{"done", state.done}, {"current", nullptr}});
  };
}

}  // namespace compctl::cli
