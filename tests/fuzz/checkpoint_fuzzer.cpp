// Fuzz target: the checkpoint files (Checkpoint::open, then the optimiser's load_state as `compctl optimize
// --resume` restores it: the optimiser and task the checkpoint names, built by the factories). The input is the
// file's whole text (sealed where checkpoints carry a checksum, see file_text). A state that is accepted must survive
// its own round trip (save_state, load_state) and, in a few dimensions, give one generation.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <compctl/core/checkpoint.hpp>
#include <compctl/core/json.hpp>
#include <compctl/core/optimizer_registry.hpp>
#include <compctl/optimizers/registry.hpp>
#include <compctl/tasks/registry.hpp>

#include "../../bench/checkpointing.hpp"
#include "fuzz_support.hpp"

namespace {

// One folder per process, its checkpoint file rewritten for every input.
const std::string& folder() {
  static const std::string dir = [] {
    const std::filesystem::path base = std::filesystem::exists("/dev/shm") ? "/dev/shm" : "/tmp";
    std::string pattern = (base / "compctl_fuzz_checkpoint.XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) std::abort();
    return pattern;
  }();
  return dir;
}

// Where the checkpoint carries a checksum (Checkpoint::seal), a mutated input would almost never pass it and reach
// the readers behind it: an input that is a JSON object is sealed first, with this build's format version, as
// write() would have written it. Other inputs are written as they are.
template <class C = compctl::Checkpoint>
std::string file_text(const std::string& input) {
  if constexpr (requires(nlohmann::json j) { C::seal(j); }) {
    try {
      nlohmann::json j = compctl::parse_json(input, "file", "'fuzz input'");
      if (j.is_object()) {
        j["version"] = C::kVersion;
        return C::seal(std::move(j));
      }
    } catch (const compctl::ConfigError&) {
    }
  }
  return input;
}

void resume(const compctl::Checkpoint& checkpoint) {
  const nlohmann::json& identity = checkpoint.identity();
  checkpoint.check_identity(identity);
  compctl::first_difference(identity, checkpoint.settings());
  std::unique_ptr<compctl::Task> task;
  std::unique_ptr<compctl::Optimizer> optimizer;
  std::string name;
  nlohmann::json parameters;
  checkpoint.restore([&](const nlohmann::json& state) {
    task = compctl::task_from_description(identity.at("task"));
    name = identity.at("optimizer").get<std::string>();
    parameters = identity.at("optimizer_parameters");
    optimizer = compctl::make_optimizer(name, task->search_space(), parameters, 1);
    compctl::cli::restore_run_state(state, *optimizer);
  });
  // Outside restore(), which turns every exception into a ConfigError: what follows must not throw at all.
  const nlohmann::json saved = optimizer->save_state();
  const auto again = compctl::make_optimizer(name, task->search_space(), parameters, 1);
  again->load_state(saved);
  if (again->save_state() != saved) {
    std::fprintf(stderr, "fuzz: an optimiser state read back differs from the one saved\n");
    std::abort();
  }
  if (task->dimension() > 16) return;
  const compctl::Population candidates = optimizer->ask();
  if (candidates.size() > 10000) return;
  std::vector<double> fitness;
  for (const compctl::Genotype& x : candidates) fitness.push_back(x.squaredNorm());
  optimizer->tell(candidates, fitness);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool registered = (compctl::register_builtin_optimizers(), true);
  (void)registered;
  {
    const std::string text = file_text(std::string(reinterpret_cast<const char*>(data), size));
    std::ofstream file(folder() + "/" + compctl::Checkpoint::kFileName, std::ios::binary | std::ios::trunc);
    file.write(text.data(), static_cast<std::streamsize>(text.size()));
  }
  compctl::fuzz::expect_clean_refusal([] { resume(compctl::Checkpoint::open(folder(), "optimize")); });
  return 0;
}
