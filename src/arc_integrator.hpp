// Constant-control arcs, integrated in one C++ call: shared by lagbang._flow (robots,
// src/flow.cpp) and lagbang._equations (the thesis's closed-form systems,
// src/equations.cpp).
//
// ArcIntegrator<Derived> integrates x' = f(x, u) at constant u and, on request, the
// variational equation Phi' = (df/dx) Phi, Phi(0) = I, stacked as y = [x (n); Phi row-major
// (n*n)]. Derived supplies the right-hand side of y (rhs) and the argument check (check_arc).
// The integrator is Boost.Odeint's Runge-Kutta-Fehlberg 7(8) under a step controller with
// the tolerances of SciPy's DOP853 (atol + rtol |y| on every component, state and Phi alike),
// started with DOP853's initial-step guess; propagate_arcs integrates consecutive arcs in one
// call, each started with the step the previous arc's controller proposed.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <boost/numeric/odeint/stepper/controlled_runge_kutta.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta_fehlberg78.hpp>

#include <Eigen/Core>
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

namespace lagbang {

namespace py = pybind11;
namespace odeint = boost::numeric::odeint;

using Vector = Eigen::VectorXd;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using State = std::vector<double>;  // [x (n); Phi row-major (n*n)] or just x

/// Raise Python's FloatingPointError with the arc's start state.
[[noreturn]] inline void integration_failed(double duration, const double *x, long n) {
  std::string state = "[";
  char buffer[32];
  for (long i = 0; i < n; ++i) {
    std::snprintf(buffer, sizeof buffer, i ? " %.8g" : "%.8g", x[i]);
    state += buffer;
  }
  char head[64];
  std::snprintf(head, sizeof head, "%.6g", duration);
  const std::string message = std::string("integration failed over an interval of ") + head +
                              " s from x=" + state +
                              "]: the dynamics diverge or are singular on this arc";
  PyErr_SetString(PyExc_FloatingPointError, message.c_str());
  throw py::error_already_set();
}

inline bool all_finite(const State &y) {
  for (double value : y)
    if (!std::isfinite(value)) return false;
  return true;
}

using Transitions = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Indices = py::array_t<long long, py::array::c_style | py::array::forcecast>;

/// dX(t_f)/dT (n, S + 1) of integrated arcs (eqs. 2.14-2.16): column i is
/// Phi(t_f, t_k) F(x_k) (u_{k-1} - u_k) at node k = switch_node[i] (1 <= k <= K - 1), the
/// last column x'(t_f) = f(x_K, u_{K-1}). `nodes` (K + 1, n), `transitions` (K, n, n),
/// `inputs` (K, m). fill(x, F) fills the nonzero entries of the zeroed row-major F (n, m);
/// velocity(x, u, f) writes f(x, u) (n,).
template <class Fill, class Velocity>
RowMatrix terminal_jacobian(const RowMatrix &nodes, const Transitions &transitions,
                            const RowMatrix &inputs, const Indices &switch_node, long m,
                            Fill fill, Velocity velocity) {
  const long arcs = inputs.rows(), n = nodes.cols(), switches = switch_node.size();
  if (arcs < 1 || nodes.rows() != arcs + 1 || inputs.cols() != m || transitions.ndim() != 3 ||
      transitions.shape(0) != arcs || transitions.shape(1) != n || transitions.shape(2) != n)
    throw std::invalid_argument("terminal_jacobian needs nodes (K + 1, n), transitions "
                                "(K, n, n) and inputs (K, m = " + std::to_string(m) + ")");
  const long long *node_of = switch_node.data();
  for (long i = 0; i < switches; ++i)
    if (node_of[i] < 1 || node_of[i] > arcs - 1)
      throw std::invalid_argument("switch nodes must lie in [1, K - 1]");
  // to_final[k] = Phi(t_f, t_k) = Phi_{K-1} ... Phi_k, for the interior nodes k.
  std::vector<RowMatrix> to_final(static_cast<std::size_t>(arcs));
  RowMatrix product = RowMatrix::Identity(n, n);
  for (long k = arcs - 1; k >= 1; --k) {
    const Eigen::Map<const RowMatrix> phi(transitions.data(k, 0, 0), n, n);
    product = (product * phi).eval();
    to_final[static_cast<std::size_t>(k)] = product;
  }
  RowMatrix out(n, switches + 1);
  RowMatrix F(n, m);
  Vector jump(m), drive(n);
  for (long i = 0; i < switches; ++i) {
    const long k = static_cast<long>(node_of[i]);
    F.setZero();
    fill(nodes.row(k).data(), F.data());
    jump = (inputs.row(k - 1) - inputs.row(k)).transpose();
    drive.noalias() = F * jump;
    out.col(i).noalias() = to_final[static_cast<std::size_t>(k)] * drive;
  }
  Vector rate(n);
  velocity(nodes.row(arcs).data(), Vector(inputs.row(arcs - 1).transpose()), rate.data());
  out.col(switches) = rate;
  return out;
}

/// CRTP base: Derived has `long states() const`, `void check_arc(const Vector &x,
/// const Vector &u) const` and `void rhs(const State &y, State &dy, const Vector &u)`, where
/// y holds x alone (size n) or x and Phi (size n + n*n); for input_matrices also
/// `long inputs() const` and `void fill_input_matrix(const double *x, double *F)`, which fills
/// the nonzero entries of the zeroed row-major F (n, inputs).
template <class Derived>
class ArcIntegrator {
 public:
  /// (x_end (n,), Phi (n, n) or None) after `duration` [s] at constant u.
  py::tuple propagate(const Vector &x, const Vector &u, double duration, bool transition,
                      double rtol, double atol) {
    self().check_arc(x, u);
    const long n = self().states();
    State y = initial(x, transition);
    if (duration > 0.0) integrate(y, u, duration, duration, rtol, atol, nullptr);
    py::array_t<double> x_end(n, y.data());
    if (!transition) return py::make_tuple(x_end, py::none());
    return py::make_tuple(x_end, py::array_t<double>(std::vector<py::ssize_t>{n, n}, y.data() + n));
  }

