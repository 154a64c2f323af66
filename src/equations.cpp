// lagbang._equations: the arcs of systems whose equations are not a robot's, on the
// integrator of src/arc_integrator.hpp. Bindings only; the flows are plain C++:
//
// LinearFlow (src/linear_flow.hpp) propagates the linear systems (eqs. 2.1, 5.1) exactly, by
// the matrix exponential, all of a schedule's arcs in one call.
//
// GeneratedFlow (src/generated_flow.hpp) runs equations given as C functions
// (src/generated_equations.hpp): those lagbang.symbolic generates and compiles at run time,
// and the thesis's eqs. 5.4-5.6, generated into src/thesis/ and compiled into lagbang._thesis.
//
// The thesis's hand-written closed forms (eq. 5.4 r-theta, eq. 5.5 satellite, eq. 5.6 double
// pendulum, H on the left) are still here, on EquationFlow, as the peer of the generated ones.
// An equation type E has static constexpr n (states) and m (controls) and
//   void dynamics(const double *x, const double *u, double *xdot, double *jacobian) const
//     (jacobian row-major n x n, or nullptr when not wanted),
//   void input_matrix(const double *x, double *F) const        (row-major n x m),
//   void input_jacobian(const double *x, double *dF) const     ((n, m, n), zero-filled).

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "arc_integrator.hpp"
#include "bindings.hpp"
#include "generated_equations.hpp"
#include "generated_flow.hpp"
#include "linear_flow.hpp"

namespace py = pybind11;

namespace {

using lagbang::check_sizes;
using lagbang::GeneratedFlow;
using lagbang::LinearFlow;
using lagbang::RowMatrix;
using lagbang::State;
using lagbang::Vector;

/// Eq. (5.4): x = [r, rdot, theta, thetadot], unit point mass.
struct RTheta {
  static constexpr long n = 4, m = 2;

  void dynamics(const double *x, const double *u, double *f, double *J) const {
    const double r = x[0], rd = x[1], td = x[3];
    f[0] = rd;
    f[1] = r * td * td + u[0];
    f[2] = td;
    f[3] = -2.0 * rd * td / r + u[1] / (r * r);
    if (!J) return;
    const double rows[n][n] = {
        {0.0, 1.0, 0.0, 0.0},
        {td * td, 0.0, 0.0, 2.0 * r * td},
        {0.0, 0.0, 0.0, 1.0},
        {2.0 * rd * td / (r * r) - 2.0 * u[1] / (r * r * r), -2.0 * td / r, 0.0, -2.0 * rd / r}};
    std::copy(&rows[0][0], &rows[0][0] + n * n, J);
  }

  void input_matrix(const double *x, double *F) const {
    F[1 * m + 0] = 1.0;
    F[3 * m + 1] = 1.0 / (x[0] * x[0]);
  }

  void input_jacobian(const double *x, double *dF) const {
    dF[(3 * m + 1) * n + 0] = -2.0 / (x[0] * x[0] * x[0]);
  }
};

/// Eq. (5.5): three attitude angles and three body rates; F = [0; diag(gain)] is constant.
struct Satellite {
  static constexpr long n = 6, m = 3;
  std::array<double, 3> inertia;  // I4, I5, I6 of eq. (5.5)
  std::array<double, 3> gain;     // k1, k2, k3

  void dynamics(const double *x, const double *u, double *f, double *J) const {
    const double x1 = x[0], x2 = x[1], x4 = x[3], x5 = x[4], x6 = x[5];
    const double s1 = std::sin(x1), c1 = std::cos(x1), s2 = std::sin(x2), c2 = std::cos(x2);
    const double w = s1 * x5 + c1 * x6;
    const auto [I4, I5, I6] = inertia;
    f[0] = x4 + s2 * w / c2;
    f[1] = c1 * x5 - s1 * x6;
    f[2] = w / c2;
    f[3] = I4 * x5 * x6 + gain[0] * u[0];
    f[4] = I5 * x4 * x6 + gain[1] * u[1];
    f[5] = I6 * x4 * x5 + gain[2] * u[2];
    if (!J) return;
    const double dw = c1 * x5 - s1 * x6;  // dw/dx1
    const double t2 = s2 / c2, sec2 = 1.0 / c2;
    const double rows[n][n] = {
        {t2 * dw, w * sec2 * sec2, 0.0, 1.0, t2 * s1, t2 * c1},
        {-s1 * x5 - c1 * x6, 0.0, 0.0, 0.0, c1, -s1},
        {dw * sec2, w * s2 * sec2 * sec2, 0.0, 0.0, s1 * sec2, c1 * sec2},
        {0.0, 0.0, 0.0, 0.0, I4 * x6, I4 * x5},
        {0.0, 0.0, 0.0, I5 * x6, 0.0, I5 * x4},
        {0.0, 0.0, 0.0, I6 * x5, I6 * x4, 0.0}};
    std::copy(&rows[0][0], &rows[0][0] + n * n, J);
  }

