// Constant-control arcs, integrated in one C++ call: shared by lagbang._flow (robots,
// src/flow.cpp) and lagbang._equations (the thesis's closed-form systems,
// src/equations.cpp).
//
// ArcIntegrator<Derived> integrates x' = f(x, u) at constant u and, on request, the
// variational equation Phi' = (df/dx) Phi, Phi(0) = I, stacked as y = [x (n); Phi row-major
// (n*n)]. Derived supplies the right-hand side of y (rhs) and the argument check (check_arc).
// The integrator is SciPy's DOP853 (scipy.integrate.solve_ivp(method="DOP853")) ported
// step for step: its tableau (src/dop853_coefficients.hpp), error norm, step controller and
// initial step, so an arc takes the steps solve_ivp takes on the same right-hand side
// (tests/test_equations.py). sample_arc reads its samples off the method's 7th-order dense
// output (three extra stages per step that holds a sample); propagate_arcs integrates
// consecutive arcs in one call, each started with the step the previous arc's controller
// proposed. Boost.Odeint has no DOP853 and no 8th-order method with dense output.
// Every call takes a wall-time budget `max_time` [s], checked before every attempted step;
// failures are the C++ exceptions of src/integration_errors.hpp (IntegrationFailed,
// OutOfTime) and std::invalid_argument for arguments of the wrong size. Plain C++ (Eigen and
// the standard library): the bindings (src/bindings.hpp) turn the results into NumPy arrays
// and translate the exceptions.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "dop853_coefficients.hpp"
#include "integration_errors.hpp"

namespace lagbang {

using Vector = Eigen::VectorXd;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using State = std::vector<double>;  // [x (n); Phi row-major (n*n)] or just x

inline bool all_finite(const State &y) {
  for (double value : y)
    if (!std::isfinite(value)) return false;
  return true;
}

/// `count` row-major matrices of `rows` x `cols`, one after the other: shape (count, rows, cols).
struct MatrixStack {
  long count = 0, rows = 0, cols = 0;
  std::vector<double> values;  // zero-filled

  MatrixStack(long count, long rows, long cols)
      : count(count), rows(rows), cols(cols),
        values(static_cast<std::size_t>(count * rows * cols), 0.0) {}

  double *matrix(long k) { return values.data() + k * rows * cols; }
};

/// A read-only (count, rows, cols) row-major array owned elsewhere; count < 0 for an array
/// of another number of dimensions.
struct StackView {
  const double *data = nullptr;
  long count = -1, rows = -1, cols = -1;

