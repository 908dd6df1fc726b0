// adcc Pinocchio shim: a tiny plain-C API over Pinocchio's C++ for numba-compiled code.
//
// numba declares these functions as ExternalFunction symbols (adcc/dynamics.py), so
// the numba functions that call them are cached on disk. When this shim is not built, the same
// symbols are provided by ctypes callbacks written with Pinocchio's Python bindings.
//
// Conventions:
//   * a handle is a `long long` holding a pointer to a Shim (model, data, tool frame, buffers);
//   * all arrays are float64, matrices ROW-MAJOR, vectors of length n = model.nv (= model.nq);
//   * functions return 0 on success, nonzero on failure, with the message available from
//     adcc_pin_last_error() (thread-local);
//   * no heap allocation per call: inputs are mapped (Eigen::Map), outputs are copied from
//     buffers owned by the handle;
//   * adcc_pin_aba_first_pass leaves ABA's first pass in the handle's data; the next
//     adcc_pin_aba_tool_force at the same (q, q̇) (equal entries) reuses it. Every other call on
//     the handle forgets it (they overwrite the data).
#include <pinocchio/config.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/spatial.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/serialization.hpp>

#include <boost/archive/binary_iarchive.hpp>
#include <boost/iostreams/device/array.hpp>
#include <boost/iostreams/stream_buffer.hpp>

#include <exception>
#include <string>

// ABA in its three passes (Pinocchio's own visitors of aba.hxx, namespace impl), so that the
// tool pose of the first pass gives the contact force before the backward pass needs it.
// Tested with Pinocchio 4; older versions compose forward kinematics and aba(fext) instead
// (also built with -DADCC_SPLIT_ABA=0).
#ifndef ADCC_SPLIT_ABA
#if PINOCCHIO_VERSION_AT_LEAST(4, 0, 0)
#define ADCC_SPLIT_ABA 1
#else
#define ADCC_SPLIT_ABA 0
#endif
#endif

namespace pin = pinocchio;
using Eigen::Index;
using Eigen::VectorXd;
typedef Eigen::Ref<const VectorXd> CRef;
typedef Eigen::Map<const VectorXd> CVec;
typedef Eigen::Map<VectorXd> Vec;
typedef Eigen::Matrix<double, 3, 3, Eigen::RowMajor> Mat3R;
typedef Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::RowMajor> Mat6xR;
typedef Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> MatXR;

static thread_local std::string g_err;

