// LinearFlow: x' = A x + B u, the arc calls of src/arc_integrator.hpp by the matrix
// exponential of Eigen's MatrixFunctions (Pade scaling and squaring, the algorithm family of
// SciPy's expm), exact up to round-off: no integrator and no tolerance. Plain C++;
// lagbang._equations binds it for lagbang.LinearSystem (eqs. 2.1, 5.1).
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

#include <unsupported/Eigen/MatrixFunctions>

#include "arc_integrator.hpp"

namespace lagbang {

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

  /// x_end (n,) and, with `transition`, Phi (n, n) after `duration` [s] at constant u
  /// (tolerances and budget unused: one exponential).
  ArcEnd propagate(const Vector &x, const Vector &u, double duration, bool transition, double,
                   double, double) const {
    check(x.size(), u.size());
    const Eigen::MatrixXd flow = exponential(duration);
    ArcEnd end{flow.topLeftCorner(n_, n_) * x + flow.topRightCorner(n_, m_) * u, std::nullopt};
    if (transition) end.phi = flow.topLeftCorner(n_, n_);
    return end;
  }

  /// dX(t_f)/dT (n, S + 1) of arcs from propagate_arcs; see lagbang::terminal_jacobian.
  RowMatrix terminal_jacobian(const RowMatrix &nodes, const StackView &transitions,
                              const RowMatrix &controls, const IndexView &switch_node) const {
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

  /// The node states (K + 1, n) and, with `transition`, the transitions (K, n, n): row k of
  /// `controls` (K, m) held for durations[k] [s] (tolerances unused), within `max_time` [s]
  /// of wall time (checked before every arc; else OutOfTime).
  ArcNodes propagate_arcs(const Vector &x, const RowMatrix &controls, const Vector &durations,
                          bool transition, double, double, double max_time) const {
    const long arcs = durations.size();
    if (controls.rows() != arcs) throw std::invalid_argument("controls need one row per duration");
    const Deadline deadline(max_time);
    check(x.size(), controls.cols());
    ArcNodes out{RowMatrix(arcs + 1, n_), std::nullopt};
    if (transition) out.transitions.emplace(arcs, n_, n_);
    RowMatrix &node = out.nodes;
    Vector u;
    node.row(0) = x.transpose();
    for (long k = 0; k < arcs; ++k) {
      deadline.check();
      u = controls.row(k).transpose();
      const Eigen::MatrixXd flow = exponential(durations[k]);
      node.row(k + 1) = (flow.topLeftCorner(n_, n_) * node.row(k).transpose() +
                         flow.topRightCorner(n_, m_) * u)
                            .transpose();
      if (transition)
        Eigen::Map<RowMatrix>(out.transitions->matrix(k), n_, n_) = flow.topLeftCorner(n_, n_);
    }
    return out;
  }

  /// Times (samples + 1,), states and transitions from the arc's start at `samples` equal
  /// sub-intervals of one arc: one exponential, repeated (tolerances and budget unused).
  ArcSamples sample_arc(const Vector &x, const Vector &u, double duration, long samples, double,
                        double, double) const {
    check(x.size(), u.size());
    if (!(duration > 0.0) || samples < 1)
      throw std::invalid_argument("sample_arc needs duration > 0 and samples >= 1");
    const double spacing = duration / static_cast<double>(samples);
    const Eigen::MatrixXd flow = exponential(spacing);
    const Eigen::MatrixXd phi = flow.topLeftCorner(n_, n_);
    const Vector drive = flow.topRightCorner(n_, m_) * u;
    ArcSamples out{Vector(samples + 1), RowMatrix(samples + 1, n_),
                   MatrixStack(samples + 1, n_, n_)};
    out.states.row(0) = x.transpose();
    Eigen::Map<RowMatrix>(out.transitions.matrix(0), n_, n_).setIdentity();
    for (long k = 0; k < samples; ++k) {
      out.times[k] = static_cast<double>(k) * spacing;  // as numpy.linspace
      out.states.row(k + 1) = (phi * out.states.row(k).transpose() + drive).transpose();
      const Eigen::Map<const RowMatrix> before(out.transitions.matrix(k), n_, n_);
      Eigen::Map<RowMatrix>(out.transitions.matrix(k + 1), n_, n_) = phi * before;
    }
    out.times[samples] = duration;
    return out;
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

}  // namespace lagbang
