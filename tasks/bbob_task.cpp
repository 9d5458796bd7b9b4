#include "bbob_task.hpp"

#include <compctl/core/error.hpp>

namespace compctl {
namespace {

std::string task_name(int function) { return "bbob:f" + std::to_string(function); }

int read_int(const nlohmann::json& settings, const std::string& owner, const char* field, int fallback) {
  const auto it = settings.find(field);
  if (it == settings.end()) return fallback;
  if (!it->is_number_integer()) throw ConfigError(owner + "." + field, it->dump(), "must be an integer");
  return it->get<int>();
}

}  // namespace

BbobFunction BbobTask::checked(int function, int dimension, int instance) {
  const std::string owner = task_name(function);
  if (dimension < 2 || dimension > 44)
    throw ConfigError(owner + ".dimension", std::to_string(dimension),
                      "must be between 2 and 44 (COCO's bbob rotations)");
  if (instance < 1 || instance > 100000)
    throw ConfigError(owner + ".instance", std::to_string(instance), "must be between 1 and 100000");
  return BbobFunction(function, dimension, instance);
}

BbobTask::BbobTask(int function, int dimension, int instance) : problem_(checked(function, dimension, instance)) {}

std::string BbobTask::name() const { return task_name(problem_.function()); }

SearchSpace BbobTask::search_space() const { return SearchSpace::unbounded(problem_.dimension(), -5.0, 5.0); }

double BbobTask::evaluate(const Genotype& x, const EvalContext&) const {
  if (x.size() != problem_.dimension())
    throw std::invalid_argument(name() + ": genotype of dimension " + std::to_string(x.size()) + ", expected " +
                                std::to_string(problem_.dimension()));
  return problem_(x.data());
}

nlohmann::json BbobTask::describe() const {
  return {{"name", name()}, {"dimension", problem_.dimension()}, {"instance", problem_.instance()}};
}

std::vector<TaskInfo> bbob_task_infos() {
  std::vector<TaskInfo> all;
  for (int f = 1; f <= 24; ++f) {
    const std::string owner = task_name(f);
    all.push_back(
        {owner,
         std::string("COCO bbob f") + std::to_string(f) + " (" + BbobFunction::name_of(f) +
             "); settings dimension, instance",
         [f, owner](const nlohmann::json& s) -> std::unique_ptr<Task> {
           for (const auto& [key, value] : s.items())
             if (key != "dimension" && key != "instance")
               throw ConfigError(owner + "." + key, value.dump(), "unknown setting; known: dimension, instance");
           return std::make_unique<BbobTask>(f, read_int(s, owner, "dimension", 10), read_int(s, owner, "instance", 1));
         }});
  }
  return all;
}

}  // namespace compctl
