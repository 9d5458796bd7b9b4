#include <cstdio>

#include <compctl/optimizers/registry.hpp>
#include <compctl/tasks/registry.hpp>
#include <compctl/tasks/task_family.hpp>

#include "commands.hpp"

namespace compctl::cli {

void add_list_command(CLI::App& app) {
  CLI::App* command = app.add_subcommand("list", "list the optimisers and tasks, one line each");
  command->callback([] {
    std::printf("optimizers:\n");
    for (const auto& info : registered_optimizers())
      std::printf("  %-30s %s\n", info.name.c_str(), info.summary.c_str());
    std::printf("tasks:\n");
    for (const auto& info : registered_tasks()) std::printf("  %-30s %s\n", info.name.c_str(), info.summary.c_str());
    std::printf("compositional tasks of compare (a new row on a basis trained per trial seed):\n");
    for (const auto& info : task_family_infos()) std::printf("  %-30s %s\n", info.name.c_str(), info.summary.c_str());
  });
}

}  // namespace compctl::cli
