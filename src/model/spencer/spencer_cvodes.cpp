#include "model/spencer/spencer_cvodes.h"

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <cstdlib>
#include <memory>
#include <string>

#include "core/error.h"
#include "model/spencer/equations.h"

namespace mrid {
namespace {

using namespace spencer;

// What the C callbacks see: θ and the current sample interval's velocity.
struct Data {
  const double* theta = nullptr;
  double t0 = 0, dt = 1, v0 = 0, v1 = 0;
  std::string last_message;
  double velocity(double t) const { return v0 + (v1 - v0) * (t - t0) / dt; }
};

void capture_message(int, const char*, const char* function, char* msg, void* user) {
  static_cast<Data*>(user)->last_message = std::string(function ? function : "CVODES") + ": " + (msg ? msg : "");
}

int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
  const auto& d = *static_cast<Data*>(user);
  const double u = NV_Ith_S(y, 0), z = NV_Ith_S(y, 1);
  const double w = relative_velocity(d.theta, u, z, d.velocity(t));
  NV_Ith_S(ydot, 0) = w;
  NV_Ith_S(ydot, 1) = z_rate(d.theta, z, w);
  return std::isfinite(NV_Ith_S(ydot, 1)) ? 0 : 1;  // 1: CVODES retries with a smaller step
}

int jac(sunrealtype t, N_Vector y, N_Vector, SUNMatrix J, void* user, N_Vector, N_Vector, N_Vector) {
  const auto& d = *static_cast<Data*>(user);
  const Linearization L = linearize(d.theta, NV_Ith_S(y, 0), NV_Ith_S(y, 1), d.velocity(t));
  SM_ELEMENT_D(J, 0, 0) = L.w_u;
  SM_ELEMENT_D(J, 0, 1) = L.w_z;
  SM_ELEMENT_D(J, 1, 0) = L.g_u;
  SM_ELEMENT_D(J, 1, 1) = L.g_z;
  return 0;
}

// ṡ_i = ∂f/∂(u, z)·s_i + ∂f/∂θ_i, analytic (one parameter at a time).
int sens_rhs(int, sunrealtype t, N_Vector y, N_Vector, int i, N_Vector s, N_Vector sdot, void* user,
             N_Vector, N_Vector) {
  const auto& d = *static_cast<Data*>(user);
  const Linearization L = linearize(d.theta, NV_Ith_S(y, 0), NV_Ith_S(y, 1), d.velocity(t));
  const double su = NV_Ith_S(s, 0), sz = NV_Ith_S(s, 1);
  NV_Ith_S(sdot, 0) = L.w_u * su + L.w_z * sz + L.w_p[i];
  NV_Ith_S(sdot, 1) = L.g_u * su + L.g_z * sz + L.g_p[i];
  return 0;
}

struct Deleters {
  void operator()(SUNContext c) const { SUNContext_Free(&c); }
  void operator()(N_Vector v) const { N_VDestroy(v); }
  void operator()(SUNMatrix m) const { SUNMatDestroy(m); }
  void operator()(SUNLinearSolver s) const { SUNLinSolFree(s); }
};
struct CvodeDeleter {
  void operator()(void* mem) const { CVodeFree(&mem); }
};
struct SensDeleter {
  int n;
  void operator()(N_Vector* v) const { N_VDestroyVectorArray(v, n); }
};
template <class P>
using Owned = std::unique_ptr<std::remove_pointer_t<P>, Deleters>;

void check(int flag, const char* call, const Data& d) {
  if (flag >= 0) return;
  char* name = CVodeGetReturnFlagName(flag);
  std::string text = std::string("CVODES: ") + call + " failed: " + (name ? name : "unknown");
  std::free(name);
  if (!d.last_message.empty()) text += " — " + d.last_message;
  throw Error(text);
}

template <class P>
P require(P p, const char* what) {
  if (!p) throw Error(std::string("CVODES: could not create ") + what);
  return p;
}

// Force and ∂F/∂θ at one sample from the state and its sensitivities:
// F = c1·(ẋ − w) + k1·x + f0 with w a function of (u, z, θ).
void emit(const double* p, N_Vector y, N_Vector* s, double x, double v, Eigen::Index k,
          Eigen::Index n, double* force, double* jacobian) {
  const Linearization L = linearize(p, NV_Ith_S(y, 0), NV_Ith_S(y, 1), v);
  force[k] = spencer::force(p, L.w, x, v);
  if (!jacobian) return;
  for (int i = 0; i < kParams; ++i) {
    const double dw = L.w_u * NV_Ith_S(s[i], 0) + L.w_z * NV_Ith_S(s[i], 1) + L.w_p[i];
    jacobian[i * n + k] = -p[kC1] * dw;
  }
  jacobian[kC1 * n + k] += v - L.w;
  jacobian[kK1 * n + k] += x;
  jacobian[kF0 * n + k] += 1.0;
}

}  // namespace

