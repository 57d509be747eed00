// Compiled inner loop of gait synthesis (synthesis → stepping_compiled.py → **stepping_compiled.cpp**),
// built by pip install as the extension gaitlab.synthesis._stepping_compiled, else at run time
// into the cache (gaitlab/compiled.py has the one recipe for both). Header-only on Pinocchio:
// nothing of its library is linked, so the build is tied to the loaded Pinocchio only by its
// version, which gaitlab_pinocchio_version() reports and stepping_compiled.py checks.
//
// One stance phase of classic RK4 under the PD-tracking torque law
//     tau = tau_ff[j] + Kp (q_ref[j] - q) + Kd (v_ref[j] - v),   qdd = ABA(q, v, tau),
// exactly as gaitlab.synthesis.stepping.integrate_phase does it in Python, in the model's own
// coordinate order, with Pinocchio's ABA (world convention).
//
// The model is rebuilt here joint by joint from the numbers of the Python pinocchio.Model.
// Every joint of a sagittal chain turns about the y axis of its frame: stepping_compiled.py hands over
// the chain with each reversed (-y) joint's frame turned half a turn about x, so that all
// joints are Pinocchio's JointModelRY and the model can use a joint collection holding that
// one joint type (plus the mimic joint Pinocchio's model code requires). The joint visitors
// then dispatch over one type, which is what makes this ABA faster than the generic one.
//
// C ABI only (extern "C"), called through ctypes; all arrays are C-contiguous doubles.

#ifdef GAITLAB_EXTENSION
  #define PY_SSIZE_T_CLEAN
  #include <Python.h> // first, as Python requires
#endif

#include <chrono>
#include <cmath>
#include <cstdint>
#include <new>
#include <string>

#include <pinocchio/config.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>

#ifndef GAITLAB_SOURCE_TAG
  #define GAITLAB_SOURCE_TAG ""
#endif

namespace
{
  template<typename Scalar, int Options>
  struct SagittalJointCollectionTpl
  {
    typedef pinocchio::JointModelRevoluteTpl<Scalar, Options, 1> JointModelRY;
    typedef pinocchio::JointDataRevoluteTpl<Scalar, Options, 1> JointDataRY;
    typedef pinocchio::JointModelMimicTpl<Scalar, Options, SagittalJointCollectionTpl> JointModelMimic;
    typedef pinocchio::JointDataMimicTpl<Scalar, Options, SagittalJointCollectionTpl> JointDataMimic;
    typedef boost::variant<JointModelRY, boost::recursive_wrapper<JointModelMimic>> JointModelVariant;
    typedef boost::variant<JointDataRY, boost::recursive_wrapper<JointDataMimic>> JointDataVariant;
  };

  using Model = pinocchio::ModelTpl<double, 0, SagittalJointCollectionTpl>;
  using Data = pinocchio::DataTpl<double, 0, SagittalJointCollectionTpl>;
  using JointRY = SagittalJointCollectionTpl<double, 0>::JointModelRY;

  struct Handle
  {
    Model model;
    Data data;
  };

  // A heel strike to stop at (first < 0: none): points in their joints' frames.
  struct Landing
  {
    int64_t first;
    std::size_t heel_joint, toe_joint;
    Eigen::Vector3d heel, toe;
    double pivot_z, floor_z;
  };

  template<int N>
  using Vec = Eigen::Matrix<double, N, 1>;
  template<int N>
  using RowMat = Eigen::Matrix<double, N, N, Eigen::RowMajor>;

  template<typename V>
  bool finite(const V & x)
  {
    for (Eigen::Index i = 0; i < x.size(); ++i)
      if (!std::isfinite(x[i]))
        return false;
    return true;
  }