  const double *matrix(long k) const { return data + k * rows * cols; }
};

/// A read-only array of `size` indices owned elsewhere.
struct IndexView {
  const long long *data = nullptr;
  long size = 0;
};

/// x (n,) at an arc's end and, when asked for, its transition matrix Phi (n, n).
struct ArcEnd {
  Vector x;
  std::optional<RowMatrix> phi;
};

/// The states at the nodes of consecutive arcs (K + 1, n) and, when asked for, each arc's
/// transition matrix (K, n, n).
struct ArcNodes {
  RowMatrix nodes;
  std::optional<MatrixStack> transitions;
};

/// One arc sampled: times (S + 1,) [s], states (S + 1, n), transitions (S + 1, n, n).
struct ArcSamples {
  Vector times;
  RowMatrix states;
  MatrixStack transitions;
};

/// dX(t_f)/dT (n, S + 1) of integrated arcs (eqs. 2.14-2.16): column i is
/// Phi(t_f, t_k) F(x_k) (u_{k-1} - u_k) at node k = switch_node[i] (1 <= k <= K - 1), the
/// last column x'(t_f) = f(x_K, u_{K-1}). `nodes` (K + 1, n), `transitions` (K, n, n),
/// `inputs` (K, m). fill(x, F) fills the nonzero entries of the zeroed row-major F (n, m);
/// velocity(x, u, f) writes f(x, u) (n,).
template <class Fill, class Velocity>
RowMatrix terminal_jacobian(const RowMatrix &nodes, const StackView &transitions,
                            const RowMatrix &inputs, const IndexView &switch_node, long m,
                            Fill fill, Velocity velocity) {
  const long arcs = inputs.rows(), n = nodes.cols(), switches = switch_node.size;
  if (arcs < 1 || nodes.rows() != arcs + 1 || inputs.cols() != m || transitions.count != arcs ||
      transitions.rows != n || transitions.cols != n)
    throw std::invalid_argument("terminal_jacobian needs nodes (K + 1, n), transitions "
                                "(K, n, n) and inputs (K, m = " + std::to_string(m) + ")");
  const long long *node_of = switch_node.data;
  for (long i = 0; i < switches; ++i)
    if (node_of[i] < 1 || node_of[i] > arcs - 1)
      throw std::invalid_argument("switch nodes must lie in [1, K - 1]");
  // to_final[k] = Phi(t_f, t_k) = Phi_{K-1} ... Phi_k, for the interior nodes k.
  std::vector<RowMatrix> to_final(static_cast<std::size_t>(arcs));
  RowMatrix product = RowMatrix::Identity(n, n);
  for (long k = arcs - 1; k >= 1; --k) {
    const Eigen::Map<const RowMatrix> phi(transitions.matrix(k), n, n);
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

/// One step of DOP853 on buffers of a fixed size (scipy.integrate._ivp.rk: rk_step,
/// DOP853._estimate_error_norm, DOP853._dense_output_impl, Dop853DenseOutput).
/// stage(0) holds f at the step's start; attempt() leaves the candidate in next() and f
/// there in stage(12); accept() makes them the start of the following step.
class Dop853Step {
 public:
  explicit Dop853Step(std::size_t size)
      : stages_(dop853::kStagesExtended, State(size)),
        interpolant_(dop853::kInterpolatorPower, State(size)),
        point_(size),
        next_(size) {}

  State &stage(int s) { return stages_[static_cast<std::size_t>(s)]; }
  const State &next() const { return next_; }

  /// Step y by h with f(y) in stage(0); returns SciPy's error norm (accept when < 1).
  template <class Rhs>
  double attempt(Rhs &rhs, const State &y, double h, double rtol, double atol) {
    for (int s = 1; s < dop853::kStages; ++s) {
      combine(y, h, dop853::A[s], s, point_);
      rhs(point_, stage(s));
    }
    combine(y, h, dop853::B, dop853::kStages, next_);
    rhs(next_, stage(dop853::kStages));
    const std::size_t size = y.size();
    double err5 = 0.0, err3 = 0.0;
    for (std::size_t i = 0; i < size; ++i) {
      double e5 = 0.0, e3 = 0.0;
      for (std::size_t s = 0; s <= static_cast<std::size_t>(dop853::kStages); ++s) {
        e5 += dop853::E5[s] * stages_[s][i];
        e3 += dop853::E3[s] * stages_[s][i];
      }
      const double scale = atol + rtol * std::max(std::abs(y[i]), std::abs(next_[i]));
      err5 += (e5 / scale) * (e5 / scale);
      err3 += (e3 / scale) * (e3 / scale);
    }
    if (err5 == 0.0 && err3 == 0.0) return 0.0;
    return std::abs(h) * err5 / std::sqrt((err5 + 0.01 * err3) * static_cast<double>(size));
  }

  /// The dense output of the attempted step y -> next() of length h: three more stages.
  template <class Rhs>
  void prepare_dense(Rhs &rhs, const State &y, double h) {
    for (int s = dop853::kStages + 1; s < dop853::kStagesExtended; ++s) {
      combine(y, h, dop853::A[s], s, point_);
      rhs(point_, stage(s));
    }
    const State &f_old = stage(0), &f_new = stage(dop853::kStages);
    for (std::size_t i = 0; i < y.size(); ++i) {
      const double delta = next_[i] - y[i];
      interpolant_[0][i] = delta;
      interpolant_[1][i] = h * f_old[i] - delta;
      interpolant_[2][i] = 2.0 * delta - h * (f_new[i] + f_old[i]);
    }
    for (std::size_t r = 0; r + 3 < interpolant_.size(); ++r) {
      State &row = interpolant_[r + 3];
      std::fill(row.begin(), row.end(), 0.0);
      accumulate(h, dop853::D[r], dop853::kStagesExtended, row);
    }
  }

  /// y at the fraction theta in [0, 1] of the step prepared by prepare_dense, into out.
  void interpolate(double theta, const State &y, double *out) const {
    for (std::size_t i = 0; i < y.size(); ++i) {
      double value = 0.0;
      bool odd = false;  // Horner in theta and 1 - theta, alternately, from the highest term
      for (auto row = interpolant_.rbegin(); row != interpolant_.rend(); ++row, odd = !odd)
        value = (value + (*row)[i]) * (odd ? 1.0 - theta : theta);
      out[i] = value + y[i];
    }
  }

  /// y <- next(), and f there becomes stage 0 of the following step.
  void accept(State &y) {
    y.swap(next_);
    stages_[0].swap(stages_[dop853::kStages]);
  }

 private:
  /// out = y + h sum_{j < count} a[j] stage(j).
  void combine(const State &y, double h, const double *a, int count, State &out) const {
    std::copy(y.begin(), y.end(), out.begin());
    accumulate(h, a, count, out);
  }

  /// out += h sum_{j < count} a[j] stage(j), skipping the tableau's zeros.
  void accumulate(double h, const double *a, int count, State &out) const {
    for (int j = 0; j < count; ++j) {
      if (a[j] == 0.0) continue;
      const double weight = h * a[j];
      const State &k = stages_[static_cast<std::size_t>(j)];
      for (std::size_t i = 0; i < out.size(); ++i) out[i] += weight * k[i];
    }
  }

  std::vector<State> stages_;       // K (16, size): 12 stages, f at the new point, 3 extra
  std::vector<State> interpolant_;  // F (7, size) of Dop853DenseOutput
  State point_, next_;
};

/// CRTP base: Derived has `long states() const`, `void check_arc(const Vector &x,
/// const Vector &u) const` and `void rhs(const State &y, State &dy, const Vector &u)`, where
/// y holds x alone (size n) or x and Phi (size n + n*n); for input_matrices also
/// `long inputs() const` and `void fill_input_matrix(const double *x, double *F)`, which fills
/// the nonzero entries of the zeroed row-major F (n, inputs).
template <class Derived>
class ArcIntegrator {
 public:
  /// x_end (n,) and, with `transition`, Phi (n, n) after `duration` [s] at constant u,
  /// within `max_time` [s] of wall time (else OutOfTime).
  ArcEnd propagate(const Vector &x, const Vector &u, double duration, bool transition,
                   double rtol, double atol, double max_time) {
    self().check_arc(x, u);
    const Deadline deadline(max_time);
    const long n = self().states();
    State y = initial(x, transition);
    if (duration > 0.0) {
      Dop853Step stepper(y.size());
      integrate(stepper, y, u, duration, rtol, atol, deadline, nullptr);
    }
    ArcEnd end{Eigen::Map<const Vector>(y.data(), n), std::nullopt};
    if (transition) end.phi = Eigen::Map<const RowMatrix>(y.data() + n, n, n);
    return end;
  }

  /// Consecutive arcs from x: row k of `controls` (K, m) held for durations[k] [s] (>= 0).
  /// Returns the node states (K + 1, n) and, with `transition`, the arcs' transition
  /// matrices (K, n, n). Each arc
  /// starts with the step the previous one would have taken next, not with a fresh
  /// initial-step guess: short arcs then take one or two steps. All arcs within `max_time` [s]
  /// of wall time (else OutOfTime).
  ArcNodes propagate_arcs(const Vector &x, const RowMatrix &controls, const Vector &durations,
                          bool transition, double rtol, double atol, double max_time) {
    const long n = self().states(), arcs = durations.size();
    if (controls.rows() != arcs)
      throw std::invalid_argument("controls need one row per duration");
    const Deadline deadline(max_time);
    ArcNodes out{RowMatrix(arcs + 1, n), std::nullopt};
    if (transition) out.transitions.emplace(arcs, n, n);
    double *node = out.nodes.data();
    if (x.size() != n) throw std::invalid_argument("x needs n = " + std::to_string(n) + " entries");
    std::copy(x.data(), x.data() + n, node);
    Vector start = x, u;
    double step = 0.0;  // none yet: the first arc guesses one
    Dop853Step stepper(static_cast<std::size_t>(transition ? n + n * n : n));  // for every arc
    for (long k = 0; k < arcs; ++k) {
      u = controls.row(k).transpose();
      self().check_arc(start, u);
      deadline.check();
      State y = initial(start, transition);
      if (durations[k] > 0.0)
        integrate(stepper, y, u, durations[k], rtol, atol, deadline, nullptr, &step);
      std::copy(y.begin(), y.begin() + n, node + (k + 1) * n);
      if (transition) std::copy(y.begin() + n, y.end(), out.transitions->matrix(k));
      start = Eigen::Map<const Vector>(y.data(), n);
    }
    return out;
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
  MatrixStack input_matrices(const RowMatrix &states) {
    const long n = self().states(), m = self().inputs(), count = states.rows();
    if (states.cols() != n)
      throw std::invalid_argument("input_matrices needs states of shape (K, " +
                                  std::to_string(n) + ")");
    MatrixStack out(count, n, m);
    for (long k = 0; k < count; ++k) self().fill_input_matrix(states.row(k).data(), out.matrix(k));
    return out;
  }

  /// dX(t_f)/dT (n, S + 1) of arcs integrated by propagate_arcs; see lagbang::terminal_jacobian.
  RowMatrix terminal_jacobian(const RowMatrix &nodes, const StackView &transitions,
                              const RowMatrix &inputs, const IndexView &switch_node) {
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

  /// The times, states and transitions (samples + 1 of each) at the ends of `samples`
  /// equal sub-intervals of the arc: the arc's ends from the steps, the others from the
  /// dense output of the step that holds them; within `max_time` [s] of wall time (else
  /// OutOfTime).
  ArcSamples sample_arc(const Vector &x, const Vector &u, double duration, long samples,
                        double rtol, double atol, double max_time) {
    self().check_arc(x, u);
    const Deadline deadline(max_time);
    if (!(duration > 0.0) || samples < 1)
      throw std::invalid_argument("sample_arc needs duration > 0 and samples >= 1");
    const long n = self().states(), width = n + n * n;
    ArcSamples out{Vector(samples + 1), RowMatrix(samples + 1, n), MatrixStack(samples + 1, n, n)};
    double *times = out.times.data();  // numpy.linspace(0, duration, samples + 1)
    const double spacing = duration / static_cast<double>(samples);
    for (long i = 0; i < samples; ++i) times[i] = static_cast<double>(i) * spacing;
    times[samples] = duration;
    std::vector<double> values(static_cast<std::size_t>((samples + 1) * width));
    State y = initial(x, true);
    std::copy(y.begin(), y.end(), values.begin());
    long pending = 1;  // the next sample to fill
    const auto observe = [&](double t, double t_new, const State &y_new, auto &dense) {
      for (; pending < samples && times[pending] <= t_new; ++pending)
        dense((times[pending] - t) / (t_new - t), values.data() + pending * width);
      if (t_new >= duration)
        std::copy(y_new.begin(), y_new.end(), values.data() + samples * width);
    };
    Dop853Step stepper(y.size());
    integrate(stepper, y, u, duration, rtol, atol, deadline, observe);
    for (long k = 0; k <= samples; ++k) {
      const double *row = values.data() + k * width;
      std::copy(row, row + n, out.states.row(k).data());
      std::copy(row + n, row + width, out.transitions.matrix(k));
    }
    return out;
  }

 private:
  static constexpr long kMaxAttempts = 1000000;  // SciPy's nsteps in ControlAffineSystem._integrate
  static constexpr double kSafety = 0.9, kMinFactor = 0.2, kMaxFactor = 10.0;  // SciPy's rk.py
  static constexpr double kErrorExponent = -1.0 / 8.0;  // -1 / (error estimator order + 1)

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

  /// SciPy's select_initial_step (scipy.integrate._ivp.common) for an arc of `duration`.
  template <class Rhs>
  static double initial_step(Rhs &rhs, const State &y, const State &f0, double duration,
                             double rtol, double atol) {
    const std::size_t size = y.size();
    const double count = static_cast<double>(size);
    double d0 = 0.0, d1 = 0.0;
    for (std::size_t i = 0; i < size; ++i) {
      const double scale = atol + rtol * std::abs(y[i]);
      d0 += (y[i] / scale) * (y[i] / scale);
      d1 += (f0[i] / scale) * (f0[i] / scale);
    }
    d0 = std::sqrt(d0 / count);
    d1 = std::sqrt(d1 / count);
    const double h0 = std::min(d0 < 1e-5 || d1 < 1e-5 ? 1e-6 : 0.01 * d0 / d1, duration);
    State y1(size), f1(size);
    for (std::size_t i = 0; i < size; ++i) y1[i] = y[i] + h0 * f0[i];
    rhs(y1, f1);
    double d2 = 0.0;
    for (std::size_t i = 0; i < size; ++i) {
      const double scale = atol + rtol * std::abs(y[i]);
      d2 += ((f1[i] - f0[i]) / scale) * ((f1[i] - f0[i]) / scale);
    }
    d2 = std::sqrt(d2 / count) / h0;
    const double h1 = d1 <= 1e-15 && d2 <= 1e-15 ? std::max(1e-6, h0 * 1e-3)
                                                 : std::pow(0.01 / std::max(d1, d2), 1.0 / 8.0);
    return std::min({100.0 * h0, h1, duration});
  }

  /// Integrate y from t = 0 to duration on `stepper` (of y's size, reused across arcs), as
  /// SciPy's RungeKutta._step_impl steps (no max_step), checking `deadline` before every
  /// attempted step. After each accepted step from t to
  /// t_new, observe(t, t_new, y_new, dense) may call dense(theta, out) for y at
  /// t + theta (t_new - t) (y is still the step's start then). With `step`, *step > 0 is the first step tried (else SciPy's
  /// guess), and on return *step is the step the controller proposed before the last one
  /// was cut to end at `duration`.
  template <class Observe>
  void integrate(Dop853Step &stepper, State &y, const Vector &u, double duration, double rtol,
                 double atol, const Deadline &deadline, Observe observe,
                 double *step = nullptr) {
    const long n = self().states();
    const State start(y.begin(), y.begin() + n);
    auto rhs = [this, &u](const State &state, State &derivative) {
      self().rhs(state, derivative, u);
    };
    rhs(y, stepper.stage(0));
    double h_abs = step && *step > 0.0
                       ? *step
                       : initial_step(rhs, y, stepper.stage(0), duration, rtol, atol);
    double proposed = h_abs;  // the controller's step before the arc's end cuts it
    double t = 0.0;
    // A step that ends within round-off of duration ends the arc: the remainder (t is a
    // sum of steps) would be too short to take.
    const double round_off = 16.0 * std::numeric_limits<double>::epsilon() * duration;
    long attempts = 0;
    while (t < duration) {
      const double min_step = 10.0 * (std::nextafter(t, duration + 1.0) - t);
      h_abs = std::max(h_abs, min_step);
      bool rejected = false;
      double h = 0.0, t_new = 0.0, factor = 1.0;
      for (;;) {
        if (++attempts > kMaxAttempts || !(h_abs >= min_step))
          throw IntegrationFailed(duration, start.data(), n);
        deadline.check();
        proposed = h_abs;
        t_new = std::min(t + h_abs, duration);
        h = t_new - t;
        const double error = stepper.attempt(rhs, y, h, rtol, atol);
        if (error < 1.0) {
          factor = error == 0.0
                       ? kMaxFactor
                       : std::min(kMaxFactor, kSafety * std::pow(error, kErrorExponent));
          if (rejected) factor = std::min(1.0, factor);
          break;
        }
        // a NaN error rejects the step too (SciPy: max(MIN_FACTOR, nan) is MIN_FACTOR)
        const double shrink = kSafety * std::pow(error, kErrorExponent);
        h_abs *= shrink > kMinFactor ? shrink : kMinFactor;
        rejected = true;
      }
      if (!all_finite(stepper.next())) throw IntegrationFailed(duration, start.data(), n);
      if (duration - t_new <= round_off) t_new = duration;
      if constexpr (!std::is_same_v<Observe, std::nullptr_t>) {
        bool prepared = false;
        auto dense = [&](double theta, double *out) {
          if (!prepared) stepper.prepare_dense(rhs, y, h);
          prepared = true;
          stepper.interpolate(theta, y, out);
        };
        observe(t, t_new, stepper.next(), dense);
      }
      stepper.accept(y);
      t = t_new;
      h_abs = h * factor;
    }
    if (step) *step = proposed;
  }
};

}  // namespace lagbang
