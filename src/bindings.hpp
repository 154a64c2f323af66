// Binding helpers shared by lagbang._flow (src/flow.cpp) and lagbang._equations
// (src/equations.cpp): the arc calls of a flow (src/arc_integrator.hpp's ArcIntegrator,
// src/linear_flow.hpp's LinearFlow) with NumPy arrays in and out, and the translation of the
// integrator's C++ exceptions (src/integration_errors.hpp) into Python's.
#pragma once

#include <exception>
#include <limits>
#include <utility>
#include <vector>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "arc_integrator.hpp"
#include "coarse_transcription.hpp"
#include "integration_errors.hpp"

namespace lagbang {

namespace py = pybind11;

/// Default `max_time` of the arc calls [s]: no budget.
inline constexpr double kNoBudget = std::numeric_limits<double>::infinity();

using Transitions = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Indices = py::array_t<long long, py::array::c_style | py::array::forcecast>;

/// For the module being initialised (a module-local translator): IntegrationFailed ->
/// FloatingPointError, OutOfTime -> lagbang.exceptions.OutOfTime (which the solvers catch to
/// report "time_limit"). std::invalid_argument is pybind11's ValueError.
inline void register_integration_errors() {
  py::register_local_exception_translator([](std::exception_ptr raised) {
    try {
      if (raised) std::rethrow_exception(raised);
    } catch (const IntegrationFailed &error) {
      PyErr_SetString(PyExc_FloatingPointError, error.what());
    } catch (const OutOfTime &error) {
      const py::object type = py::module_::import("lagbang.exceptions").attr("OutOfTime");
      PyErr_SetObject(type.ptr(), py::make_tuple(error.what(), error.max_time()).ptr());
    }
  });
}

/// A stack as a NumPy array (count, rows, cols) that owns its values (no copy).
inline py::array_t<double> to_array(MatrixStack &&stack) {
  auto *values = new std::vector<double>(std::move(stack.values));
  const py::capsule owner(values, [](void *p) { delete static_cast<std::vector<double> *>(p); });
  return py::array_t<double>({stack.count, stack.rows, stack.cols}, values->data(), owner);
}

inline StackView stack_view(const Transitions &array) {
  if (array.ndim() != 3) return {};
  return {array.data(), static_cast<long>(array.shape(0)), static_cast<long>(array.shape(1)),
          static_cast<long>(array.shape(2))};
}

inline IndexView index_view(const Indices &array) {
  return {array.data(), static_cast<long>(array.size())};
}

/// The arc calls of a flow F for Python: (x_end, Phi or None), (nodes, transitions or
/// None), dX(t_f)/dT, (times, states, transitions) and the batched F(x_k).
template <class F>
py::tuple propagate(F &flow, const Vector &x, const Vector &u, double duration, bool transition,
                    double rtol, double atol, double max_time) {
  ArcEnd end = flow.propagate(x, u, duration, transition, rtol, atol, max_time);
  const py::object phi = end.phi ? py::cast(std::move(*end.phi)) : py::none();
  return py::make_tuple(py::cast(std::move(end.x)), phi);
}

template <class F>
py::tuple propagate_arcs(F &flow, const Vector &x, const RowMatrix &controls,
                         const Vector &durations, bool transition, double rtol, double atol,
                         double max_time) {
  ArcNodes arcs = flow.propagate_arcs(x, controls, durations, transition, rtol, atol, max_time);
  const py::object transitions =
      arcs.transitions ? py::object(to_array(std::move(*arcs.transitions))) : py::none();
  return py::make_tuple(py::cast(std::move(arcs.nodes)), transitions);
}

template <class F>
RowMatrix terminal_jacobian(F &flow, const RowMatrix &nodes, const Transitions &transitions,
                            const RowMatrix &controls, const Indices &switch_node) {
  return flow.terminal_jacobian(nodes, stack_view(transitions), controls,
                                index_view(switch_node));
}

template <class F>
py::tuple sample_arc(F &flow, const Vector &x, const Vector &u, double duration, long samples,
                     double rtol, double atol, double max_time) {
  ArcSamples out = flow.sample_arc(x, u, duration, samples, rtol, atol, max_time);
  return py::make_tuple(py::cast(std::move(out.times)), py::cast(std::move(out.states)),
                        to_array(std::move(out.transitions)));
}

template <class F>
py::array_t<double> input_matrices(F &flow, const RowMatrix &states) {
  return to_array(flow.input_matrices(states));
}

/// (x_N, dx_N/du_k (N, n, m), dx_N/dh) of lagbang::rk4_shooting.
template <class F>
py::tuple shoot(F &flow, const Vector &x0, const RowMatrix &inputs, double h) {
  ShootingEnd end = rk4_shooting(flow, x0, inputs, h);
  return py::make_tuple(py::cast(std::move(end.x)), to_array(std::move(end.by_inputs)),
                        py::cast(std::move(end.by_step)));
}

}  // namespace lagbang