namespace {

struct Shim {
  pin::Model model;
  pin::Data data;
  pin::FrameIndex fid;
  pin::Data::Matrix6x J;  // column-major work buffer of computeFrameJacobian
  Index n;
  // external forces of aba_tool_force without ADCC_SPLIT_ABA: zero except on the tool
  // frame's parent joint
  PINOCCHIO_ALIGNED_STD_VECTOR(pin::Force) fext;
  // (q, q̇) of the ABA first pass that data holds, and the tool placement there; valid while
  // first_pass is true
  VectorXd q1, v1;
  pin::SE3 tool;
  bool first_pass;
  Shim(const pin::Model & m, pin::FrameIndex f)
      : model(m), data(m), fid(f), J(6, m.nv), n(m.nv), fext(m.njoints, pin::Force::Zero()),
        q1(VectorXd::Zero(m.nv)), v1(VectorXd::Zero(m.nv)), tool(pin::SE3::Identity()),
        first_pass(false) {
    J.setZero();  // columns outside the tool's support are never written
  }
};

// The handle's Shim, or 0; the call about to run overwrites the data, so the first pass it
// holds is forgotten.
inline Shim * get(long long h) {
  if (h == 0) {
    g_err = "null Pinocchio shim handle";
    return 0;
  }
  Shim * S = reinterpret_cast<Shim *>(h);
  S->first_pass = false;
  return S;
}

// The tool frame's placement from the joint placements in data.oMi (= updateFramePlacement).
inline pin::SE3 tool_placement(const Shim * S) {
  const pin::Frame & frame = S->model.frames[S->fid];
  return S->data.oMi[frame.parentJoint] * frame.placement;
}

// ABA's first pass at (q, q̇) (forward kinematics, velocities, bias accelerations and forces,
// composite inertias; world convention), kept in S->data for run_aba.
void run_first_pass(Shim * S, const double * q, const double * v) {
  S->first_pass = false;  // until the pass is complete (a throw leaves nothing to reuse)
  S->q1 = CVec(q, S->n);
  S->v1 = CVec(v, S->n);
#if ADCC_SPLIT_ABA
  typedef pin::impl::AbaWorldConventionForwardStep1<double, 0, pin::JointCollectionDefaultTpl,
                                                    VectorXd, VectorXd>
      Pass1;
  S->data.oa_gf[0] = -S->model.gravity;
  S->data.of[0].setZero();
  for (pin::JointIndex i = 1; i < (pin::JointIndex)S->model.njoints; ++i)
    Pass1::run(S->model.joints[i], S->data.joints[i],
               Pass1::ArgsType(S->model, S->data, S->q1, S->v1));
#else
  pin::forwardKinematics(S->model, S->data, S->q1);
#endif
  S->tool = tool_placement(S);  // once per pass: the contact force's pose and its moment arm
  S->first_pass = true;
}

// q̈ under τ and the force f (world axes) [N] at the tool frame's origin, from the first pass
// in S->data (run_first_pass at the same q, q̇): the external spatial force at the world
// origin, (f, p × f), is taken off the parent joint's bias force, then ABA's backward pass and
// second forward pass (abaWorldConvention with fext, whose output this is to round-off).
void run_aba(Shim * S, const double * tau, const double * f, double * qdd) {
  S->first_pass = false;  // the backward pass uses up the bias forces
  const Eigen::Map<const Eigen::Vector3d> fm(f);
  const bool loaded = f[0] != 0.0 || f[1] != 0.0 || f[2] != 0.0;
  const pin::Frame & frame = S->model.frames[S->fid];
#if ADCC_SPLIT_ABA
  typedef pin::impl::AbaWorldConventionBackwardStep<double, 0, pin::JointCollectionDefaultTpl>
      Pass2;
  typedef pin::impl::AbaWorldConventionForwardStep2<double, 0, pin::JointCollectionDefaultTpl>
      Pass3;
  pin::Data & d = S->data;
  d.u = CVec(tau, S->n);
  if (loaded) {
    const Eigen::Vector3d p = S->tool.translation();
    d.of[frame.parentJoint] -= pin::Force(fm, p.cross(fm));
  }
  for (pin::JointIndex i = (pin::JointIndex)S->model.njoints - 1; i > 0; --i)
    Pass2::run(S->model.joints[i], d.joints[i], Pass2::ArgsType(S->model, d));
  for (pin::JointIndex i = 1; i < (pin::JointIndex)S->model.njoints; ++i)
    Pass3::run(S->model.joints[i], d.joints[i], Pass3::ArgsType(S->model, d));
  Vec(qdd, S->n) = d.ddq;
#else
  const Eigen::Vector3d f_local = S->tool.rotation().transpose() * fm;
  pin::Force & fj = S->fext[frame.parentJoint];
  fj = loaded ? frame.placement.act(pin::Force(f_local, Eigen::Vector3d::Zero()))
              : pin::Force::Zero();
  Vec(qdd, S->n) = pin::aba(S->model, S->data, S->q1, S->v1, CRef(CVec(tau, S->n)), S->fext,
                            pin::Convention::WORLD);
#endif
}

inline void write_placement(const pin::SE3 & M, double * p, double * R) {
  Eigen::Map<Eigen::Vector3d> pm(p);
  Eigen::Map<Mat3R> Rm(R);
  pm = M.translation();
  Rm = M.rotation();
}

}  // namespace

// Runs the statement block given as argument, converting exceptions into a nonzero return.
#define ADCC_GUARD(...)                   \
  try {                                   \
    __VA_ARGS__                           \
    return 0;                             \
  } catch (const std::exception & e) {    \
    g_err = e.what();                     \
    return 2;                             \
  } catch (...) {                         \
    g_err = "unknown C++ exception";      \
    return 2;                             \
  }

namespace {

// A Shim of the model that load(m) reads, or 0 (message in g_err) where it cannot be read
// or does not fit.
template <typename Load>
long long make_shim(Load load, long long tool_frame) {
  try {
    pin::Model m;
    load(m);
    if (m.nq != m.nv) {
      g_err = "nq != nv: only models whose configuration is their velocity are supported";
      return 0;
    }
    if (tool_frame < 0 || (size_t)tool_frame >= m.frames.size()) {
      g_err = "tool frame id " + std::to_string(tool_frame) + " out of range [0, " +
              std::to_string(m.frames.size()) + ")";
      return 0;
    }
    return reinterpret_cast<long long>(new Shim(m, (pin::FrameIndex)tool_frame));
  } catch (const std::exception & e) {
    g_err = e.what();
    return 0;
  } catch (...) {
    g_err = "unknown C++ exception";
    return 0;
  }
}

}  // namespace

