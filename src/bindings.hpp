// Binding helpers shared by lagbang._flow (src/flow.cpp) and lagbang._equations
// (src/equations.cpp): the translation of the integrator's C++ exceptions
// (src/integration_errors.hpp) into Python's.
#pragma once

#include <exception>
#include <limits>

#include <pybind11/pybind11.h>

#include "integration_errors.hpp"

namespace lagbang {

namespace py = pybind11;

/// Default `max_time` of the arc calls [s]: no budget.
inline constexpr double kNoBudget = std::numeric_limits<double>::infinity();

/// For the module being initialised (a module-local translator): IntegrationFailed ->
/// FloatingPointError, OutOfTime -> lagbang.exceptions.OutOfTime (which the solvers catch to
/// report "time_limit").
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

}  // namespace lagbang
