// Compiled constant-torque arcs of a fixed-base robot: lagbang._flow.
//
// One call integrates a whole arc  x' = [v; aba(q, v, tau)]  and, on request,
// its variational equation  Phi' = J Phi, Phi(0) = I, with
// J = [[0, I], [d qdd/dq, d qdd/dv]] from Pinocchio's analytic ABA derivatives.
// The integrator is Boost.Odeint's Runge-Kutta-Fehlberg 7(8) under a step
// controller with the tolerances of SciPy's DOP853 (atol + rtol |y| on every
// component, state and Phi alike), started with DOP853's initial-step guess.
//
// The Pinocchio model is rebuilt here from plain arrays (see
// lagbang/_arc_flow.py), so this module shares no C++ object with the `pin`
// Python wheel: Pinocchio, Eigen and Boost are used header-only. The model is built on
// JointCollectionLagbangTpl, the one-DoF joints lagbang.Robot accepts, instead of Pinocchio's
// default collection: every joint visitor is instantiated for 12 joint types, not 25
// (free-flyer, spherical, planar, composite, mimic, ...), which cuts compile time and memory.

// Pinocchio names JointModelMimicTpl in boost::get on the joint variant (ModelTpl::addJoint,
// DataTpl); Boost's default strict get rejects a type the variant cannot hold, the relaxed one
// returns nullptr, which is the truth here. Must precede every Boost include.
#define BOOST_VARIANT_USE_RELAXED_GET_BY_DEFAULT

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <boost/numeric/odeint/stepper/controlled_runge_kutta.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta_fehlberg78.hpp>

#include "pinocchio/algorithm/aba-derivatives.hpp"
#include "pinocchio/algorithm/aba.hpp"
#include "pinocchio/algorithm/joint-configuration.hpp"
#include "pinocchio/multibody.hpp"

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

namespace lagbang {

/// Pinocchio joint collection of the revolute, prismatic and continuous joints of
/// lagbang/robot.py (_REVOLUTE, _PRISMATIC, _CONTINUOUS); same shape as
/// pinocchio::JointCollectionDefaultTpl (pinocchio/src/multibody/joint/joint-collection.hxx).
template <typename _Scalar, int _Options>
struct JointCollectionLagbangTpl {
  typedef _Scalar Scalar;
  static constexpr int Options = _Options;

  typedef pinocchio::JointModelRevoluteTpl<Scalar, Options, 0> JointModelRX;
  typedef pinocchio::JointModelRevoluteTpl<Scalar, Options, 1> JointModelRY;
  typedef pinocchio::JointModelRevoluteTpl<Scalar, Options, 2> JointModelRZ;
  typedef pinocchio::JointModelRevoluteUnalignedTpl<Scalar, Options> JointModelRevoluteUnaligned;
  typedef pinocchio::JointModelPrismaticTpl<Scalar, Options, 0> JointModelPX;
  typedef pinocchio::JointModelPrismaticTpl<Scalar, Options, 1> JointModelPY;
  typedef pinocchio::JointModelPrismaticTpl<Scalar, Options, 2> JointModelPZ;
  typedef pinocchio::JointModelPrismaticUnalignedTpl<Scalar, Options> JointModelPrismaticUnaligned;
  typedef pinocchio::JointModelRevoluteUnboundedTpl<Scalar, Options, 0> JointModelRUBX;
  typedef pinocchio::JointModelRevoluteUnboundedTpl<Scalar, Options, 1> JointModelRUBY;
  typedef pinocchio::JointModelRevoluteUnboundedTpl<Scalar, Options, 2> JointModelRUBZ;
  typedef pinocchio::JointModelRevoluteUnboundedUnalignedTpl<Scalar, Options>
      JointModelRevoluteUnboundedUnaligned;

  typedef boost::variant<JointModelRX, JointModelRY, JointModelRZ, JointModelRevoluteUnaligned,
                         JointModelPX, JointModelPY, JointModelPZ, JointModelPrismaticUnaligned,
                         JointModelRUBX, JointModelRUBY, JointModelRUBZ,
                         JointModelRevoluteUnboundedUnaligned>
      JointModelVariant;

