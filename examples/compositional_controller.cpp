// User story: "I have my own motor tasks; learn them one after another with a compositional controller,
// reusing what was learnt, and save the repertoire."
// A task set is an OpenLoopObjective: the input sequence of each task and the loss of an output sequence.
#include <cmath>
#include <cstdio>
#include <numbers>

#include <compctl/core/evaluator.hpp>
#include <compctl/optimizers/registry.hpp>
#include <compctl/tasks/controllers/compositional_controller.hpp>
#include <compctl/tasks/controllers/recurrent_network.hpp>
#include <compctl/tasks/experiments/incremental_learner.hpp>

// Three rhythms to produce from one sine drive: the drive shifted, doubled, and their sum.
class Rhythms : public compctl::OpenLoopObjective {
 public:
  Rhythms() : inputs_(1, kSteps) {
    for (int t = 0; t < kSteps; ++t) inputs_(0, t) = std::sin(phase(t));
  }
  std::size_t task_count() const override { return 3; }
  std::string task_name(std::size_t task) const override { return kNames[task]; }
  const Eigen::MatrixXd& inputs(std::size_t) const override { return inputs_; }
  double output_loss(std::size_t task, const Eigen::Ref<const Eigen::MatrixXd>& outputs) const override {
    double loss = 0.0;
    for (int t = 0; t < kSteps; ++t) loss += std::pow(outputs(0, t) - target(task, t), 2);
    return loss;
  }
  std::unique_ptr<compctl::ControllerObjective> clone() const override { return std::make_unique<Rhythms>(*this); }
  nlohmann::json describe() const override { return {{"name", "rhythms"}, {"steps", kSteps}}; }

  static double target(std::size_t task, int t) {
    const double shifted = 0.8 * std::sin(phase(t) + 0.5), doubled = 0.5 * std::sin(2.0 * phase(t));
    // The sum is a convex combination of the first two, so gating alone can compose it (weights sum to 1).
    return task == 0 ? shifted : task == 1 ? doubled : 0.5 * (shifted + doubled);
  }

 private:
  static constexpr int kSteps = 100;
  static constexpr const char* kNames[] = {"shifted", "doubled", "sum"};
  static double phase(int t) { return t * 2.0 * std::numbers::pi / 50.0; }
  Eigen::MatrixXd inputs_;
};

int main(int argc, char** argv) {
  compctl::register_builtin_optimizers();
  const std::string path = argc > 1 ? argv[1] : "rhythms_controller.json";
  const Rhythms objective;
  compctl::LearnerSettings settings;  // CMA-ES, error threshold 0.9, at most 20000 generations per task
  settings.max_epochs = 3000;
  compctl::OpenMpEvaluator evaluator(2);
  compctl::IncrementalLearner learner(settings, evaluator);

  // Task k trains its own 7-neuron network and gating row k; the networks of tasks < k stay frozen.
  compctl::CompositionalController controller(/*tau=*/4.0);
  const compctl::RecurrentNetwork prototype({.neurons = 7, .inputs = 1, .outputs = 1});
  const auto results = learner.learn_tasks(controller, objective, prototype, /*trial_seed=*/1);
  for (const auto& r : results) {
    std::printf("%-8s error %.3f after %llu generations, gating row:", r.name.c_str(), r.error,
                static_cast<unsigned long long>(r.epochs));
    for (double w : r.gating_weights) std::printf(" %.3f", w);
    std::printf("\n");
  }
  controller.save(path);
  std::printf("saved %s\n", path.c_str());
  bool all_learnt = true;
  for (const auto& r : results) all_learnt = all_learnt && r.reached_threshold;
  return all_learnt ? 0 : 1;
}
