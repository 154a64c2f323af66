// What the arc integrator (src/arc_integrator.hpp) throws, and the wall-clock deadline it
// checks: plain C++, no Python. The bindings (src/bindings.hpp) translate the exceptions.
#pragma once

#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace lagbang {

/// An arc's solution stopped being finite, or its steps shrank below round-off.
class IntegrationFailed : public std::runtime_error {
 public:
  /// The message names the arc's length [s] and its start state x (n,).
  IntegrationFailed(double duration, const double *x, long n)
      : std::runtime_error(describe(duration, x, n)) {}

 private:
  static std::string describe(double duration, const double *x, long n) {
    std::string state = "[";
    char buffer[32];
    for (long i = 0; i < n; ++i) {
      std::snprintf(buffer, sizeof buffer, i ? " %.8g" : "%.8g", x[i]);
      state += buffer;
    }
    char head[64];
    std::snprintf(head, sizeof head, "%.6g", duration);
    return std::string("integration failed over an interval of ") + head + " s from x=" +
           state + "]: the dynamics diverge or are singular on this arc";
  }
};

/// The wall-time budget of a call ran out before the integration ended.
class OutOfTime : public std::runtime_error {
 public:
  explicit OutOfTime(double max_time)
      : std::runtime_error(describe(max_time)), max_time_(max_time) {}

  /// The budget [s] the call was given.
  double max_time() const { return max_time_; }

 private:
  static std::string describe(double max_time) {
    char text[160];
    std::snprintf(text, sizeof text,
                  "a simulation ran past its wall-time budget (%.3g s left when it "
                  "started); raise max_time",
                  max_time);
    return text;
  }

  double max_time_;
};

/// A point on the steady clock `max_time` [s] after construction (none when max_time is
/// infinite, or so long that the clock's time_point would overflow); check() throws OutOfTime once it has passed. A check costs one clock reading
/// (tens of ns), against microseconds for a right-hand side.
class Deadline {
 public:
  explicit Deadline(double max_time) : max_time_(max_time), bounded_(max_time < kUnbounded) {
    if (std::isnan(max_time) || max_time < 0.0)
      throw std::invalid_argument("max_time must be a duration >= 0 s or inf");
    if (bounded_)
      end_ = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                std::chrono::duration<double>(max_time));
  }

  void check() const {
    if (bounded_ && Clock::now() > end_) throw OutOfTime(max_time_);
  }

 private:
  using Clock = std::chrono::steady_clock;
  static constexpr double kUnbounded = 1e9;  // [s], 30 years: no deadline
  double max_time_;
  bool bounded_;
  Clock::time_point end_{};
};

}  // namespace lagbang