  /// Consecutive arcs from x: row k of `controls` (K, m) held for durations[k] [s] (>= 0).
  /// Returns (node states (K + 1, n), transition matrices (K, n, n) or None). Each arc
  /// starts with the step the previous one would have taken next, not with a fresh
  /// initial-step guess: short arcs then take one or two steps.
  py::tuple propagate_arcs(const Vector &x, const RowMatrix &controls, const Vector &durations,
                           bool transition, double rtol, double atol) {
    const long n = self().states(), arcs = durations.size();
    if (controls.rows() != arcs)
      throw std::invalid_argument("controls need one row per duration");
    py::array_t<double> nodes(std::vector<py::ssize_t>{arcs + 1, n});
    py::array_t<double> phis(std::vector<py::ssize_t>{transition ? arcs : 0, n, n});
    double *node = nodes.mutable_data();
    double *phi = phis.mutable_data();
    std::copy(x.data(), x.data() + n, node);
    Vector start = x, u;
    double step = 0.0;  // none yet: the first arc guesses one
    for (long k = 0; k < arcs; ++k) {
      u = controls.row(k).transpose();
      self().check_arc(start, u);
      State y = initial(start, transition);
      if (durations[k] > 0.0)  // no step cap: the arc's end cuts the last step anyway
        integrate(y, u, durations[k], std::numeric_limits<double>::infinity(), rtol, atol,
                  nullptr, &step);
      std::copy(y.begin(), y.begin() + n, node + (k + 1) * n);
      if (transition) std::copy(y.begin() + n, y.end(), phi + k * n * n);
      start = Eigen::Map<const Vector>(y.data(), n);
    }
    if (!transition) return py::make_tuple(nodes, py::none());
    return py::make_tuple(nodes, phis);
  }

  /// Right-hand sides f(x_k, u_k) of the rows of `states` (K, n) and `inputs` (K, m): (K, n).
  RowMatrix velocities(const RowMatrix &states, const RowMatrix &inputs) {
    const long n = self().states();
    if (states.rows() != inputs.rows() || states.cols() != n)
      throw std::invalid_argument("velocities needs states (K, " + std::to_string(n) +
                                  ") and inputs with one row per state");
    RowMatrix out(states.rows(), n);
    State y(static_cast<std::size_t>(n)), dy(static_cast<std::size_t>(n));
    Vector u;
    if (states.rows() > 0)  // one size check: every row has the same sizes
      self().check_arc(states.row(0).transpose(), inputs.row(0).transpose());
    for (long k = 0; k < states.rows(); ++k) {
      u = inputs.row(k).transpose();
      velocity(states.row(k).data(), u, out.row(k).data(), y, dy);
    }
    return out;
  }

