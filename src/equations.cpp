// The thesis's closed-form systems, compiled: lagbang._equations.
//
// Eq. (5.4) r-theta manipulator, eq. (5.5) satellite attitude and eq. (5.6) double pendulum
// (H on the left, shared/seed/NOTES.md), written once here in scalar arithmetic with their
// Jacobians by hand (Chapter IV; eq. (4.12) for dM^-1). lagbang/thesis.py wraps them as
// ControlAffineSystem subclasses; their arcs are integrated by src/arc_integrator.hpp, so a
// whole arc is one call with no Python right-hand side.
//
// LinearFlow propagates the linear systems (eqs. 2.1, 5.1) exactly instead: the matrix
// exponential of Eigen's MatrixFunctions (Pade scaling and squaring, the algorithm family
// of SciPy's expm) per arc, all of a schedule's arcs in one call.
//
// GeneratedFlow puts equations generated at run time (lagbang.symbolic, reached through C
// function pointers: src/generated_equations.hpp) on the same integrator.
//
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

#include <unsupported/Eigen/MatrixFunctions>

#include "arc_integrator.hpp"
#include "bindings.hpp"
#include "generated_equations.hpp"

namespace py = pybind11;

namespace {

using lagbang::RowMatrix;
using lagbang::State;
using lagbang::Vector;

/// Refuse a state x that is not of size n, or controls u (when given) not of size m.
void check_sizes(const Vector &x, long n, const Vector *u = nullptr, long m = 0) {
  if (x.size() != n || (u && u->size() != m))
    throw std::invalid_argument("x needs n = " + std::to_string(n) + " entries" +
                                (u ? " and u m = " + std::to_string(m) : std::string()));
}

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

  py::array_t<double> input_jacobian(const Vector &x) const {
    check_state(x);
    py::array_t<double> dF(std::vector<py::ssize_t>{n, m, n});
    std::fill(dF.mutable_data(), dF.mutable_data() + n * m * n, 0.0);
    equations_.input_jacobian(x.data(), dF.mutable_data());
    return dF;
  }

  const E &equations() const { return equations_; }

 private:
  void check_state(const Vector &x) const { check_sizes(x, n); }

  E equations_;
};

/// Equations generated at run time (src/generated_equations.hpp), on the arc integrator: the
/// EquationFlow of sizes known only when the library is loaded.
class GeneratedFlow : public lagbang::ArcIntegrator<GeneratedFlow> {
 public:
  explicit GeneratedFlow(const lagbang::GeneratedEquations &equations) : e_(equations) {}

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

  Vector dynamics(const Vector &x, const Vector &u) const {
    check_arc(x, u);
    Vector f(e_.n);
    e_.velocity(x.data(), u.data(), f.data());
    return f;
  }

  std::pair<Vector, RowMatrix> dynamics_and_jacobian(const Vector &x, const Vector &u) const {
    check_arc(x, u);
    Vector f(e_.n);
    RowMatrix jacobian(e_.n, e_.n);
    e_.dynamics(x.data(), u.data(), f.data(), jacobian.data());
    return {f, jacobian};
  }

  RowMatrix input_matrix(const Vector &x) const {
    check_sizes(x, e_.n);
    RowMatrix F(e_.n, e_.m);
    e_.input_matrix(x.data(), F.data());
    return F;
  }

  py::array_t<double> input_jacobian(const Vector &x) const {
    check_sizes(x, e_.n);
    py::array_t<double> dF(std::vector<py::ssize_t>{e_.n, e_.m, e_.n});
    e_.input_jacobian(x.data(), dF.mutable_data());
    return dF;
  }

 private:
  lagbang::GeneratedEquations e_;
};

/// x' = A x + B u, propagated exactly: expm([[A, B], [0, 0]] t) = [[Phi, Gamma], [0, I]].
class LinearFlow {
 public:
  LinearFlow(const RowMatrix &A, const RowMatrix &B) : n_(A.rows()), m_(B.cols()) {
    if (A.cols() != n_ || B.rows() != n_)
      throw std::invalid_argument("A must be (n, n) and B (n, m)");
    augmented_ = Eigen::MatrixXd::Zero(n_ + m_, n_ + m_);
    augmented_.topLeftCorner(n_, n_) = A;
    augmented_.topRightCorner(n_, m_) = B;
  }

  /// (x_end (n,), Phi (n, n) or None) after `duration` [s] at constant u (tolerances and
  /// budget unused: one exponential).
  py::tuple propagate(const Vector &x, const Vector &u, double duration, bool transition,
                      double, double, double) const {
    check(x.size(), u.size());
    const Eigen::MatrixXd flow = exponential(duration);
    const Vector x_end = flow.topLeftCorner(n_, n_) * x + flow.topRightCorner(n_, m_) * u;
    if (!transition) return py::make_tuple(x_end, py::none());
    return py::make_tuple(x_end, RowMatrix(flow.topLeftCorner(n_, n_)));
  }

