// The coarse transcription's shooting (lagbang/search/transcription.py) in one C++ call:
// piecewise-constant inputs on N equal steps, one classical Runge-Kutta step each, and the
// exact derivative of the terminal state with respect to every step's input and to the step
// length. Any flow of src/arc_integrator.hpp's contract (ArcFlow, GeneratedFlow): its rhs on
// [x; Phi = I] gives f and df/dx at each stage, fill_input_matrix gives F. Plain C++ (Eigen).
#pragma once

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "arc_integrator.hpp"

namespace lagbang {

/// x_N (n,), dx_N/du_k (N, n, m) and dx_N/dh (n,) of a shooting.
struct ShootingEnd {
  Vector x;
  MatrixStack by_inputs;
  Vector by_step;
};

/// Shoot from x0 with row k of `inputs` (N, m) held for one RK4 step of length h [s].
template <class Flow>
ShootingEnd rk4_shooting(Flow &flow, const Vector &x0, const RowMatrix &inputs, double h) {
  const long n = flow.states(), m = flow.inputs(), steps = inputs.rows(), width = n + m + 1;
  if (x0.size() != n || inputs.cols() != m || steps < 1)
    throw std::invalid_argument("rk4_shooting needs x0 (" + std::to_string(n) +
                                ",) and inputs (N >= 1, " + std::to_string(m) + ")");
  static constexpr std::array<double, 4> kNode{0.0, 0.5, 0.5, 1.0};
  static constexpr std::array<double, 4> kWeight{1.0, 2.0, 2.0, 1.0};
  State y(static_cast<std::size_t>(n + n * n)), dy(y.size());
  RowMatrix seed = RowMatrix::Zero(n, width);
  seed.leftCols(n).setIdentity();
  RowMatrix F(n, m), dz(n, width), slope_derivative(n, width);
  std::array<Vector, 4> slope;
  std::array<RowMatrix, 4> derivative;
  std::vector<RowMatrix> step_derivative(static_cast<std::size_t>(steps));
  Vector x = x0, z(n), u(m);
  // rhs reads y = [z; Phi] and writes dy = [f; (df/dx) Phi]: with Phi = I, df/dx itself.
  Eigen::Map<RowMatrix>(y.data() + n, n, n).setIdentity();
  for (long k = 0; k < steps; ++k) {
    u = inputs.row(k).transpose();
    flow.check_arc(x, u);
    for (int s = 0; s < 4; ++s) {
      if (s == 0) {
        z = x;
        dz = seed;
      } else {
        const double c = kNode[static_cast<std::size_t>(s)] * h;
        z = x + c * slope[static_cast<std::size_t>(s - 1)];
        dz = seed + c * derivative[static_cast<std::size_t>(s - 1)];
        dz.col(width - 1) += kNode[static_cast<std::size_t>(s)] * slope[static_cast<std::size_t>(s - 1)];
      }
      std::copy(z.data(), z.data() + n, y.begin());
      flow.rhs(y, dy, u);
      const Eigen::Map<const RowMatrix> A(dy.data() + n, n, n);
      F.setZero();
      flow.fill_input_matrix(z.data(), F.data());
      slope[static_cast<std::size_t>(s)] = Eigen::Map<const Vector>(dy.data(), n);
      RowMatrix &dk = derivative[static_cast<std::size_t>(s)];
      dk.noalias() = A * dz;
      dk.middleCols(n, m) += F;
    }
    Vector rate = Vector::Zero(n);
    slope_derivative.setZero();
    for (std::size_t s = 0; s < 4; ++s) {
      rate += kWeight[s] / 6.0 * slope[s];
      slope_derivative += kWeight[s] / 6.0 * derivative[s];
    }
    RowMatrix &D = step_derivative[static_cast<std::size_t>(k)];
    D = seed + h * slope_derivative;
    D.col(width - 1) += rate;
    x += h * rate;
  }
  ShootingEnd end{x, MatrixStack(steps, n, m), Vector::Zero(n)};
  RowMatrix to_end = RowMatrix::Identity(n, n);
  for (long k = steps - 1; k >= 0; --k) {
    const RowMatrix &D = step_derivative[static_cast<std::size_t>(k)];
    Eigen::Map<RowMatrix>(end.by_inputs.matrix(k), n, m).noalias() = to_end * D.middleCols(n, m);
    end.by_step.noalias() += to_end * D.col(width - 1);
    to_end = (to_end * D.leftCols(n)).eval();
  }
  return end;
}

}  // namespace lagbang
