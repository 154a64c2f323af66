// Equations generated at run time (lagbang.symbolic): C functions in a shared library that
// the Python side compiled and loaded, reached here through their addresses. Plain C++, no
// Python: src/equations.cpp binds GeneratedFlow, which puts these equations on the arc
// integrator of src/arc_integrator.hpp as EquationFlow does the hand-written ones.
//
// The C interface (lagbang/symbolic/_codegen.py writes it), every array row-major and
// written in full:
//   void velocity(const double *x, const double *u, double *f)            f (n,)
//   void dynamics(const double *x, const double *u, double *f, double *J) f (n,), J (n, n)
//   void transition(const double *y, const double *u, double *dy)
//       y = [x (n); Phi (n*n)] -> dy = [f; (df/dx) Phi], the Jacobian's structural
//       zeros skipped
//   void input_matrix(const double *x, double *F)                         F (n, m)
//   void input_jacobian(const double *x, double *dF)                      dF (n, m, n)
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace lagbang {

struct GeneratedEquations {
  using Velocity = void (*)(const double *, const double *, double *);
  using Dynamics = void (*)(const double *, const double *, double *, double *);
  using StateFunction = void (*)(const double *, double *);

  long n = 0, m = 0;
  Velocity velocity = nullptr;
  Dynamics dynamics = nullptr;
  Velocity transition = nullptr;
  StateFunction input_matrix = nullptr;
  StateFunction input_jacobian = nullptr;

  /// From the functions' addresses (ctypes' c_void_p values); none may be 0.
  static GeneratedEquations from_addresses(long n, long m, std::uintptr_t velocity,
                                           std::uintptr_t dynamics, std::uintptr_t transition,
                                           std::uintptr_t input_matrix,
                                           std::uintptr_t input_jacobian) {
    if (n < 1 || m < 1)
      throw std::invalid_argument("generated equations need n >= 1 states and m >= 1 "
                                  "controls, got n = " + std::to_string(n) +
                                  ", m = " + std::to_string(m));
    if (!velocity || !dynamics || !transition || !input_matrix || !input_jacobian)
      throw std::invalid_argument("every generated function needs a nonzero address");
    GeneratedEquations e;
    e.n = n;
    e.m = m;
    e.velocity = reinterpret_cast<Velocity>(velocity);
    e.dynamics = reinterpret_cast<Dynamics>(dynamics);
    e.transition = reinterpret_cast<Velocity>(transition);
    e.input_matrix = reinterpret_cast<StateFunction>(input_matrix);
    e.input_jacobian = reinterpret_cast<StateFunction>(input_jacobian);
    return e;
  }
};

}  // namespace lagbang