  typedef pinocchio::JointDataRevoluteTpl<Scalar, Options, 0> JointDataRX;
  typedef pinocchio::JointDataRevoluteTpl<Scalar, Options, 1> JointDataRY;
  typedef pinocchio::JointDataRevoluteTpl<Scalar, Options, 2> JointDataRZ;
  typedef pinocchio::JointDataRevoluteUnalignedTpl<Scalar, Options> JointDataRevoluteUnaligned;
  typedef pinocchio::JointDataPrismaticTpl<Scalar, Options, 0> JointDataPX;
  typedef pinocchio::JointDataPrismaticTpl<Scalar, Options, 1> JointDataPY;
  typedef pinocchio::JointDataPrismaticTpl<Scalar, Options, 2> JointDataPZ;
  typedef pinocchio::JointDataPrismaticUnalignedTpl<Scalar, Options> JointDataPrismaticUnaligned;
  typedef pinocchio::JointDataRevoluteUnboundedTpl<Scalar, Options, 0> JointDataRUBX;
  typedef pinocchio::JointDataRevoluteUnboundedTpl<Scalar, Options, 1> JointDataRUBY;
  typedef pinocchio::JointDataRevoluteUnboundedTpl<Scalar, Options, 2> JointDataRUBZ;
  typedef pinocchio::JointDataRevoluteUnboundedUnalignedTpl<Scalar, Options>
      JointDataRevoluteUnboundedUnaligned;

  typedef boost::variant<JointDataRX, JointDataRY, JointDataRZ, JointDataRevoluteUnaligned,
                         JointDataPX, JointDataPY, JointDataPZ, JointDataPrismaticUnaligned,
                         JointDataRUBX, JointDataRUBY, JointDataRUBZ,
                         JointDataRevoluteUnboundedUnaligned>
      JointDataVariant;
};

}  // namespace lagbang

namespace py = pybind11;
namespace odeint = boost::numeric::odeint;

