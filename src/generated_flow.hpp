// GeneratedFlow: equations given as C functions (src/generated_equations.hpp) on the arc
// integrator of src/arc_integrator.hpp. Plain C++: lagbang._equations binds it for the
// systems of lagbang.symbolic (functions compiled at run time) and for the thesis's
// (src/thesis/, compiled into lagbang._thesis).
#pragma once

#include <stdexcept>
#include <string>
#include <utility>

#include "arc_integrator.hpp"
#include "generated_equations.hpp"

namespace lagbang {

/// Refuse a state x that is not of size n, or controls u (when given) not of size m.
inline void check_sizes(const Vector &x, long n, const Vector *u = nullptr, long m = 0) {
  if (x.size() != n || (u && u->size() != m))
    throw std::invalid_argument("x needs n = " + std::to_string(n) + " entries" +
                                (u ? " and u m = " + std::to_string(m) : std::string()));
}

/// The generated functions on the arc integrator, with the model calls for Python.
class GeneratedFlow : public ArcIntegrator<GeneratedFlow> {
 public:
  explicit GeneratedFlow(const GeneratedEquations &equations) : e_(equations) {}

  long states() const { return e_.n; }
  long inputs() const { return e_.m; }
  void fill_input_matrix(const double *x, double *F) const { e_.input_matrix(x, F); }
  void check_arc(const Vector &x, const Vector &u) const { check_sizes(x, e_.n, &u, e_.m); }

  /// y' for the stacked state [x; Phi] (or x alone), by the generated functions.
  void rhs(const State &y, State &dy, const Vector &u) const {
    if (y.size() == static_cast<std::size_t>(e_.n))
      e_.velocity(y.data(), u.data(), dy.data());
    else
      e_.transition(y.data(), u.data(), dy.data());
  }

  /// f(x, u) (n,).
  Vector dynamics(const Vector &x, const Vector &u) const {
    check_arc(x, u);
    Vector f(e_.n);
    e_.velocity(x.data(), u.data(), f.data());
    return f;
  }

  /// (f(x, u) (n,), df/dx (n, n)).
  std::pair<Vector, RowMatrix> dynamics_and_jacobian(const Vector &x, const Vector &u) const {
    check_arc(x, u);
    Vector f(e_.n);
    RowMatrix jacobian(e_.n, e_.n);
    e_.dynamics(x.data(), u.data(), f.data(), jacobian.data());
    return {f, jacobian};
  }

  /// F(x) (n, m).
  RowMatrix input_matrix(const Vector &x) const {
    check_sizes(x, e_.n);
    RowMatrix F(e_.n, e_.m);
    e_.input_matrix(x.data(), F.data());
    return F;
  }

  /// dF/dx (n, m, n), [i, j, k] = dF[i, j]/dx[k].
  MatrixStack input_jacobian(const Vector &x) const {
    check_sizes(x, e_.n);
    MatrixStack dF(e_.n, e_.m, e_.n);
    e_.input_jacobian(x.data(), dF.values.data());
    return dF;
  }

 private:
  GeneratedEquations e_;
};

}  // namespace lagbang