  /// dX(t_f)/dT (n, S + 1) of arcs from propagate_arcs; see lagbang::terminal_jacobian.
  RowMatrix terminal_jacobian(const RowMatrix &nodes, const lagbang::Transitions &transitions,
                              const RowMatrix &controls,
                              const lagbang::Indices &switch_node) const {
    if (nodes.cols() != n_)
      throw std::invalid_argument("terminal_jacobian needs nodes of shape (K + 1, " +
                                  std::to_string(n_) + ")");
    const auto A = augmented_.topLeftCorner(n_, n_);
    const auto B = augmented_.topRightCorner(n_, m_);
    return lagbang::terminal_jacobian(
        nodes, transitions, controls, switch_node, m_,
        [&](const double *, double *F) { Eigen::Map<RowMatrix>(F, n_, m_) = B; },
        [&](const double *x, const Vector &u, double *f) {
          Eigen::Map<Vector>(f, n_) = A * Eigen::Map<const Vector>(x, n_) + B * u;
        });
  }

  /// (node states (K + 1, n), transitions (K, n, n) or None): row k of `controls` (K, m)
  /// held for durations[k] [s] (tolerances unused), within `max_time` [s] of wall time (checked
  /// before every arc; else OutOfTime).
  py::tuple propagate_arcs(const Vector &x, const RowMatrix &controls, const Vector &durations,
                           bool transition, double, double, double max_time) const {
    const long arcs = durations.size();
    if (controls.rows() != arcs) throw std::invalid_argument("controls need one row per duration");
    const lagbang::Deadline deadline(max_time);
    py::array_t<double> nodes(std::vector<py::ssize_t>{arcs + 1, n_});
    py::array_t<double> phis(std::vector<py::ssize_t>{transition ? arcs : 0, n_, n_});
    Eigen::Map<RowMatrix> node(nodes.mutable_data(), arcs + 1, n_);
    Vector u;
    check(x.size(), controls.cols());
    node.row(0) = x.transpose();
    for (long k = 0; k < arcs; ++k) {
      deadline.check();
      u = controls.row(k).transpose();
      const Eigen::MatrixXd flow = exponential(durations[k]);
      node.row(k + 1) = (flow.topLeftCorner(n_, n_) * node.row(k).transpose() +
                         flow.topRightCorner(n_, m_) * u)
                            .transpose();
      if (transition)
        Eigen::Map<RowMatrix>(phis.mutable_data() + k * n_ * n_, n_, n_) =
            flow.topLeftCorner(n_, n_);
    }
    if (!transition) return py::make_tuple(nodes, py::none());
    return py::make_tuple(nodes, phis);
  }

  /// (times (samples + 1,), states, transitions from the arc's start) at `samples` equal
  /// sub-intervals of one arc: one exponential, repeated (tolerances and budget unused).
  py::tuple sample_arc(const Vector &x, const Vector &u, double duration, long samples, double,
                       double, double) const {
    check(x.size(), u.size());
    if (!(duration > 0.0) || samples < 1)
      throw std::invalid_argument("sample_arc needs duration > 0 and samples >= 1");
    const double spacing = duration / static_cast<double>(samples);
    const Eigen::MatrixXd flow = exponential(spacing);
    const Eigen::MatrixXd phi = flow.topLeftCorner(n_, n_);
    const Vector drive = flow.topRightCorner(n_, m_) * u;
    py::array_t<double> times(samples + 1);
    py::array_t<double> states(std::vector<py::ssize_t>{samples + 1, n_});
    py::array_t<double> transitions(std::vector<py::ssize_t>{samples + 1, n_, n_});
    Eigen::Map<RowMatrix> state(states.mutable_data(), samples + 1, n_);
    state.row(0) = x.transpose();
    Eigen::Map<RowMatrix>(transitions.mutable_data(), n_, n_).setIdentity();
    for (long k = 0; k < samples; ++k) {
      times.mutable_data()[k] = static_cast<double>(k) * spacing;  // as numpy.linspace
      state.row(k + 1) = (phi * state.row(k).transpose() + drive).transpose();
      const Eigen::Map<const RowMatrix> before(transitions.data() + k * n_ * n_, n_, n_);
      Eigen::Map<RowMatrix>(transitions.mutable_data() + (k + 1) * n_ * n_, n_, n_) =
          phi * before;
    }
    times.mutable_data()[samples] = duration;
    return py::make_tuple(times, states, transitions);
  }