  /// Input matrices F(x_k) of the rows of `states` (K, n): shape (K, n, inputs).
  py::array_t<double> input_matrices(const RowMatrix &states) {
    const long n = self().states(), m = self().inputs(), count = states.rows();
    if (states.cols() != n)
      throw std::invalid_argument("input_matrices needs states of shape (K, " +
                                  std::to_string(n) + ")");
    py::array_t<double> out(std::vector<py::ssize_t>{count, n, m});
    double *F = out.mutable_data();
    std::fill(F, F + count * n * m, 0.0);
    for (long k = 0; k < count; ++k) self().fill_input_matrix(states.row(k).data(), F + k * n * m);
    return out;
  }

  /// dX(t_f)/dT (n, S + 1) of arcs integrated by propagate_arcs; see lagbang::terminal_jacobian.
  RowMatrix terminal_jacobian(const RowMatrix &nodes, const Transitions &transitions,
                              const RowMatrix &inputs, const Indices &switch_node) {
    const long n = self().states();
    if (nodes.cols() != n)
      throw std::invalid_argument("terminal_jacobian needs nodes of shape (K + 1, " +
                                  std::to_string(n) + ")");
    State y(static_cast<std::size_t>(n)), dy(static_cast<std::size_t>(n));
    return lagbang::terminal_jacobian(
        nodes, transitions, inputs, switch_node, self().inputs(),
        [this](const double *x, double *F) { self().fill_input_matrix(x, F); },
        [this, &y, &dy](const double *x, const Vector &u, double *f) {
          velocity(x, u, f, y, dy);
        });
  }

  /// (times (N,), states (N, n), transitions (N, n, n)) at t = 0 and every accepted step,
  /// the step capped at duration / samples.
  py::tuple sample_arc(const Vector &x, const Vector &u, double duration, long samples,
                       double rtol, double atol) {
    self().check_arc(x, u);
    if (!(duration > 0.0) || samples < 1)
      throw std::invalid_argument("sample_arc needs duration > 0 and samples >= 1");
    const long n = self().states();
    std::vector<double> times;
    std::vector<double> values;
    const auto record = [&](double t, const State &y) {
      times.push_back(t);
      values.insert(values.end(), y.begin(), y.end());
    };
    State y = initial(x, true);
    integrate(y, u, duration, duration / static_cast<double>(samples), rtol, atol, record);
    const long count = static_cast<long>(times.size());
    py::array_t<double> t_out(count, times.data());
    py::array_t<double> x_out(std::vector<py::ssize_t>{count, n});
    py::array_t<double> phi_out(std::vector<py::ssize_t>{count, n, n});
    double *xs = x_out.mutable_data();
    double *phis = phi_out.mutable_data();
    const std::size_t width = static_cast<std::size_t>(n + n * n);
    for (long k = 0; k < count; ++k) {
      const double *row = values.data() + k * width;
      std::copy(row, row + n, xs + k * n);
      std::copy(row + n, row + width, phis + k * n * n);
    }
    return py::make_tuple(t_out, x_out, phi_out);
  }

 private:
  using Stepper = odeint::runge_kutta_fehlberg78<State>;
  using ErrorChecker =
      odeint::default_error_checker<double, odeint::range_algebra, odeint::default_operations>;
  using StepAdjuster = odeint::default_step_adjuster<double, double>;
  using Controlled = odeint::controlled_runge_kutta<Stepper, ErrorChecker, StepAdjuster>;

  static constexpr long kMaxAttempts = 1000000;  // SciPy's nsteps in ControlAffineSystem._integrate
  static constexpr int kOrder = 8;               // order used by the initial-step guess

  Derived &self() { return static_cast<Derived &>(*this); }