  void input_matrix(const double *, double *F) const {
    for (long j = 0; j < m; ++j) F[(3 + j) * m + j] = gain[static_cast<std::size_t>(j)];
  }

  void input_jacobian(const double *, double *) const {}
};

/// Eq. (5.6) with H on the left, M qdd + H = u: x = [q1, q1dot, q2, q2dot].
struct DoublePendulum {
  static constexpr long n = 4, m = 2;
  double l1, l2, m1, m2, I1, I2, gravity;

  /// M's (m11, m12, m22) and H's (h1, h2).
  std::array<double, 5> mass_and_bias(double q1, double q2, double v1, double v2) const {
    const double c1 = std::cos(q1), c2 = std::cos(q2), s2 = std::sin(q2);
    const double c12 = std::cos(q1 + q2);
    const double m11 =
        I1 + I2 + 0.25 * (m1 * l1 * l1 + m2 * l2 * l2) + m2 * l1 * l1 + m2 * l1 * l2 * c2;
    const double m12 = I2 + 0.25 * m2 * l2 * l2 + 0.5 * m2 * l1 * l2 * c2;
    const double m22 = I2 + 0.25 * m2 * l2 * l2;
    const double h1 = -m2 * l1 * l2 * s2 * (0.5 * v2 * v2 + v1 * v2) +
                      (0.5 * m2 * l2 * c12 + l1 * (0.5 * m1 + m2) * c1) * gravity;
    const double h2 = 0.5 * m2 * l2 * l1 * s2 * v1 * v1 + 0.5 * m2 * l2 * c12 * gravity;
    return {m11, m12, m22, h1, h2};
  }

  /// dM/dq2's (dm11, dm12) (dm22 = 0, M depends on q2 only), then the rows of
  /// dH/d[q1, q2, v1, v2].
  struct Partials {
    double dm11, dm12;
    std::array<double, 4> dh1, dh2;
  };

  Partials partials(double q1, double q2, double v1, double v2) const {
    const double s1 = std::sin(q1), c2 = std::cos(q2), s2 = std::sin(q2);
    const double s12 = std::sin(q1 + q2);
    const double a = m2 * l1 * l2;
    return {-a * s2,
            -0.5 * a * s2,
            {-(0.5 * m2 * l2 * s12 + l1 * (0.5 * m1 + m2) * s1) * gravity,
             -a * c2 * (0.5 * v2 * v2 + v1 * v2) - 0.5 * m2 * l2 * s12 * gravity, -a * s2 * v2,
             -a * s2 * (v2 + v1)},
            {-0.5 * m2 * l2 * s12 * gravity, 0.5 * a * c2 * v1 * v1 - 0.5 * m2 * l2 * s12 * gravity,
             a * s2 * v1, 0.0}};
  }

  /// M^-1's (i11, i12, i22).
  std::array<double, 3> inverse_mass(const std::array<double, 5> &mh) const {
    const double det = mh[0] * mh[2] - mh[1] * mh[1];
    return {mh[2] / det, -mh[1] / det, mh[0] / det};
  }

  void dynamics(const double *x, const double *u, double *f, double *J) const {
    const double q1 = x[0], v1 = x[1], q2 = x[2], v2 = x[3];
    const auto mh = mass_and_bias(q1, q2, v1, v2);
    const auto [i11, i12, i22] = inverse_mass(mh);
    const double r1 = u[0] - mh[3], r2 = u[1] - mh[4];
    const double a1 = i11 * r1 + i12 * r2, a2 = i12 * r1 + i22 * r2;
    f[0] = v1;
    f[1] = a1;
    f[2] = v2;
    f[3] = a2;
    if (!J) return;
    // Accelerations' rows: -M^-1 (dH + dM qdd), by columns [q1, q2, v1, v2]; only q2 moves M.
    const Partials p = partials(q1, q2, v1, v2);
    const std::array<double, 4> b1 = {p.dh1[0], p.dh1[1] + p.dm11 * a1 + p.dm12 * a2, p.dh1[2],
                                      p.dh1[3]};
    const std::array<double, 4> b2 = {p.dh2[0], p.dh2[1] + p.dm12 * a1, p.dh2[2], p.dh2[3]};
    constexpr std::array<int, 4> state_order = {0, 2, 1, 3};  // [q1, v1, q2, v2] in b
    for (long k = 0; k < n; ++k) {
      const int c = state_order[static_cast<std::size_t>(k)];
      J[0 * n + k] = k == 1 ? 1.0 : 0.0;
      J[1 * n + k] = -(i11 * b1[c] + i12 * b2[c]);
      J[2 * n + k] = k == 3 ? 1.0 : 0.0;
      J[3 * n + k] = -(i12 * b1[c] + i22 * b2[c]);
    }
  }