  // The phase loop for N coordinates (N = 11 for the stance chains: fixed-size vectors and
  // gain matrices; Eigen::Dynamic for anything else).
  template<int N>
  int64_t rk4(
    Handle & hd,
    int64_t n,
    double h,
    const double * q0,
    const double * v0,
    const double * ff,
    const double * qr,
    const double * vr,
    const double * kp,
    const double * kd,
    int hip_id,
    const Landing & landing,
    double * qs,
    double * vs,
    double * taus,
    double * hip_z,
    int64_t * stop)
  {
    using V = Vec<N>;
    using CV = Eigen::Map<const V>;
    using CM = Eigen::Map<const RowMat<N>>;
    const Model & model = hd.model;
    Data & data = hd.data;
    const Eigen::Index nq = model.nq;
    const RowMat<N> Kp = CM(kp, nq, nq), Kd = CM(kd, nq, nq);
    V q = CV(q0, nq), v = CV(v0, nq);
    V q2(nq), v2(nq), q3(nq), v3(nq), q4(nq), v4(nq);
    V a1(nq), a2(nq), a3(nq), a4(nq), tau(nq), e(nq);
    const auto hip = static_cast<std::size_t>(hip_id);

    auto acc = [&](int64_t j, const V & qq, const V & vv, V & a) {
      e = CV(qr + j * nq, nq) - qq;
      tau.noalias() = Kp * e;
      e = CV(vr + j * nq, nq) - vv;
      tau.noalias() += Kd * e;
      tau += CV(ff + j * nq, nq);
      a = pinocchio::aba(model, data, qq, vv, tau, pinocchio::Convention::WORLD);
    };
    auto store = [&](int64_t k) {
      Eigen::Map<V>(qs + k * nq, nq) = q;
      Eigen::Map<V>(vs + k * nq, nq) = v;
      Eigen::Map<V>(taus + k * nq, nq) = tau;
    };
    // the swing heel's landing, tested on the placements ABA has just computed at step k's q
    bool have_previous = false;
    double previous = 0.0;
    auto landed = [&](int64_t k) {
      if (landing.first < 0 || k < landing.first)
        return false;
      const Eigen::Vector3d heel = data.oMi[landing.heel_joint].act(landing.heel);
      const Eigen::Vector3d toe = data.oMi[landing.toe_joint].act(landing.toe);
      const double z = landing.pivot_z + heel[2];
      const bool hit = heel[0] > toe[0] && z <= landing.floor_z && (!have_previous || z < previous);
      have_previous = true;
      previous = z;
      return hit;
    };

    for (int64_t k = 0; k < n; ++k)
    {
      const int64_t j = 2 * k;
      if (!(finite(q) && finite(v)))
        return k;
      acc(j, q, v, a1);
      store(k);
      if (k % 10 == 0) // ABA's world-convention pass has just placed every joint at q
        hip_z[k] = data.oMi[hip].translation()[2];
      if (landed(k))
      {
        *stop = k;
        return -1;
      }
      q2 = q + h / 2 * v;
      v2 = v + h / 2 * a1;
      acc(j + 1, q2, v2, a2);
      q3 = q + h / 2 * v2;
      v3 = v + h / 2 * a2;
      acc(j + 1, q3, v3, a3);
      q4 = q + h * v3;
      v4 = v + h * a3;
      acc(j + 2, q4, v4, a4);
      q += h / 6 * (v + 2 * v2 + 2 * v3 + v4);
      v += h / 6 * (a1 + 2 * a2 + 2 * a3 + a4);
    }
    if (!(finite(q) && finite(v)))
      return n;
    acc(2 * n, q, v, a1);
    store(n);
    if (landed(n))
      *stop = n;
    return -1;
  }
} // namespace

extern "C" {

// njoints - 1 revolute-y joints. placements: (njoints, 12) rotation row-major then
// translation; inertias: (njoints, 13) mass, lever (3), rotational inertia about the centre
// of mass row-major (9). Row 0 (universe) is ignored. Returns nullptr on any exception.
void * fl_model_new(
  int njoints,
  const int * parents,
  const double * placements,
  const double * inertias,
  const double * armature,
  const double * gravity)
{
  try
  {
    Handle * h = new Handle();
    Model & m = h->model;
    for (int i = 1; i < njoints; ++i)
    {
      const double * p = placements + 12 * i;
      Eigen::Matrix3d rot;
      rot << p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8];
      const pinocchio::SE3 placement(rot, Eigen::Vector3d(p[9], p[10], p[11]));
      const auto parent = static_cast<pinocchio::JointIndex>(parents[i]);
      m.addJoint(parent, JointRY(), placement, "j" + std::to_string(i));
      const double * y = inertias + 13 * i;
      Eigen::Matrix3d inertia;
      inertia << y[4], y[5], y[6], y[7], y[8], y[9], y[10], y[11], y[12];
      m.inertias[static_cast<std::size_t>(i)] =
        pinocchio::Inertia(y[0], Eigen::Vector3d(y[1], y[2], y[3]), inertia);
    }
    m.armature = Eigen::Map<const Eigen::VectorXd>(armature, m.nv);
    m.gravity = pinocchio::Motion(
      Eigen::Vector3d(gravity[0], gravity[1], gravity[2]),
      Eigen::Vector3d(gravity[3], gravity[4], gravity[5]));
    h->data = Data(m);
    return h;
  }
  catch (...)
  {
    return nullptr;
  }
}