extern "C" {

const char * adcc_pin_version(void) { return PINOCCHIO_VERSION; }

const char * adcc_pin_last_error(void) { return g_err.c_str(); }

// From Pinocchio's text serialization of the model (Model::saveToString).
long long adcc_pin_create(const char * buf, long long len, long long tool_frame) {
  return make_shim([&](pin::Model & m) { m.loadFromString(std::string(buf, (size_t)len)); },
                   tool_frame);
}

// From Pinocchio's binary serialization (Model::saveToBinary into a StreamBuffer, by the same
// Pinocchio and Boost): about ten times faster to read than the text.
long long adcc_pin_create_binary(const char * buf, long long len, long long tool_frame) {
  return make_shim(
      [&](pin::Model & m) {
        boost::iostreams::stream_buffer<boost::iostreams::basic_array_source<char>> stream(
            buf, (size_t)len);
        boost::archive::binary_iarchive archive(stream);
        archive >> m;
      },
      tool_frame);
}

void adcc_pin_destroy(long long h) { delete reinterpret_cast<Shim *>(h); }

long long adcc_pin_nv(long long h) {
  if (h == 0) {
    g_err = "null Pinocchio shim handle";
    return -1;
  }
  return (long long)reinterpret_cast<Shim *>(h)->n;
}

long long adcc_pin_tool_kinematics(long long h, const double * q, double * p, double * R,
                                   double * J) {
  Shim * S = get(h);
  if (!S) return 1;
  ADCC_GUARD({
    // also updates data.oMf[fid] (the frame placement the Jacobian is aligned with)
    pin::computeFrameJacobian(S->model, S->data, CVec(q, S->n), S->fid, pin::LOCAL_WORLD_ALIGNED,
                              S->J);
    write_placement(S->data.oMf[S->fid], p, R);
    Eigen::Map<Mat6xR> Jm(J, 6, S->n);
    Jm = S->J;
  })
}

long long adcc_pin_tool_pose(long long h, const double * q, double * p, double * R) {
  Shim * S = get(h);
  if (!S) return 1;
  ADCC_GUARD({
    pin::forwardKinematics(S->model, S->data, CRef(CVec(q, S->n)));
    write_placement(pin::updateFramePlacement(S->model, S->data, S->fid), p, R);
  })
}

long long adcc_pin_aba(long long h, const double * q, const double * v, const double * tau,
                       double * qdd) {
  Shim * S = get(h);
  if (!S) return 1;
  ADCC_GUARD({
    const Index n = S->n;
    Vec out(qdd, n);
    // WORLD: ~10% faster than the default LOCAL, same result to round-off; the Python
    // fallback uses the same convention (_ABA_CONVENTION in adcc/dynamics.py)
    out = pin::aba(S->model, S->data, CRef(CVec(q, n)), CRef(CVec(v, n)), CRef(CVec(tau, n)),
                   pin::Convention::WORLD);
  })
}

// ABA's first pass at (q, q̇), which is the forward kinematics; the tool placement p (3) [m],
// R (row-major). Kept in the handle for the next adcc_pin_aba_tool_force at the same (q, q̇).
long long adcc_pin_aba_first_pass(long long h, const double * q, const double * v, double * p,
                                  double * R) {
  Shim * S = get(h);
  if (!S) return 1;
  ADCC_GUARD({
    run_first_pass(S, q, v);
    write_placement(S->tool, p, R);
  })
}

// q̈ of M q̈ + C q̇ + g = τ + J_pᵀ f: ABA with the force f (world axes) [N] applied at the
// tool frame's origin, as an external spatial force: no Jacobian is computed. Reuses the
// first pass of adcc_pin_aba_first_pass when it was run at exactly this (q, q̇).
long long adcc_pin_aba_tool_force(long long h, const double * q, const double * v,
                                  const double * tau, const double * f, double * qdd) {
  if (h == 0) {
    g_err = "null Pinocchio shim handle";
    return 1;
  }
  Shim * S = reinterpret_cast<Shim *>(h);
  ADCC_GUARD({
    if (!(S->first_pass && S->q1 == CVec(q, S->n) && S->v1 == CVec(v, S->n)))
      run_first_pass(S, q, v);
    run_aba(S, tau, f, qdd);
  })
}

long long adcc_pin_rnea(long long h, const double * q, const double * v, const double * a,
                        double * tau) {
  Shim * S = get(h);
  if (!S) return 1;
  ADCC_GUARD({
    const Index n = S->n;
    Vec out(tau, n);
    out = pin::rnea(S->model, S->data, CRef(CVec(q, n)), CRef(CVec(v, n)), CRef(CVec(a, n)));
  })
}

long long adcc_pin_gravity(long long h, const double * q, double * g) {
  Shim * S = get(h);
  if (!S) return 1;
  ADCC_GUARD({
    Vec out(g, S->n);
    out = pin::computeGeneralizedGravity(S->model, S->data, CRef(CVec(q, S->n)));
  })
}

long long adcc_pin_crba(long long h, const double * q, double * M) {
  Shim * S = get(h);
  if (!S) return 1;
  ADCC_GUARD({
    const Index n = S->n;
    pin::crba(S->model, S->data, CRef(CVec(q, n)));  // fills the upper triangle of data.M
    Eigen::Map<MatXR> out(M, n, n);
    out.triangularView<Eigen::Upper>() = S->data.M.triangularView<Eigen::Upper>();
    out.triangularView<Eigen::StrictlyLower>() = S->data.M.transpose();
  })
}

long long adcc_pin_log3(const double * R, double * w) {
  ADCC_GUARD({
    // pinocchio::log3 of a row-major map would build a row-major 3-vector: copy (on the stack)
    const Eigen::Matrix3d Rc = Eigen::Map<const Mat3R>(R);
    Eigen::Map<Eigen::Vector3d> wm(w);
    wm = pin::log3(Rc);
  })
}

}  // extern "C"
