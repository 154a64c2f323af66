// lagbang._equations: the arcs of systems whose equations are not a robot's, on the
// integrator of src/arc_integrator.hpp. Bindings only; the flows are plain C++:
//
// LinearFlow (src/linear_flow.hpp) propagates the linear systems (eqs. 2.1, 5.1) exactly, by
// the matrix exponential, all of a schedule's arcs in one call.
//
// GeneratedFlow (src/generated_flow.hpp) runs equations given as C functions
// (src/generated_equations.hpp): those lagbang.symbolic generates and compiles at run time,
// and the thesis's eqs. 5.4-5.6, generated into src/thesis/ and compiled into lagbang._thesis.

#include <cstdint>

#include "arc_integrator.hpp"
#include "bindings.hpp"
#include "generated_equations.hpp"
#include "generated_flow.hpp"
#include "linear_flow.hpp"

namespace py = pybind11;

namespace {

using lagbang::GeneratedFlow;
using lagbang::LinearFlow;
using lagbang::RowMatrix;
using lagbang::Vector;

using F = GeneratedFlow;

/// GeneratedFlow's Python class: its model calls and arcs.
py::class_<F> bind_generated_flow(py::module_ &m) {
  return py::class_<F>(m, "GeneratedFlow",
                       "Generated equations (lagbang.symbolic at run time, lagbang._thesis "
                       "compiled in), by the addresses of their C functions "
                       "(src/generated_equations.hpp).")
      .def_property_readonly("n_states", &F::states)
      .def_property_readonly("n_controls", &F::inputs)
      .def("dynamics", &F::dynamics, py::arg("x"), py::arg("u"), "x' = f(x, u), shape (n,).")
      .def("dynamics_and_jacobian", &F::dynamics_and_jacobian, py::arg("x"), py::arg("u"),
           "(f(x, u) (n,), df/dx (n, n)).")
      .def("input_matrix", &F::input_matrix, py::arg("x"), "F(x), shape (n, m).")
      .def("input_matrices", &lagbang::input_matrices<F>, py::arg("states"),
           "F(x_k) of the rows of `states` (K, n), shape (K, n, m).")
      .def("velocities", &F::velocities, py::arg("states"), py::arg("controls"),
           "f(x_k, u_k) of the rows of `states` (K, n) and `controls` (K, m), shape (K, n).")
      .def("rk4_shooting", &lagbang::shoot<F>, py::arg("x0"), py::arg("controls"), py::arg("h"),
           "(x_N (n,), dx_N/du_k (N, n, m), dx_N/dh (n,)): row k of `controls` (N, m) held "
           "for one RK4 step of h [s] (src/coarse_transcription.hpp).")
      .def(
          "input_jacobian",
          [](const F &flow, const Vector &x) { return lagbang::to_array(flow.input_jacobian(x)); },
          py::arg("x"), "dF/dx, shape (n, m, n), [i, j, k] = dF[i, j]/dx[k].")
      .def("propagate", &lagbang::propagate<F>, py::arg("x"), py::arg("u"), py::arg("duration"),
           py::arg("transition"), py::arg("rtol"), py::arg("atol"),
           py::arg("max_time") = lagbang::kNoBudget,
           "(x_end (n,), Phi (n, n) or None) after `duration` [s] at constant u; "
           "FloatingPointError when the solution stops being finite.")
      .def("propagate_arcs", &lagbang::propagate_arcs<F>, py::arg("x"), py::arg("controls"),
           py::arg("durations"), py::arg("transition"), py::arg("rtol"), py::arg("atol"),
           py::arg("max_time") = lagbang::kNoBudget,
           "(node states (K + 1, n), transitions (K, n, n) or None) of consecutive arcs: "
           "controls (K, m) held for durations (K,) [s]; each arc starts with the step "
           "the previous one would have taken next.")
      .def("terminal_jacobian", &lagbang::terminal_jacobian<F>, py::arg("nodes"),
           py::arg("transitions"), py::arg("controls"), py::arg("switch_node"),
           "dX(t_f)/dT (n, S + 1) of arcs from propagate_arcs: column i is "
           "Phi(t_f, t_k) F(x_k) (u_{k-1} - u_k) at node k = switch_node[i], the last "
           "x'(t_f).")
      .def("sample_arc", &lagbang::sample_arc<F>, py::arg("x"), py::arg("u"), py::arg("duration"),
           py::arg("samples"), py::arg("rtol"), py::arg("atol"),
           py::arg("max_time") = lagbang::kNoBudget,
           "(times (samples + 1,), states, transitions (samples + 1, n, n)) at "
           "numpy.linspace(0, duration, samples + 1), from DOP853's dense output.");
}

}  // namespace

PYBIND11_MODULE(_equations, m) {
  m.doc() = "Arcs of linear systems (matrix exponential) and of generated equations (DOP853)";
  lagbang::register_integration_errors();
  py::class_<LinearFlow>(m, "LinearFlow",
                         "x' = A x + B u, arcs by the matrix exponential (exact up to round-off).")
      .def(py::init<const RowMatrix &, const RowMatrix &>(), py::arg("A"), py::arg("B"))
      .def("propagate", &lagbang::propagate<LinearFlow>, py::arg("x"), py::arg("u"),
           py::arg("duration"), py::arg("transition"), py::arg("rtol"), py::arg("atol"),
           py::arg("max_time") = lagbang::kNoBudget,
           "(x_end (n,), Phi (n, n) or None) after `duration` [s] at constant u; the "
           "tolerances are accepted and unused.")
      .def("propagate_arcs", &lagbang::propagate_arcs<LinearFlow>, py::arg("x"),
           py::arg("controls"), py::arg("durations"), py::arg("transition"), py::arg("rtol"),
           py::arg("atol"),
           py::arg("max_time") = lagbang::kNoBudget,
           "(node states (K + 1, n), transitions (K, n, n) or None) of consecutive arcs: "
           "controls (K, m) held for durations (K,) [s].")
      .def("terminal_jacobian", &lagbang::terminal_jacobian<LinearFlow>, py::arg("nodes"),
           py::arg("transitions"), py::arg("controls"), py::arg("switch_node"),
           "dX(t_f)/dT (n, S + 1) of arcs from propagate_arcs: column i is "
           "Phi(t_f, t_k) B (u_{k-1} - u_k) at node k = switch_node[i], the last x'(t_f).")
      .def("sample_arc", &lagbang::sample_arc<LinearFlow>, py::arg("x"), py::arg("u"),
           py::arg("duration"), py::arg("samples"), py::arg("rtol"), py::arg("atol"),
           py::arg("max_time") = lagbang::kNoBudget,
           "(times (samples + 1,), states, transitions from the arc's start) at `samples` "
           "equal sub-intervals.");
  bind_generated_flow(m).def(
      py::init([](long n, long m, std::uintptr_t velocity, std::uintptr_t dynamics,
                  std::uintptr_t transition, std::uintptr_t input_matrix,
                  std::uintptr_t input_jacobian) {
        return GeneratedFlow(lagbang::GeneratedEquations::from_addresses(
            n, m, velocity, dynamics, transition, input_matrix, input_jacobian));
      }),
      py::arg("n"), py::arg("m"), py::arg("velocity"), py::arg("dynamics"),
      py::arg("transition"), py::arg("input_matrix"), py::arg("input_jacobian"));
}