  /// f(x, u) (n,) into f, through rhs on the state-only buffers y and dy (size n).
  void velocity(const double *x, const Vector &u, double *f, State &y, State &dy) {
    std::copy(x, x + y.size(), y.begin());
    self().rhs(y, dy, u);
    std::copy(dy.begin(), dy.end(), f);
  }

  State initial(const Vector &x, bool transition) {
    const long n = self().states();
    State y(x.data(), x.data() + n);
    if (transition) {
      y.resize(static_cast<std::size_t>(n + n * n), 0.0);
      for (long i = 0; i < n; ++i) y[static_cast<std::size_t>(n + i * n + i)] = 1.0;
    }
    return y;
  }

  /// DOP853's initial step (Hairer, Norsett & Wanner, Solving ODEs I, II.4), at most max_dt.
  double initial_step(const State &y, const State &f0, const Vector &u, double max_dt,
                      double rtol, double atol) {
    const std::size_t size = y.size();
    double dnf = 0.0, dny = 0.0;
    for (std::size_t i = 0; i < size; ++i) {
      const double scale = atol + rtol * std::abs(y[i]);
      dnf += (f0[i] / scale) * (f0[i] / scale);
      dny += (y[i] / scale) * (y[i] / scale);
    }
    double h = (dnf <= 1e-10 || dny <= 1e-10) ? 1e-6 : std::sqrt(dny / dnf) * 0.01;
    h = std::min(h, max_dt);
    State y1(size), f1(size);
    for (std::size_t i = 0; i < size; ++i) y1[i] = y[i] + h * f0[i];
    self().rhs(y1, f1, u);
    double der2 = 0.0;
    for (std::size_t i = 0; i < size; ++i) {
      const double scale = atol + rtol * std::abs(y[i]);
      der2 += ((f1[i] - f0[i]) / scale) * ((f1[i] - f0[i]) / scale);
    }
    der2 = std::sqrt(der2) / h;
    const double der12 = std::max(std::abs(der2), std::sqrt(dnf));
    const double h1 = der12 <= 1e-15 ? std::max(1e-6, h * 1e-3)
                                     : std::pow(0.01 / der12, 1.0 / kOrder);
    return std::min({100.0 * h, h1, max_dt});
  }

  /// Integrate y from t = 0 to duration with steps of at most max_dt; record(t, y) sees
  /// t = 0 and every accepted step, the last one at t = duration exactly. With `step`,
  /// *step > 0 is the first step tried (else DOP853's guess), and on return *step is the
  /// step the controller proposed before the last one was cut to end at `duration`.
  template <class Record>
  void integrate(State &y, const Vector &u, double duration, double max_dt, double rtol,
                 double atol, Record record, double *step = nullptr) {
    const long n = self().states();
    const State start(y.begin(), y.begin() + n);
    const auto system = [this, &u](const State &state, State &derivative, double) {
      self().rhs(state, derivative, u);
    };
    Controlled stepper(ErrorChecker(atol, rtol, 1.0, 0.0), StepAdjuster(max_dt));
    State dydt(y.size());
    system(y, dydt, 0.0);
    double dt = step && *step > 0.0 ? std::min(*step, max_dt)
                                    : initial_step(y, dydt, u, max_dt, rtol, atol);
    double proposed = dt;  // the controller's step before the arc's end cuts it
    double t = 0.0;
    if constexpr (!std::is_same_v<Record, std::nullptr_t>) record(t, y);
    const double round_off = 16.0 * std::numeric_limits<double>::epsilon() * duration;
    for (long attempt = 0; t < duration; ++attempt) {
      const bool last = t + dt >= duration;
      proposed = dt;
      if (last) dt = duration - t;
      if (attempt >= kMaxAttempts || !(dt > round_off)) integration_failed(duration, start.data(), n);
      if (stepper.try_step(system, y, dydt, t, dt) != odeint::success) continue;
      if (!all_finite(y)) integration_failed(duration, start.data(), n);
      // A step that ends within round-off of duration ends the arc: the remainder
      // (t is a sum of steps) would be too short to take.
      if (last || duration - t <= round_off) t = duration;
      if constexpr (!std::is_same_v<Record, std::nullptr_t>) record(t, y);
      if (t < duration) system(y, dydt, t);
    }
    if (step) *step = proposed;
  }
};

}  // namespace lagbang
