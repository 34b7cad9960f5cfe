#include "model/boucwen/cvode.h"

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <cstdlib>
#include <exception>
#include <limits>
#include <memory>
#include <sstream>
#include <string>

#include "core/error.h"

namespace mrid {
namespace {

// What the C callbacks need. An exception thrown by the user's velocity
// function must not unwind through SUNDIALS' C frames, so it is parked here
// and rethrown once CVode has returned.
struct RhsData {
  HysteresisShape shape;
  bool n_is_two = true;
  const std::function<double(double)>* velocity = nullptr;
  std::exception_ptr error;
  std::string last_message;  // CVODE's own wording of its last error
};

// Keeps CVODE quiet on stderr (mrid reports through mrid::Error) but remembers
// its explanation for the exception message.
void capture_message(int, const char*, const char* function, char* msg, void* user_data) {
  auto& d = *static_cast<RhsData*>(user_data);
  d.last_message = std::string(function ? function : "CVODE") + ": " + (msg ? msg : "");
}

// z|z|^(n−1) and |z|^n, exact (pow-free) for n = 2.
double signed_power(double z, const RhsData& d) {
  if (d.n_is_two) return z * std::abs(z);
  const double az = std::abs(z);
  return az == 0.0 ? 0.0 : std::copysign(std::pow(az, d.shape.n), z);
}
double abs_power(double z, const RhsData& d) {
  return d.n_is_two ? z * z : std::pow(std::abs(z), d.shape.n);
}
// n|z|^(n−1): derivative of z|z|^(n−1), and of |z|^n up to sgn(z).
double power_slope(double z, const RhsData& d) {
  const double az = std::abs(z);
  if (d.n_is_two) return 2.0 * az;
  return az == 0.0 ? 0.0 : d.shape.n * std::pow(az, d.shape.n - 1.0);
}

int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user_data) {
  auto& d = *static_cast<RhsData*>(user_data);
  try {
    const double v = (*d.velocity)(t);
    const double z = NV_Ith_S(y, 0);
    const auto& s = d.shape;
    NV_Ith_S(ydot, 0) =
        -s.gamma * std::abs(v) * signed_power(z, d) - s.beta * v * abs_power(z, d) + s.A * v;
    return std::isfinite(NV_Ith_S(ydot, 0)) ? 0 : 1;  // 1 = recoverable: CVODE retries smaller
  } catch (...) {
    d.error = std::current_exception();
    return -1;  // unrecoverable: stop now
  }
}

int jacobian(sunrealtype t, N_Vector y, N_Vector, SUNMatrix J, void* user_data, N_Vector,
             N_Vector, N_Vector) {
  auto& d = *static_cast<RhsData*>(user_data);
  try {
    const double v = (*d.velocity)(t);
    const double z = NV_Ith_S(y, 0);
    const double sgn_z = z > 0 ? 1.0 : (z < 0 ? -1.0 : 0.0);
    const double slope = power_slope(z, d);
    SM_ELEMENT_D(J, 0, 0) =
        -d.shape.gamma * std::abs(v) * slope - d.shape.beta * v * slope * sgn_z;
    return 0;
  } catch (...) {
    d.error = std::current_exception();
    return -1;
  }
}

// RAII owners for the SUNDIALS objects, so every exit path frees them.
struct ContextDeleter {
  void operator()(SUNContext ctx) const { SUNContext_Free(&ctx); }
};
struct VectorDeleter {
  void operator()(N_Vector v) const { N_VDestroy(v); }
};
struct MatrixDeleter {
  void operator()(SUNMatrix m) const { SUNMatDestroy(m); }
};
struct SolverDeleter {
  void operator()(SUNLinearSolver s) const { SUNLinSolFree(s); }
};
struct CvodeDeleter {
  void operator()(void* mem) const { CVodeFree(&mem); }
};
using ContextPtr = std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextDeleter>;
using VectorPtr = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter>;
using MatrixPtr = std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixDeleter>;
using SolverPtr = std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, SolverDeleter>;
using CvodePtr = std::unique_ptr<void, CvodeDeleter>;

std::string flag_name(int flag) {
  char* name = CVodeGetReturnFlagName(flag);  // malloc'd by SUNDIALS
  std::string result = name ? name : "unknown";
  std::free(name);
  return result + " (" + std::to_string(flag) + ")";
}

void check(int flag, const char* call) {
  if (flag < 0) throw Error(std::string("CVODE: ") + call + " failed: " + flag_name(flag));
}

template <typename T>
T* require(T* p, const char* what) {
  if (!p) throw Error(std::string("CVODE: could not create ") + what + " (out of memory?)");
  return p;
}

void validate_times(const Eigen::VectorXd& times_s) {
  if (times_s.size() < 1) throw Error("integrate_z_cvode: no output times given");
  for (Eigen::Index k = 0; k + 1 < times_s.size(); ++k) {
    if (!(times_s[k + 1] > times_s[k])) {
      std::ostringstream msg;
      msg << "integrate_z_cvode: output times must be strictly ascending, but times["
          << k + 1 << "] = " << times_s[k + 1] << " s follows times[" << k
          << "] = " << times_s[k] << " s";
      throw Error(msg.str());
    }
  }
}

double default_max_step(const Eigen::VectorXd& times_s) {
  double smallest = std::numeric_limits<double>::infinity();
  for (Eigen::Index k = 0; k + 1 < times_s.size(); ++k)
    smallest = std::min(smallest, times_s[k + 1] - times_s[k]);
  return smallest / 20.0;
}

}  // namespace

