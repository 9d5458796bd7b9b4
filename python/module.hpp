#pragma once
/// What the binding's source files share: array conversions, the task handle and the evaluator it needs.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <compctl/core/evaluator.hpp>
#include <compctl/core/task.hpp>
#include <memory>

namespace compctl::python {

/// float64 arrays, C order, converted from any other dtype or order on the way in.
using Matrix = pybind11::array_t<double, pybind11::array::c_style | pybind11::array::forcecast>;
using Vector = Matrix;

/// One row per candidate.
Matrix population_to_array(const Population& population, Eigen::Index dimension);
/// Throws ValueError (what = the argument's name) unless X is 2-D with `dimension` columns.
Population array_to_population(const Matrix& X, Eigen::Index dimension, const char* what);
Vector to_array(const Eigen::VectorXd& v);
Eigen::VectorXd to_vector(const Vector& v);

/// A task as Python holds it: a registered C++ task, or a Python callable (batch_function set when it is
/// vectorised, i.e. takes the whole 2-D array of a generation and returns its fitnesses).
struct TaskHandle {
  std::shared_ptr<const Task> task;
  pybind11::object batch_function;
};

/// OpenMP threads for C++ tasks (serial when threads is 1), one call per generation for vectorised Python tasks.
std::unique_ptr<Evaluator> make_task_evaluator(const TaskHandle& task, int threads);

void bind_tasks(pybind11::module_& m);
void bind_controllers(pybind11::module_& m);
void bind_compare(pybind11::module_& m);

}  // namespace compctl::python
