// Compiled constant-torque arcs of a fixed-base robot: lagbang._flow.
//
// One call integrates a whole arc  x' = [v; aba(q, v, tau)]  and, on request,
// its variational equation  Phi' = J Phi, Phi(0) = I, with
// J = [[0, I], [d qdd/dq, d qdd/dv]] from Pinocchio's analytic ABA derivatives
// (the integrator is src/arc_integrator.hpp's).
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
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/LU>

#include "pinocchio/algorithm/aba-derivatives.hpp"
#include "pinocchio/algorithm/aba.hpp"
#include "pinocchio/algorithm/joint-configuration.hpp"
#include "pinocchio/multibody.hpp"

#include <pybind11/stl.h>

#include "arc_integrator.hpp"
#include "bindings.hpp"

namespace lagbang {

/// Pinocchio joint collection of the revolute, prismatic and continuous joints of
/// kJointKinds below; same shape as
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

namespace {

using lagbang::RowMatrix;
using lagbang::State;
using lagbang::Vector;
using Model =
    pinocchio::ModelTpl<double, pinocchio::context::Options, lagbang::JointCollectionLagbangTpl>;
using Data =
    pinocchio::DataTpl<double, pinocchio::context::Options, lagbang::JointCollectionLagbangTpl>;
using JointModel = Model::JointModel;
using Vector3 = Eigen::Vector3d;
using Matrix3 = Eigen::Matrix3d;

/// A joint kind lagbang.Robot accepts: Pinocchio's shortname(), its family ("revolute",
/// "prismatic" or "continuous") and how to make it (`axis` is used by the unaligned kinds).
/// Exported as _flow.JOINT_KINDS, from which lagbang/robot.py and _arc_flow.py take theirs.
struct JointKind {
  const char *name;
  const char *family;
  bool needs_axis;
  JointModel (*make)(const Vector3 &axis);
};

template <class Joint>
JointModel aligned(const Vector3 &) {
  return Joint();
}

template <class Joint>
JointModel unaligned(const Vector3 &axis) {
  return Joint(axis);
}

const JointKind kJointKinds[] = {
    {"JointModelRX", "revolute", false, aligned<pinocchio::JointModelRX>},
    {"JointModelRY", "revolute", false, aligned<pinocchio::JointModelRY>},
    {"JointModelRZ", "revolute", false, aligned<pinocchio::JointModelRZ>},
    {"JointModelRevoluteUnaligned", "revolute", true,
     unaligned<pinocchio::JointModelRevoluteUnaligned>},
    {"JointModelPX", "prismatic", false, aligned<pinocchio::JointModelPX>},
    {"JointModelPY", "prismatic", false, aligned<pinocchio::JointModelPY>},
    {"JointModelPZ", "prismatic", false, aligned<pinocchio::JointModelPZ>},
    {"JointModelPrismaticUnaligned", "prismatic", true,
     unaligned<pinocchio::JointModelPrismaticUnaligned>},
    {"JointModelRUBX", "continuous", false, aligned<pinocchio::JointModelRUBX>},
    {"JointModelRUBY", "continuous", false, aligned<pinocchio::JointModelRUBY>},
    {"JointModelRUBZ", "continuous", false, aligned<pinocchio::JointModelRUBZ>},
    {"JointModelRevoluteUnboundedUnaligned", "continuous", true,
     unaligned<pinocchio::JointModelRevoluteUnboundedUnaligned>},
};

/// The joint model named by Pinocchio's shortname().
JointModel joint_model(const std::string &kind, const Vector3 &axis) {
  for (const JointKind &known : kJointKinds)
    if (kind == known.name) return known.make(axis);
  throw std::invalid_argument("unsupported joint kind " + kind +
                              "; expected a revolute, prismatic or continuous joint model");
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

class ArcFlow : public lagbang::ArcIntegrator<ArcFlow> {
 public:
  explicit ArcFlow(Model model)
      : model_(std::move(model)),
        data_(model_),
        nv_(model_.nv),
        continuous_(model_.nq != model_.nv),
        neutral_(pinocchio::neutral(model_)),
        configuration_(neutral_),
        minv_at_(Vector::Zero(model_.nv)) {}

  long nq() const { return model_.nq; }
  long nv() const { return nv_; }

  /// Joint accelerations qdd = aba(q, v, tau), shape (nv,).
  Vector acceleration(const Vector &q, const Vector &v, const Vector &tau) {
    check_sizes(q, v, tau);
    minv_valid_ = false;
    return pinocchio::aba(model_, data_, configure(q.data()), v, tau);
  }

  /// (d qdd/dq, d qdd/dv), each (nv, nv), in state (tangent) coordinates.
  std::pair<RowMatrix, RowMatrix> acceleration_derivatives(const Vector &q, const Vector &v,
                                                           const Vector &tau) {
    check_sizes(q, v, tau);
    minv_valid_ = false;
    pinocchio::computeABADerivatives(model_, data_, configure(q.data()), v, tau);
    return {data_.ddq_dq, data_.ddq_dv};
  }

  long states() const { return 2 * nv_; }
  long inputs() const { return nv_; }

  /// F = [0; M^-1] for joint torques, into the zeroed row-major F (2 nv, nv).
  ///
  /// The ABA derivatives of the last rhs already hold M^-1 (bit for bit what
  /// computeMinverse gives: tests/test_flow.py); at the same q it is reused.
  void fill_input_matrix(const double *x, double *F) {
    if (!minv_current(x)) {
      pinocchio::computeMinverse(model_, data_, configure(x));
      mark_minv(x);
    }
    // Pinocchio fills only the upper triangle of Minv.
    Eigen::Map<RowMatrix> minv(F + nv_ * nv_, nv_, nv_);
    minv = data_.Minv.triangularView<Eigen::Upper>();
    minv.triangularView<Eigen::StrictlyLower>() = data_.Minv.transpose();
  }

  void check_arc(const Vector &x, const Vector &tau) const {
    if (x.size() != 2 * nv_ || tau.size() != nv_)
      throw std::invalid_argument("x needs 2 nv = " + std::to_string(2 * nv_) +
                                  " entries and tau nv = " + std::to_string(nv_));
  }

  /// y' for the stacked state [x; Phi] (or x alone) at constant torque tau.
  ///
  /// A NaN entry of tau holds that joint's velocity: its torque is whatever makes
  /// qdd_j = 0 (see held_rhs).
  void rhs(const State &y, State &dy, const Vector &tau) {
    if (tau.hasNaN()) {
      held_rhs(y, dy, tau);
      return;
    }
    const long nv = nv_, n = 2 * nv;
    const Eigen::Map<const Vector> v(y.data() + nv, nv);
    std::copy(y.data() + nv, y.data() + n, dy.data());
    Eigen::Map<Vector> ddq(dy.data() + nv, nv);
    minv_valid_ = false;
    if (y.size() == static_cast<std::size_t>(n)) {
      ddq = pinocchio::aba(model_, data_, configure(y.data()), v, tau);
      return;
    }
    pinocchio::computeABADerivatives(model_, data_, configure(y.data()), v, tau);
    mark_minv(y.data());
    ddq = data_.ddq;
    // Phi' = [[0, I], [A, B]] Phi: the top rows are Phi's bottom rows.
    const Eigen::Map<const RowMatrix> phi(y.data() + n, n, n);
    Eigen::Map<RowMatrix> dphi(dy.data() + n, n, n);
    dphi.topRows(nv) = phi.bottomRows(nv);
    // Coefficient-based products: Eigen's blocked GEMM costs more at these small sizes.
    dphi.bottomRows(nv).noalias() = data_.ddq_dq.lazyProduct(phi.topRows(nv));
    dphi.bottomRows(nv).noalias() += data_.ddq_dv.lazyProduct(phi.bottomRows(nv));
  }

  /// rhs on an arc where the joints B (NaN torques) hold their velocity.
  ///
  /// The partitioned M qdd + h = tau with qdd_B = 0: with a0 = aba(q, v, tau_A, 0),
  /// tau_B = -(Minv_BB)^-1 a0_B. The closed-loop Jacobian of qdd is
  /// D - Minv_:B (Minv_BB)^-1 D_B: with D = [d qdd/dq, d qdd/dv] at the full torque
  /// (ABA derivatives), the rows B of the corrected D vanish, as qdd_B does.
  void held_rhs(const State &y, State &dy, const Vector &tau) {
    const long nv = nv_, n = 2 * nv;
    const Eigen::Map<const Vector> v(y.data() + nv, nv);
    std::copy(y.data() + nv, y.data() + n, dy.data());
    Eigen::Map<Vector> ddq(dy.data() + nv, nv);
    const Vector &q = configure(y.data());
    minv_valid_ = false;
    held_.clear();
    for (long j = 0; j < nv; ++j)
      if (std::isnan(tau[j])) held_.push_back(j);
    const long b = static_cast<long>(held_.size());
    torque_ = tau;
    for (long j : held_) torque_[j] = 0.0;
    pinocchio::computeMinverse(model_, data_, q);
    minv_ = data_.Minv.triangularView<Eigen::Upper>();
    minv_.triangularView<Eigen::StrictlyLower>() = data_.Minv.transpose();
    const Vector a0 = pinocchio::aba(model_, data_, q, v, torque_);
    block_.resize(b, b);
    columns_.resize(nv, b);
    Vector a0_held(b);
    for (long r = 0; r < b; ++r) {
      a0_held[r] = a0[held_[r]];
      columns_.col(r) = minv_.col(held_[r]);
      for (long c = 0; c < b; ++c) block_(r, c) = minv_(held_[r], held_[c]);
    }
    const Eigen::PartialPivLU<Eigen::MatrixXd> lu(block_);
    const Vector held_torque = -lu.solve(a0_held);
    for (long r = 0; r < b; ++r) torque_[held_[r]] = held_torque[r];
    if (y.size() == static_cast<std::size_t>(n)) {
      ddq = a0 + columns_ * held_torque;
      for (long j : held_) ddq[j] = 0.0;
      return;
    }
    pinocchio::computeABADerivatives(model_, data_, q, v, torque_);
    ddq = data_.ddq;
    for (long j : held_) ddq[j] = 0.0;
    derivatives_.resize(nv, n);
    derivatives_.leftCols(nv) = data_.ddq_dq;
    derivatives_.rightCols(nv) = data_.ddq_dv;
    Eigen::MatrixXd held_rows(b, n);
    for (long r = 0; r < b; ++r) held_rows.row(r) = derivatives_.row(held_[r]);
    derivatives_.noalias() -= columns_ * lu.solve(held_rows);
    for (long j : held_) derivatives_.row(j).setZero();
    const Eigen::Map<const RowMatrix> phi(y.data() + n, n, n);
    Eigen::Map<RowMatrix> dphi(dy.data() + n, n, n);
    dphi.topRows(nv) = phi.bottomRows(nv);
    dphi.bottomRows(nv).noalias() = derivatives_ * phi;
  }

 private:
  void check_sizes(const Vector &q, const Vector &v, const Vector &tau) const {
    if (q.size() != nv_ || v.size() != nv_ || tau.size() != nv_)
      throw std::invalid_argument("q, v and tau need nv = " + std::to_string(nv_) +
                                  " entries each");
  }

  /// Whether data_.Minv is M^-1 at state coordinates q.
  bool minv_current(const double *q) const {
    return minv_valid_ && std::equal(q, q + nv_, minv_at_.data());
  }

  void mark_minv(const double *q) {
    std::copy(q, q + nv_, minv_at_.data());
    minv_valid_ = true;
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

  Model model_;
  Data data_;
  long nv_ = 0;
  bool continuous_ = false;
  Vector neutral_;
  Vector configuration_;
  // where data_.Minv holds M^-1 (see fill_input_matrix)
  bool minv_valid_ = false;
  Vector minv_at_;
  // workspace of held_rhs
  std::vector<long> held_;
  Vector torque_;
  RowMatrix minv_;
  Eigen::MatrixXd block_, columns_, derivatives_;
};

}  // namespace

PYBIND11_MODULE(_flow, m) {
  m.doc() = "Compiled constant-torque arcs of a fixed-base robot (Pinocchio ABA + DOP853)";
  lagbang::register_integration_errors();
  py::dict kinds;
  for (const JointKind &known : kJointKinds)
    kinds[known.name] = py::make_tuple(known.family, known.needs_axis);
  m.attr("JOINT_KINDS") = kinds;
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
      .def("propagate", &lagbang::propagate<ArcFlow>, py::arg("x"), py::arg("tau"),
           py::arg("duration"), py::arg("transition"), py::arg("rtol"), py::arg("atol"),
           py::arg("max_time") = lagbang::kNoBudget, R"doc(
State after `duration` [s] at constant joint torques `tau` (nv,), and the transition
matrix Phi (2 nv, 2 nv) when `transition` (else None). A duration <= 0 returns (x, I).
Raises FloatingPointError when the solution stops being finite, lagbang.exceptions.OutOfTime
when `max_time` [s] of wall time pass first (checked before every step).
)doc")
      .def("propagate_arcs", &lagbang::propagate_arcs<ArcFlow>, py::arg("x"), py::arg("torques"),
           py::arg("durations"), py::arg("transition"), py::arg("rtol"), py::arg("atol"),
           py::arg("max_time") = lagbang::kNoBudget, R"doc(
(node states (K + 1, 2 nv), transitions (K, 2 nv, 2 nv) or None) of consecutive arcs: the
joint torques of row k of `torques` (K, nv) held for durations[k] [s]; each arc starts with
the step the previous one would have taken next.
)doc")
      .def("input_matrices", &lagbang::input_matrices<ArcFlow>, py::arg("states"),
           "F = [0; M^-1] (K, 2 nv, nv) for joint torques at the rows of `states` (K, 2 nv).")
      .def("velocities", &ArcFlow::velocities, py::arg("states"), py::arg("torques"),
           "x' = [v; aba(q, v, tau)] (K, 2 nv) at the rows of `states` (K, 2 nv) and "
           "`torques` (K, nv).")
      .def("rk4_shooting", &lagbang::shoot<ArcFlow>, py::arg("x0"), py::arg("torques"),
           py::arg("h"),
           "(x_N (2 nv,), dx_N/dtau_k (N, 2 nv, nv), dx_N/dh (2 nv,)): row k of `torques` "
           "(N, nv) held for one RK4 step of h [s] (src/coarse_transcription.hpp).")
      .def("terminal_jacobian", &lagbang::terminal_jacobian<ArcFlow>, py::arg("nodes"),
           py::arg("transitions"), py::arg("torques"), py::arg("switch_node"), R"doc(
dX(t_f)/dT (2 nv, S + 1) of arcs from propagate_arcs: column i is
Phi(t_f, t_k) [0; M^-1(q_k)] (tau_{k-1} - tau_k) at node k = switch_node[i], the last x'(t_f).
)doc")
      .def("sample_arc", &lagbang::sample_arc<ArcFlow>, py::arg("x"), py::arg("tau"),
           py::arg("duration"), py::arg("samples"), py::arg("rtol"), py::arg("atol"),
           py::arg("max_time") = lagbang::kNoBudget, R"doc(
(times (samples + 1,), states (samples + 1, 2 nv), transitions (samples + 1, 2 nv, 2 nv)) at
numpy.linspace(0, duration, samples + 1): the arc's ends from the steps, the others from
DOP853's dense output.
)doc");
}