  void input_matrix(const double *x, double *F) const {
    const auto [i11, i12, i22] = inverse_mass(mass_and_bias(x[0], x[2], x[1], x[3]));
    F[1 * m + 0] = i11;
    F[1 * m + 1] = i12;
    F[3 * m + 0] = i12;
    F[3 * m + 1] = i22;
  }

  /// dF/dq2 = [0; -M^-1 dM M^-1] (eq. 4.12).
  void input_jacobian(const double *x, double *dF) const {
    const auto [i11, i12, i22] = inverse_mass(mass_and_bias(x[0], x[2], x[1], x[3]));
    const Partials p = partials(x[0], x[2], x[1], x[3]);
    const Eigen::Matrix2d minv{{i11, i12}, {i12, i22}};
    const Eigen::Matrix2d dm{{p.dm11, p.dm12}, {p.dm12, 0.0}};
    const Eigen::Matrix2d d = -minv * dm * minv;
    for (long row = 0; row < 2; ++row)
      for (long j = 0; j < m; ++j) dF[((2 * row + 1) * m + j) * n + 2] = d(row, j);
  }
};

/// An equation type with the arc integrator and the model functions, for Python.
template <class E>
class EquationFlow : public lagbang::ArcIntegrator<EquationFlow<E>> {
 public:
  static constexpr long n = E::n, m = E::m;
  using StateVector = Eigen::Matrix<double, n, 1>;
  using Jacobian = Eigen::Matrix<double, n, n, Eigen::RowMajor>;

  explicit EquationFlow(E equations) : equations_(std::move(equations)) {}

  long states() const { return n; }
  long inputs() const { return m; }
  void fill_input_matrix(const double *x, double *F) const { equations_.input_matrix(x, F); }

  void check_arc(const Vector &x, const Vector &u) const { check_sizes(x, n, &u, m); }

  /// y' for the stacked state [x; Phi] (or x alone): Phi' = (df/dx) Phi.
  void rhs(const State &y, State &dy, const Vector &u) {
    if (y.size() == static_cast<std::size_t>(n)) {
      equations_.dynamics(y.data(), u.data(), dy.data(), nullptr);
      return;
    }
    Jacobian jacobian;
    equations_.dynamics(y.data(), u.data(), dy.data(), jacobian.data());
    const Eigen::Map<const Jacobian> phi(y.data() + n);
    Eigen::Map<Jacobian> dphi(dy.data() + n);
    dphi.noalias() = jacobian.lazyProduct(phi);
  }

  StateVector dynamics(const Vector &x, const Vector &u) const {
    check_arc(x, u);
    StateVector f;
    equations_.dynamics(x.data(), u.data(), f.data(), nullptr);
    return f;
  }

  std::pair<StateVector, Jacobian> dynamics_and_jacobian(const Vector &x, const Vector &u) const {
    check_arc(x, u);
    StateVector f;
    Jacobian jacobian;
    equations_.dynamics(x.data(), u.data(), f.data(), jacobian.data());
    return {f, jacobian};
  }

  Eigen::Matrix<double, n, m, Eigen::RowMajor> input_matrix(const Vector &x) const {
    check_state(x);
    Eigen::Matrix<double, n, m, Eigen::RowMajor> F = decltype(F)::Zero();
    equations_.input_matrix(x.data(), F.data());
    return F;
  }

  lagbang::MatrixStack input_jacobian(const Vector &x) const {
    check_state(x);
    lagbang::MatrixStack dF(n, m, n);
    equations_.input_jacobian(x.data(), dF.values.data());
    return dF;
  }

  const E &equations() const { return equations_; }

 private:
  void check_state(const Vector &x) const { check_sizes(x, n); }