namespace {

using Model =
    pinocchio::ModelTpl<double, pinocchio::context::Options, lagbang::JointCollectionLagbangTpl>;
using Data =
    pinocchio::DataTpl<double, pinocchio::context::Options, lagbang::JointCollectionLagbangTpl>;
using JointModel = Model::JointModel;
using Vector = Eigen::VectorXd;
using Vector3 = Eigen::Vector3d;
using Matrix3 = Eigen::Matrix3d;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using State = std::vector<double>;  // [x (n); Phi row-major (n*n)] or just x

using Stepper = odeint::runge_kutta_fehlberg78<State>;
using ErrorChecker =
    odeint::default_error_checker<double, odeint::range_algebra, odeint::default_operations>;
using StepAdjuster = odeint::default_step_adjuster<double, double>;
using Controlled = odeint::controlled_runge_kutta<Stepper, ErrorChecker, StepAdjuster>;

constexpr long kMaxAttempts = 1000000;  // SciPy's nsteps in ControlAffineSystem._integrate
constexpr int kOrder = 8;               // order used by the initial-step guess

/// The joint model named by Pinocchio's shortname(); `axis` is used by the unaligned kinds.
JointModel joint_model(const std::string &kind, const Vector3 &axis) {
  if (kind == "JointModelRX") return pinocchio::JointModelRX();
  if (kind == "JointModelRY") return pinocchio::JointModelRY();
  if (kind == "JointModelRZ") return pinocchio::JointModelRZ();
  if (kind == "JointModelRevoluteUnaligned") return pinocchio::JointModelRevoluteUnaligned(axis);
  if (kind == "JointModelPX") return pinocchio::JointModelPX();
  if (kind == "JointModelPY") return pinocchio::JointModelPY();
  if (kind == "JointModelPZ") return pinocchio::JointModelPZ();
  if (kind == "JointModelPrismaticUnaligned") return pinocchio::JointModelPrismaticUnaligned(axis);
  if (kind == "JointModelRUBX") return pinocchio::JointModelRUBX();
  if (kind == "JointModelRUBY") return pinocchio::JointModelRUBY();
  if (kind == "JointModelRUBZ") return pinocchio::JointModelRUBZ();
  if (kind == "JointModelRevoluteUnboundedUnaligned")
    return pinocchio::JointModelRevoluteUnboundedUnaligned(axis);
  throw std::invalid_argument("unsupported joint kind " + kind +
                              "; expected a revolute, prismatic or continuous joint model");
}

[[noreturn]] void integration_failed(double duration, const double *x, long n) {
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

bool all_finite(const State &y) {
  for (double value : y)
    if (!std::isfinite(value)) return false;
  return true;
}

/// A Pinocchio model of the given joints (see ArcFlow's docstring for the arguments).
Model build_model(const std::vector<std::string> &kinds, const std::vector<long> &parents,
                  const std::vector<Vector3> &axes, const std::vector<Matrix3> &rotations,
                  const std::vector<Vector3> &translations, const std::vector<double> &masses,
                  const std::vector<Vector3> &levers, const std::vector<Matrix3> &inertias,
                  const Vector &armature, const Vector3 &gravity) {
  const std::size_t joints = kinds.size();
  for (const std::size_t size : {parents.size(), axes.size(), rotations.size(),
                                 translations.size(), masses.size(), levers.size(),
                                 inertias.size()})
    if (size != joints)
      throw std::invalid_argument("every joint parameter needs one entry per joint");
  Model model;
  for (std::size_t i = 0; i < joints; ++i) {
    if (parents[i] < 0 || parents[i] > static_cast<long>(i))
      throw std::invalid_argument("joint parents must precede their children");
    const auto id = model.addJoint(static_cast<pinocchio::JointIndex>(parents[i]),
                                   joint_model(kinds[i], axes[i]),
                                   pinocchio::SE3(rotations[i], translations[i]),
                                   "joint" + std::to_string(i + 1));
    model.inertias[id] =
        pinocchio::Inertia(masses[i], levers[i], pinocchio::Symmetric3(inertias[i]));
  }
  if (armature.size() != model.nv)
    throw std::invalid_argument("armature needs one entry per degree of freedom");
  model.armature = armature;
  model.gravity.linear(gravity);
  return model;
}

class ArcFlow {
 public:
  explicit ArcFlow(Model model)
      : model_(std::move(model)),
        data_(model_),
        nv_(model_.nv),
        continuous_(model_.nq != model_.nv),
        neutral_(pinocchio::neutral(model_)),
        configuration_(neutral_) {}

  long nq() const { return model_.nq; }
  long nv() const { return nv_; }

  /// Joint accelerations qdd = aba(q, v, tau), shape (nv,).
  Vector acceleration(const Vector &q, const Vector &v, const Vector &tau) {
    check_sizes(q, v, tau);
    return pinocchio::aba(model_, data_, configure(q.data()), v, tau);
  }

  /// (d qdd/dq, d qdd/dv), each (nv, nv), in state (tangent) coordinates.
  std::pair<RowMatrix, RowMatrix> acceleration_derivatives(const Vector &q, const Vector &v,
                                                           const Vector &tau) {
    check_sizes(q, v, tau);
    pinocchio::computeABADerivatives(model_, data_, configure(q.data()), v, tau);
    return {data_.ddq_dq, data_.ddq_dv};
  }

  py::tuple propagate(const Vector &x, const Vector &tau, double duration, bool transition,
                      double rtol, double atol) {
    check_arc(x, tau);
    const long n = 2 * nv_;
    State y = initial(x, transition);
    if (duration > 0.0) integrate(y, tau, duration, duration, rtol, atol, nullptr);
    py::array_t<double> x_end(n, y.data());
    if (!transition) return py::make_tuple(x_end, py::none());
    return py::make_tuple(x_end, py::array_t<double>(std::vector<py::ssize_t>{n, n}, y.data() + n));
  }

  py::tuple sample_arc(const Vector &x, const Vector &tau, double duration, long samples,
                       double rtol, double atol) {
    check_arc(x, tau);
    if (!(duration > 0.0) || samples < 1)
      throw std::invalid_argument("sample_arc needs duration > 0 and samples >= 1");
    const long n = 2 * nv_;
    std::vector<double> times;
    std::vector<double> values;
    const auto record = [&](double t, const State &y) {
      times.push_back(t);
      values.insert(values.end(), y.begin(), y.end());
    };
    State y = initial(x, true);
    integrate(y, tau, duration, duration / static_cast<double>(samples), rtol, atol, record);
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
  void check_sizes(const Vector &q, const Vector &v, const Vector &tau) const {
    if (q.size() != nv_ || v.size() != nv_ || tau.size() != nv_)
      throw std::invalid_argument("q, v and tau need nv = " + std::to_string(nv_) +
                                  " entries each");
  }

  void check_arc(const Vector &x, const Vector &tau) const {
    if (x.size() != 2 * nv_ || tau.size() != nv_)
      throw std::invalid_argument("x needs 2 nv = " + std::to_string(2 * nv_) +
                                  " entries and tau nv = " + std::to_string(nv_));
  }

  State initial(const Vector &x, bool transition) const {
    const long n = 2 * nv_;
    State y(x.data(), x.data() + n);
    if (transition) {
      y.resize(static_cast<std::size_t>(n + n * n), 0.0);
      for (long i = 0; i < n; ++i) y[static_cast<std::size_t>(n + i * n + i)] = 1.0;
    }
    return y;
  }

  /// Pinocchio configuration of state coordinates q (tangent at neutral for continuous joints).
  const Vector &configure(const double *q) {
    const Eigen::Map<const Vector> tangent(q, nv_);
    if (continuous_)
      pinocchio::integrate(model_, neutral_, tangent, configuration_);
    else
      configuration_ = tangent;
    return configuration_;
  }

  /// y' for the stacked state [x; Phi] (or x alone) at constant torque tau.
  void rhs(const State &y, State &dy, const Vector &tau) {
    const long nv = nv_, n = 2 * nv;
    const Eigen::Map<const Vector> v(y.data() + nv, nv);
    std::copy(y.data() + nv, y.data() + n, dy.data());
    Eigen::Map<Vector> ddq(dy.data() + nv, nv);
    if (y.size() == static_cast<std::size_t>(n)) {
      ddq = pinocchio::aba(model_, data_, configure(y.data()), v, tau);
      return;
    }
    pinocchio::computeABADerivatives(model_, data_, configure(y.data()), v, tau);
    ddq = data_.ddq;
    // Phi' = [[0, I], [A, B]] Phi: the top rows are Phi's bottom rows.
    const Eigen::Map<const RowMatrix> phi(y.data() + n, n, n);
    Eigen::Map<RowMatrix> dphi(dy.data() + n, n, n);
    dphi.topRows(nv) = phi.bottomRows(nv);
    // Coefficient-based products: Eigen's blocked GEMM costs more at these small sizes.
    dphi.bottomRows(nv).noalias() = data_.ddq_dq.lazyProduct(phi.topRows(nv));
    dphi.bottomRows(nv).noalias() += data_.ddq_dv.lazyProduct(phi.bottomRows(nv));
  }

  /// DOP853's initial step (Hairer, Norsett & Wanner, Solving ODEs I, II.4), at most max_dt.
  double initial_step(const State &y, const State &f0, const Vector &tau, double max_dt,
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
    rhs(y1, f1, tau);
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
  /// t = 0 and every accepted step, the last one at t = duration exactly.
  template <class Record>
  void integrate(State &y, const Vector &tau, double duration, double max_dt, double rtol,
                 double atol, Record record) {
    const long n = 2 * nv_;
    const State start(y.begin(), y.begin() + n);
    const auto system = [this, &tau](const State &state, State &derivative, double) {
      rhs(state, derivative, tau);
    };
    Controlled stepper(ErrorChecker(atol, rtol, 1.0, 0.0), StepAdjuster(max_dt));
    State dydt(y.size());
    system(y, dydt, 0.0);
    double dt = initial_step(y, dydt, tau, max_dt, rtol, atol);
    double t = 0.0;
    if constexpr (!std::is_same_v<Record, std::nullptr_t>) record(t, y);
    for (long attempt = 0; t < duration; ++attempt) {
      const bool last = t + dt >= duration;
      if (last) dt = duration - t;
      if (attempt >= kMaxAttempts || !(dt > 16.0 * std::numeric_limits<double>::epsilon() * duration))
        integration_failed(duration, start.data(), n);
      if (stepper.try_step(system, y, dydt, t, dt) != odeint::success) continue;
      if (!all_finite(y)) integration_failed(duration, start.data(), n);
      // A step that ends within round-off of duration ends the arc: the remainder
      // (t is a sum of steps) would be too short to take.
      if (last || duration - t <= 16.0 * std::numeric_limits<double>::epsilon() * duration)
        t = duration;
      if constexpr (!std::is_same_v<Record, std::nullptr_t>) record(t, y);
      if (t < duration) system(y, dydt, t);
    }
  }

  Model model_;
  Data data_;
  long nv_ = 0;
  bool continuous_ = false;
  Vector neutral_;
  Vector configuration_;
};

}  // namespace

PYBIND11_MODULE(_flow, m) {
  m.doc() = "Compiled constant-torque arcs of a fixed-base robot (Pinocchio ABA + Odeint RKF78)";
  py::class_<ArcFlow>(m, "ArcFlow", R"doc(
Integrator of x' = [v; aba(q, v, tau)] and its transition matrix, on a rebuilt Pinocchio model.

Build it with lagbang._arc_flow.arc_flow(model); the constructor takes one entry per
joint (in Pinocchio's order): shortname, parent index (0 = universe), axis (3,), placement
in the parent (rotation (3, 3), translation (3,) [m]), body mass [kg], centre of mass (3,)
[m], rotational inertia at the centre of mass (3, 3) [kg m^2]; then armature (nv,) and
gravity (3,) [m/s^2].
)doc")
      .def(py::init([](const std::vector<std::string> &kinds, const std::vector<long> &parents,
                       const std::vector<Vector3> &axes, const std::vector<Matrix3> &rotations,
                       const std::vector<Vector3> &translations,
                       const std::vector<double> &masses, const std::vector<Vector3> &levers,
                       const std::vector<Matrix3> &inertias, const Vector &armature,
                       const Vector3 &gravity) {
             return ArcFlow(build_model(kinds, parents, axes, rotations, translations, masses,
                                        levers, inertias, armature, gravity));
           }),
           py::arg("kinds"), py::arg("parents"), py::arg("axes"), py::arg("rotations"),
           py::arg("translations"), py::arg("masses"), py::arg("levers"), py::arg("inertias"),
           py::arg("armature"), py::arg("gravity"))
      .def_property_readonly("nq", &ArcFlow::nq)
      .def_property_readonly("nv", &ArcFlow::nv)
      .def("acceleration", &ArcFlow::acceleration, py::arg("q"), py::arg("v"), py::arg("tau"),
           "Joint accelerations aba(q, v, tau), shape (nv,); q in state coordinates.")
      .def("acceleration_derivatives", &ArcFlow::acceleration_derivatives, py::arg("q"),
           py::arg("v"), py::arg("tau"),
           "(d qdd/dq, d qdd/dv), each of shape (nv, nv), from computeABADerivatives.")
      .def("propagate", &ArcFlow::propagate, py::arg("x"), py::arg("tau"), py::arg("duration"),
           py::arg("transition"), py::arg("rtol"), py::arg("atol"), R"doc(
State after `duration` [s] at constant joint torques `tau` (nv,), and the transition
matrix Phi (2 nv, 2 nv) when `transition` (else None). A duration <= 0 returns (x, I).
Raises FloatingPointError when the solution stops being finite.
)doc")
      .def("sample_arc", &ArcFlow::sample_arc, py::arg("x"), py::arg("tau"), py::arg("duration"),
           py::arg("samples"), py::arg("rtol"), py::arg("atol"), R"doc(
(times (N,), states (N, 2 nv), transitions (N, 2 nv, 2 nv)) at t = 0 and every accepted
step, the step capped at duration / samples; the last time is `duration`, N > samples.
)doc");
}