Eigen::VectorXd integrate_z_cvode(const HysteresisShape& shape,
                                  const std::function<double(double)>& velocity_mm_s,
                                  const Eigen::VectorXd& times_s, double z0,
                                  const CvodeOptions& options) {
  validate_times(times_s);
  Eigen::VectorXd z(times_s.size());
  z[0] = z0;
  if (times_s.size() == 1) return z;

  RhsData data{shape, shape.n == 2.0, &velocity_mm_s, nullptr, {}};

  SUNContext raw_ctx = nullptr;
  check(SUNContext_Create(nullptr, &raw_ctx), "SUNContext_Create");
  ContextPtr ctx(raw_ctx);
  VectorPtr y(require(N_VNew_Serial(1, ctx.get()), "the state vector"));
  NV_Ith_S(y.get(), 0) = z0;
  // Declared after ctx/y so it is destroyed before them.
  CvodePtr mem(require(CVodeCreate(CV_BDF, ctx.get()), "the CVODE solver"));
  check(CVodeSetErrHandlerFn(mem.get(), capture_message, &data), "CVodeSetErrHandlerFn");
  check(CVodeInit(mem.get(), rhs, times_s[0], y.get()), "CVodeInit");
  check(CVodeSStolerances(mem.get(), options.rtol, options.atol), "CVodeSStolerances");
  MatrixPtr J(require(SUNDenseMatrix(1, 1, ctx.get()), "the dense matrix"));
  SolverPtr solver(require(SUNLinSol_Dense(y.get(), J.get(), ctx.get()), "the dense solver"));
  check(CVodeSetLinearSolver(mem.get(), solver.get(), J.get()), "CVodeSetLinearSolver");
  check(CVodeSetJacFn(mem.get(), jacobian), "CVodeSetJacFn");
  check(CVodeSetUserData(mem.get(), &data), "CVodeSetUserData");
  check(CVodeSetMaxNumSteps(mem.get(), options.max_steps), "CVodeSetMaxNumSteps");
  const double max_step = options.max_step_s > 0 ? options.max_step_s : default_max_step(times_s);
  check(CVodeSetMaxStep(mem.get(), max_step), "CVodeSetMaxStep");

  for (Eigen::Index k = 1; k < times_s.size(); ++k) {
    sunrealtype t_reached = times_s[k - 1];
    const int flag = CVode(mem.get(), times_s[k], y.get(), &t_reached, CV_NORMAL);
    if (data.error) std::rethrow_exception(data.error);
    if (flag < 0) {
      std::ostringstream msg;
      msg << "CVODE: integrating z failed at t = " << t_reached << " s on the way to t = "
          << times_s[k] << " s (output " << k << "): " << flag_name(flag);
      if (!data.last_message.empty()) msg << " — " << data.last_message;
      throw Error(msg.str());
    }
    z[k] = NV_Ith_S(y.get(), 0);
  }
  // Solver objects must go before the context; unique_ptrs are destroyed in
  // reverse declaration order: solver, J, mem, y, ctx.
  return z;
}

}  // namespace mrid