  E equations_;
};

/// The Python class of a flow F: EquationFlow<E> or GeneratedFlow.
template <class F>
py::class_<F> bind(py::module_ &m, const char *name, const char *doc) {
  return py::class_<F>(m, name, doc)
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
      .def(
          "input_jacobian",
          [](const F &flow, const Vector &x) { return lagbang::to_array(flow.input_jacobian(x)); },
          py::arg("x"),
           "dF/dx, shape (n, m, n), [i, j, k] = dF[i, j]/dx[k].")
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
      .def("propagate", &lagbang::propagate<LinearFlow>, py::arg("x"), py::arg("u"), py::arg("duration"),
           py::arg("transition"), py::arg("rtol"), py::arg("atol"),
           py::arg("max_time") = lagbang::kNoBudget,
           "(x_end (n,), Phi (n, n) or None) after `duration` [s] at constant u; the "
           "tolerances are accepted and unused.")
      .def("propagate_arcs", &lagbang::propagate_arcs<LinearFlow>, py::arg("x"), py::arg("controls"),
           py::arg("durations"), py::arg("transition"), py::arg("rtol"), py::arg("atol"),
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
  bind<GeneratedFlow>(m, "GeneratedFlow",
                      "Equations generated at run time (lagbang.symbolic), by the addresses "
                      "of their C functions (src/generated_equations.hpp).")
      .def(py::init([](long n, long m, std::uintptr_t velocity, std::uintptr_t dynamics,
                       std::uintptr_t transition, std::uintptr_t input_matrix,
                       std::uintptr_t input_jacobian) {
             return GeneratedFlow(lagbang::GeneratedEquations::from_addresses(
                 n, m, velocity, dynamics, transition, input_matrix, input_jacobian));
           }),
           py::arg("n"), py::arg("m"), py::arg("velocity"), py::arg("dynamics"),
           py::arg("transition"), py::arg("input_matrix"), py::arg("input_jacobian"));
  bind<EquationFlow<RTheta>>(m, "RTheta", "Eq. (5.4), the r-theta manipulator.").def(py::init([] {
    return EquationFlow<RTheta>(RTheta{});
  }));
  bind<EquationFlow<Satellite>>(m, "Satellite", "Eq. (5.5), satellite attitude.")
      .def(py::init([](const Eigen::Vector3d &inertia, const Eigen::Vector3d &gain) {
             return EquationFlow<Satellite>(Satellite{{inertia[0], inertia[1], inertia[2]},
                                                      {gain[0], gain[1], gain[2]}});
           }),
           py::arg("inertia"), py::arg("gain"));
  using Pendulum = EquationFlow<DoublePendulum>;
  bind<Pendulum>(m, "DoublePendulum", "Eq. (5.6) with H on the left, M qdd + H = u.")
      .def(py::init([](double l1, double l2, double m1, double m2, double I1, double I2,
                       double gravity) {
             return Pendulum(DoublePendulum{l1, l2, m1, m2, I1, I2, gravity});
           }),
           py::arg("l1"), py::arg("l2"), py::arg("m1"), py::arg("m2"), py::arg("I1"),
           py::arg("I2"), py::arg("gravity"))
      .def(
          "mass_and_bias",
          [](const Pendulum &self, const Eigen::Vector2d &q, const Eigen::Vector2d &v) {
            const auto mh = self.equations().mass_and_bias(q[0], q[1], v[0], v[1]);
            const Eigen::Matrix2d M{{mh[0], mh[1]}, {mh[1], mh[2]}};
            return std::make_pair(M, Eigen::Vector2d(mh[3], mh[4]));
          },
          py::arg("q"), py::arg("v"), "(M (2, 2), H (2,)) at angles q [rad] and rates v [rad/s].")
      .def(
          "partials",
          [](const Pendulum &self, const Eigen::Vector2d &q, const Eigen::Vector2d &v) {
            const auto p = self.equations().partials(q[0], q[1], v[0], v[1]);
            const Eigen::Matrix2d dM{{p.dm11, p.dm12}, {p.dm12, 0.0}};
            Eigen::Matrix<double, 2, 4, Eigen::RowMajor> dH;
            dH.row(0) = Eigen::Map<const Eigen::RowVector4d>(p.dh1.data());
            dH.row(1) = Eigen::Map<const Eigen::RowVector4d>(p.dh2.data());
            return std::make_pair(dM, dH);
          },
          py::arg("q"), py::arg("v"), "(dM/dq2 (2, 2), dH/d[q1, q2, v1, v2] (2, 4)).");
}