void fl_model_free(void * handle)
{
  delete static_cast<Handle *>(handle);
}

// RK4 over n steps of h [s]. ff, qr, vr: (2n + 1, nq) values at every stage time; kp, kd:
// (nq, nq). Outputs qs, vs, taus: (n + 1, nq); hip_z: (n + 1,) world z of joint `hip_id`'s
// origin at every 10th step (other entries untouched). Heel strike (land_first >= 0): from step
// land_first on, stop at the first step where the point land_points[0:3] of joint
// land_joints[0] (the swing heel), ahead in x of land_points[3:6] of joint land_joints[1] (the
// stance toe), has pivot_z + its z <= floor_z and lower than one step before; *stop is then
// that step (outputs filled up to it), else it is left alone. Returns -1 when every state
// reached is finite, else the index k of the first non-finite state qs[k] / vs[k] (outputs
// filled up to k - 1), -2 on an exception.
int64_t fl_rk4(
  void * handle,
  int64_t n,
  double h,
  const double * q0,
  const double * v0,
  const double * ff,
  const double * qr,
  const double * vr,
  const double * kp,
  const double * kd,
  int hip_id,
  int64_t land_first,
  const int * land_joints,
  const double * land_points,
  double pivot_z,
  double floor_z,
  double * qs,
  double * vs,
  double * taus,
  double * hip_z,
  int64_t * stop)
{
  try
  {
    Handle & hd = *static_cast<Handle *>(handle);
    const Landing landing{
      land_first,
      static_cast<std::size_t>(land_joints[0]),
      static_cast<std::size_t>(land_joints[1]),
      Eigen::Vector3d(land_points[0], land_points[1], land_points[2]),
      Eigen::Vector3d(land_points[3], land_points[4], land_points[5]),
      pivot_z,
      floor_z};
    if (hd.model.nq == 11)
      return rk4<11>(hd, n, h, q0, v0, ff, qr, vr, kp, kd, hip_id, landing, qs, vs, taus, hip_z, stop);
    return rk4<Eigen::Dynamic>(
      hd, n, h, q0, v0, ff, qr, vr, kp, kd, hip_id, landing, qs, vs, taus, hip_z, stop);
  }
  catch (...)
  {
    return -2;
  }
}

// Benchmark baseline: mean wall time [ns] of one world-convention ABA call on this model at
// (q, v, tau), over `reps` calls (q[0] nudged by 1e-12 rad each call so none is skipped).
double fl_time_aba(void * handle, const double * q, const double * v, const double * tau, int64_t reps)
{
  Handle & hd = *static_cast<Handle *>(handle);
  const Eigen::Index nv = hd.model.nv;
  Eigen::VectorXd qq = Eigen::Map<const Eigen::VectorXd>(q, nv);
  const Eigen::VectorXd vv = Eigen::Map<const Eigen::VectorXd>(v, nv);
  const Eigen::VectorXd tt = Eigen::Map<const Eigen::VectorXd>(tau, nv);
  volatile double sink = 0.0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int64_t i = 0; i < reps; ++i)
  {
    qq[0] += 1e-12;
    sink = sink + pinocchio::aba(hd.model, hd.data, qq, vv, tt, pinocchio::Convention::WORLD)[0];
  }
  const auto t1 = std::chrono::steady_clock::now();
  return std::chrono::duration<double, std::nano>(t1 - t0).count() / static_cast<double>(reps);
}

// Hash of the source this library was built from, which gaitlab.compiled compares with the shipped file.
const char * gaitlab_source_tag()
{
  return GAITLAB_SOURCE_TAG;
}

// The Pinocchio whose headers this library was compiled against.
const char * gaitlab_pinocchio_version()
{
  return PINOCCHIO_VERSION;
}

} // extern "C"

#ifdef GAITLAB_EXTENSION
// A module with no Python API (stepping_compiled.py calls the functions above through ctypes):
// the init function only makes the library a valid extension module, installed and found like
// any other.
static PyModuleDef stepping_compiled_module = {PyModuleDef_HEAD_INIT, "_stepping_compiled", nullptr, 0, nullptr};

PyMODINIT_FUNC PyInit__stepping_compiled()
{
  return PyModule_Create(&stepping_compiled_module);
}
#endif
