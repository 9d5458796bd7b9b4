#pragma once
/// SubController: one member of a compositional controller, a pure function of its parameters and an input
/// sequence (state owned by the caller, so thread-safe). Kinds "rnn" and "table": docs/compositional.md.
#include <Eigen/Core>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

namespace compctl {

class SubController {
 public:
  virtual ~SubController() = default;

  /// The registry name of the kind ("rnn", "table").
  virtual std::string kind() const = 0;
  /// The kind's settings (sizes, decode), enough for make_sub_controller(kind(), settings()) to rebuild it.
  virtual nlohmann::json settings() const = 0;
  /// Number of input signals per step (0 for a table).
  virtual Eigen::Index input_size() const = 0;
  /// Number of output signals per step: what the gating network mixes.
  virtual Eigen::Index output_size() const = 0;
  /// Genotype length of this sub-controller.
  virtual Eigen::Index parameter_count() const = 0;
  /// Doubles of state (including working space) that step() and respond() need; 0 for a stateless kind.
  virtual Eigen::Index state_size() const = 0;

  /// One time step with the given parameters: reads and updates state (zero at t = 0), writes output.
  /// Sizes are the caller's contract (checked in debug builds only: this is the inner loop).
  virtual void step(const Eigen::Ref<const Eigen::VectorXd>& parameters, Eigen::Ref<Eigen::VectorXd> state,
                    const Eigen::Ref<const Eigen::VectorXd>& input, Eigen::Ref<Eigen::VectorXd> output) const = 0;

  /// The response to a whole input sequence from the zero state: inputs is input_size() x T (column t is
  /// x(t)), outputs is output_size() x T. state is working space of state_size() doubles; its content on
  /// entry does not matter. The default steps through the sequence; kinds override it for speed, giving the
  /// same bits.
  virtual void respond(const Eigen::Ref<const Eigen::VectorXd>& parameters,
                       const Eigen::Ref<const Eigen::MatrixXd>& inputs, Eigen::Ref<Eigen::MatrixXd> outputs,
                       Eigen::Ref<Eigen::VectorXd> state) const;

  /// respond() for each of count parameter vectors (parameter_count() doubles each) to the same inputs;
  /// outputs[c] receives parameters[c]'s response, output_size() x T column-major. Kinds with a batched kernel
  /// override it, with respond()'s bits; the default calls respond().
  virtual void respond_batch(const double* const* parameters, std::size_t count,
                             const Eigen::Ref<const Eigen::MatrixXd>& inputs, double* const* outputs,
                             Eigen::Ref<Eigen::VectorXd> state) const;
  /// How many parameter vectors respond_batch() takes at once to gain from it (1: it gains nothing).
  virtual std::size_t batch_size() const { return 1; }

  virtual std::unique_ptr<SubController> clone() const = 0;

  /// The parameters this object holds (zeros after construction).
  const Eigen::VectorXd& parameters() const { return parameters_; }
  /// Throws ConfigError ("<kind>.parameters") when p has the wrong length.
  void set_parameters(const Eigen::VectorXd& p);

  /// respond() with the held parameters, allocating the outputs and the working space. Throws ConfigError
  /// ("<kind>.inputs") when inputs does not have input_size() rows.
  Eigen::MatrixXd response(const Eigen::MatrixXd& inputs) const;

 protected:
  SubController() = default;
  SubController(const SubController&) = default;
  SubController& operator=(const SubController&) = default;

  /// Derived constructors size the held parameters with this (zeros).
  void reset_parameters(Eigen::Index count) { parameters_ = Eigen::VectorXd::Zero(count); }

 private:
  Eigen::VectorXd parameters_;
};

}  // namespace compctl