SpencerCvodesOptions spencer_cvodes_reference() {
  SpencerCvodesOptions o;
  o.rtol = 1e-10;
  o.atol = 1e-12;
  o.max_steps = 1000000;
  return o;
}

void simulate_spencer_cvodes(const double* theta, const SamplePath& path, double* force,
                             double* jacobian, const SpencerCvodesOptions& o) {
  Data d;
  d.theta = theta;
  d.dt = path.dt_s;
  const Eigen::Index n = path.outputs();
  SUNContext raw = nullptr;
  check(SUNContext_Create(nullptr, &raw), "SUNContext_Create", d);
  Owned<SUNContext> ctx(raw);
  Owned<N_Vector> y(require(N_VNew_Serial(2, ctx.get()), "the state"));
  N_VConst(0.0, y.get());  // rest: u = x − y = 0, z = 0
  std::unique_ptr<N_Vector, SensDeleter> s(require(N_VCloneVectorArray(kParams, y.get()), "the sensitivities"),
                                           SensDeleter{kParams});
  for (int i = 0; i < kParams; ++i) N_VConst(0.0, s.get()[i]);  // the rest state does not depend on θ
  if (path.prelude == 0 && n > 0) emit(theta, y.get(), s.get(), path.x_mm[0], path.v_mm_s[0], 0, n, force, jacobian);
  if (path.size < 2) return;

  std::unique_ptr<void, CvodeDeleter> mem(require(CVodeCreate(CV_BDF, ctx.get()), "the solver"));
  void* m = mem.get();
  check(CVodeSetErrHandlerFn(m, capture_message, &d), "CVodeSetErrHandlerFn", d);
  check(CVodeInit(m, rhs, 0.0, y.get()), "CVodeInit", d);
  check(CVodeSStolerances(m, o.rtol, o.atol), "CVodeSStolerances", d);
  Owned<SUNMatrix> J(require(SUNDenseMatrix(2, 2, ctx.get()), "the matrix"));
  Owned<SUNLinearSolver> ls(require(SUNLinSol_Dense(y.get(), J.get(), ctx.get()), "the linear solver"));
  check(CVodeSetLinearSolver(m, ls.get(), J.get()), "CVodeSetLinearSolver", d);
  check(CVodeSetJacFn(m, jac), "CVodeSetJacFn", d);
  check(CVodeSetUserData(m, &d), "CVodeSetUserData", d);
  check(CVodeSetMaxNumSteps(m, o.max_steps), "CVodeSetMaxNumSteps", d);
  check(CVodeSetMaxStep(m, path.dt_s), "CVodeSetMaxStep", d);
  if (jacobian) {
    check(CVodeSensInit1(m, kParams, CV_STAGGERED, sens_rhs, s.get()), "CVodeSensInit1", d);
    // Error weights of each sensitivity scaled by its parameter's size.
    double pbar[kParams];
    for (int i = 0; i < kParams; ++i) pbar[i] = std::abs(theta[i]) > 1e-3 ? std::abs(theta[i]) : 1.0;
    check(CVodeSetSensParams(m, nullptr, pbar, nullptr), "CVodeSetSensParams", d);
    check(CVodeSensEEtolerances(m), "CVodeSensEEtolerances", d);
    check(CVodeSetSensErrCon(m, o.sensitivities_in_error_test ? SUNTRUE : SUNFALSE), "CVodeSetSensErrCon", d);
  }
  for (Eigen::Index k = 1; k < path.size; ++k) {
    d.t0 = (k - 1) * path.dt_s;
    d.v0 = path.v_mm_s[k - 1];
    d.v1 = path.v_mm_s[k];
    const double t1 = k * path.dt_s;
    // Stop exactly at the sample: ẋ's kink there must not be stepped over.
    check(CVodeSetStopTime(m, t1), "CVodeSetStopTime", d);
    sunrealtype reached = d.t0;
    const int flag = CVode(m, t1, y.get(), &reached, CV_NORMAL);
    if (flag < 0) check(flag, ("CVode on the way to sample " + std::to_string(k)).c_str(), d);
    if (k < path.prelude) continue;
    if (jacobian) check(CVodeGetSens(m, &reached, s.get()), "CVodeGetSens", d);
    emit(theta, y.get(), s.get(), path.x_mm[k], path.v_mm_s[k], k - path.prelude, n, force, jacobian);
  }
}

}  // namespace mrid