 private:
  void check(long x_size, long u_size) const {
    if (x_size != n_ || u_size != m_)
      throw std::invalid_argument("x needs n = " + std::to_string(n_) + " entries and u m = " +
                                  std::to_string(m_));
  }

  Eigen::MatrixXd exponential(double duration) const {
    if (!std::isfinite(duration) || duration < 0.0)
      throw std::invalid_argument("arc durations must be finite and >= 0");
    return (augmented_ * duration).exp();
  }

  long n_, m_;
  Eigen::MatrixXd augmented_;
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
      .def("input_matrices", &F::input_matrices, py::arg("states"),
           "F(x_k) of the rows of `states` (K, n), shape (K, n, m).")
      .def("velocities", &F::velocities, py::arg("states"), py::arg("controls"),
           "f(x_k, u_k) of the rows of `states` (K, n) and `controls` (K, m), shape (K, n).")
      .def("input_jacobian", &F::input_jacobian, py::arg("x"),
           "dF/dx, shape (n, m, n), [i, j, k] = dF[i, j]/dx[k].")
      .def("propagate", &F::propagate, py::arg("x"), py::arg("u"), py::arg("duration"),
           py::arg("transition"), py::arg("rtol"), py::arg("atol"),
           py::arg("max_time") = lagbang::kNoBudget,
           "(x_end (n,), Phi (n, n) or None) after `duration` [s] at constant u; "
           "FloatingPointError when the solution stops being finite.")
      .def("propagate_arcs", &F::propagate_arcs, py::arg("x"), py::arg("controls"),
           py::arg("durations"), py::arg("transition"), py::arg("rtol"), py::arg("atol"),
           py::arg("max_time") = lagbang::kNoBudget,
           "(node states (K + 1, n), transitions (K, n, n) or None) of consecutive arcs: "
           "controls (K, m) held for durations (K,) [s]; each arc starts with the step "
           "the previous one would have taken next.")
      .def("terminal_jacobian", &F::terminal_jacobian, py::arg("nodes"),
           py::arg("transitions"), py::arg("controls"), py::arg("switch_node"),
           "dX(t_f)/dT (n, S + 1) of arcs from propagate_arcs: column i is "
           "Phi(t_f, t_k) F(x_k) (u_{k-1} - u_k) at node k = switch_node[i], the last "
           "x'(t_f).")
      .def("sample_arc", &F::sample_arc, py::arg("x"), py::arg("u"), py::arg("duration"),
           py::arg("samples"), py::arg("rtol"), py::arg("atol"),
           py::arg("max_time") = lagbang::kNoBudget,
           "(times (samples + 1,), states, transitions (samples + 1, n, n)) at "
           "numpy.linspace(0, duration, samples + 1), from DOP853's dense output.");
}

}  // namespace

PYBIND11_MODULE(_equations, m) {
  m.doc() = "The thesis's closed-form systems (eqs. 5.4-5.6), compiled, with their arcs";
  lagbang::register_integration_errors();
  py::class_<LinearFlow>(m, "LinearFlow",
                         "x' = A x + B u, arcs by the matrix exponential (exact up to round-off).")
      .def(py::init<const RowMatrix &, const RowMatrix &>(), py::arg("A"), py::arg("B"))
      .def("propagate", &LinearFlow::propagate, py::arg("x"), py::arg("u"), py::arg("duration"),
           py::arg("transition"), py::arg("rtol"), py::arg("atol"),
           py::arg("max_time") = lagbang::kNoBudget,
           "(x_end (n,), Phi (n, n) or None) after `duration` [s] at constant u; the "
           "tolerances are accepted and unused.")
      .def("propagate_arcs", &LinearFlow::propagate_arcs, py::arg("x"), py::arg("controls"),
           py::arg("durations"), py::arg("transition"), py::arg("rtol"), py::arg("atol"),
           py::arg("max_time") = lagbang::kNoBudget,
           "(node states (K + 1, n), transitions (K, n, n) or None) of consecutive arcs: "
           "controls (K, m) held for durations (K,) [s].")
      .def("terminal_jacobian", &LinearFlow::terminal_jacobian, py::arg("nodes"),
           py::arg("transitions"), py::arg("controls"), py::arg("switch_node"),
           "dX(t_f)/dT (n, S + 1) of arcs from propagate_arcs: column i is "
           "Phi(t_f, t_k) B (u_{k-1} - u_k) at node k = switch_node[i], the last x'(t_f).")
      .def("sample_arc", &LinearFlow::sample_arc, py::arg("x"), py::arg("u"),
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
