#include "recurrent_network.hpp"

#include <algorithm>
#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/fields.hpp>

#include "detail/rnn_batch.hpp"

namespace compctl {
namespace {

// One update of every neuron: next = tanh(v prev + u x). Shared by step() and respond() so the two give
// the same bits. Raw pointers: this is the innermost loop of every fitting run.
inline void update(const double* u, const double* v, int n, int inputs, const double* prev, const double* x,
                   double* next) {
  for (int i = 0; i < n; ++i) {
    const double* vi = v + static_cast<std::ptrdiff_t>(i) * n;
    const double* ui = u + static_cast<std::ptrdiff_t>(i) * inputs;
    double a = 0.0;
    for (int j = 0; j < n; ++j) a += vi[j] * prev[j];
    for (int k = 0; k < inputs; ++k) a += ui[k] * x[k];
    next[i] = std::tanh(a);
  }
}

// respond() of an N-neuron network, N known at compile time: no state memory, the sums in registers, the loops
// unrolled, the recurrent weights transposed so that the sums of all neurons advance together; every neuron's
// sum still takes update()'s terms in update()'s order, so the bits are update()'s. detail::respond7_batch()
// does the same arithmetic for eight networks at once.
template <int N>
void respond_fixed(const double* u, const double* v, int inputs, const double* x, Eigen::Index x_stride,
                   Eigen::Index steps, int outputs, double* out, Eigen::Index out_stride) {
  double vt[N][N];  // vt[j][i] = v_ij
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) vt[j][i] = v[i * N + j];
  double prev[N] = {};
  for (Eigen::Index t = 0; t < steps; ++t) {
    const double* xt = x + t * x_stride;
    double a[N] = {};
    for (int j = 0; j < N; ++j)
      for (int i = 0; i < N; ++i) a[i] += vt[j][i] * prev[j];
    for (int k = 0; k < inputs; ++k)
      for (int i = 0; i < N; ++i) a[i] += u[i * inputs + k] * xt[k];
    for (int i = 0; i < N; ++i) prev[i] = std::tanh(a[i]);
    for (int m = 0; m < outputs; ++m) out[t * out_stride + m] = prev[m];
  }
}

}  // namespace

// The settings' one field list (core/fields.hpp).
template <typename V>
void visit(RecurrentNetworkSettings& s, V&& v) {
  v("neurons", s.neurons, between(1, 4096));
  v("inputs", s.inputs, between(0, 4096));
  v("outputs", s.outputs);
}

void RecurrentNetworkSettings::validate(const std::string& owner) const {
  check_fields(*this, owner);
  require(outputs >= 1 && outputs <= neurons, owner + ".outputs", outputs,
          "must be between 1 and the number of neurons (" + std::to_string(neurons) + ")");
}

RecurrentNetworkSettings RecurrentNetworkSettings::from_json(const nlohmann::json& j, const std::string& owner) {
  if (!j.is_object()) throw ConfigError(owner, j.dump(), "network settings must be a JSON object");
  RecurrentNetworkSettings s;
  read_fields(j, owner, s);
  s.validate(owner);
  return s;
}

nlohmann::json RecurrentNetworkSettings::to_json() const { return fields_to_json(*this); }

Eigen::Index RecurrentNetworkSettings::parameter_count() const {
  const Eigen::Index n = neurons;
  return n * inputs + n * n;
}

RecurrentNetwork::RecurrentNetwork(RecurrentNetworkSettings settings) : settings_(settings) {
  settings_.validate();
  reset_parameters(settings_.parameter_count());
}

void RecurrentNetwork::step(const Eigen::Ref<const Eigen::VectorXd>& parameters, Eigen::Ref<Eigen::VectorXd> state,
                            const Eigen::Ref<const Eigen::VectorXd>& input, Eigen::Ref<Eigen::VectorXd> output) const {
  const int n = settings_.neurons;
  eigen_assert(parameters.size() == parameter_count() && state.size() == state_size());
  const double* u = parameters.data();
  const double* v = u + Eigen::Index{n} * settings_.inputs;
  double* prev = state.data();
  double* next = prev + n;
  update(u, v, n, settings_.inputs, prev, input.data(), next);
  for (int i = 0; i < n; ++i) prev[i] = next[i];
  for (int m = 0; m < settings_.outputs; ++m) output[m] = prev[m];
}

void RecurrentNetwork::respond(const Eigen::Ref<const Eigen::VectorXd>& parameters,
                               const Eigen::Ref<const Eigen::MatrixXd>& inputs, Eigen::Ref<Eigen::MatrixXd> outputs,
                               Eigen::Ref<Eigen::VectorXd> state) const {
  const int n = settings_.neurons;
  eigen_assert(parameters.size() == parameter_count() && state.size() == state_size());
  eigen_assert(inputs.rows() == settings_.inputs && outputs.rows() == settings_.outputs &&
               outputs.cols() == inputs.cols());
  const double* u = parameters.data();
  const double* v = u + Eigen::Index{n} * settings_.inputs;
  // The paper's size (the default) has a kernel of its own: the same bits, faster (docs/function-fitting.md).
  if (n == 7) {
    respond_fixed<7>(u, v, settings_.inputs, inputs.data(), inputs.outerStride(), inputs.cols(), settings_.outputs,
                     outputs.data(), outputs.outerStride());
    return;
  }
  // Ping-pong between the two halves of the state instead of copying o(t) back every step.
  double* prev = state.data();
  double* next = prev + n;
  for (int i = 0; i < n; ++i) prev[i] = 0.0;
  for (Eigen::Index t = 0; t < inputs.cols(); ++t) {
    update(u, v, n, settings_.inputs, prev, inputs.data() + t * inputs.outerStride(), next);
    for (int m = 0; m < settings_.outputs; ++m) outputs(m, t) = next[m];
    std::swap(prev, next);
  }
}

bool RecurrentNetwork::batch_kernel_applies() const {
  return settings_.neurons == 7 && settings_.inputs <= detail::kRnnBatchInputs &&
         detail::matching_tanh_kernel() != detail::TanhKernel::libm;
}

std::size_t RecurrentNetwork::batch_size() const { return batch_kernel_applies() ? detail::kRnnBatch : 1; }

void RecurrentNetwork::respond_batch(const double* const* parameters, std::size_t count,
                                     const Eigen::Ref<const Eigen::MatrixXd>& inputs, double* const* outputs,
                                     Eigen::Ref<Eigen::VectorXd> state) const {
  if (!batch_kernel_applies() || count < 2)
    return SubController::respond_batch(parameters, count, inputs, outputs, state);
  eigen_assert(inputs.rows() == settings_.inputs);
  detail::RnnBatch batch;
  batch.inputs = settings_.inputs;
  batch.inputs_data = inputs.data();
  batch.inputs_stride = inputs.outerStride();
  batch.steps = inputs.cols();
  batch.outputs = settings_.outputs;
  batch.outputs_stride = settings_.outputs;
  for (std::size_t first = 0; first < count; first += detail::kRnnBatch) {
    // A short last batch repeats its last network: the same values written twice to the same place.
    for (std::size_t c = 0; c < detail::kRnnBatch; ++c) {
      const std::size_t k = std::min(first + c, count - 1);
      batch.parameters[c] = parameters[k];
      batch.outputs_data[c] = outputs[k];
    }
    detail::respond7_batch(batch, detail::matching_tanh_kernel());
  }
}

}  // namespace compctl
