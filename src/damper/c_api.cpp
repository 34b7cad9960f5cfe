// The C interface of damper/mrid_damper.h over mrid::Damper: exceptions end
// here, as codes with the message kept per thread.
#include <cmath>
#include <exception>
#include <new>
#include <string>

#include "core/error.h"
#include "damper/damper.h"
#include "damper/mrid_damper.h"

struct mrid_damper {
  mrid::Damper damper;
};

namespace {

thread_local std::string last_error;

int fail(int code, const std::string& message) {
  try {
    last_error = message;
  } catch (...) {
    // No memory for the message: the code says enough.
  }
  return code;
}

// Runs f, turning what it throws into a code and the thread's message.
template <class F>
int guarded(const char* function, F&& f) {
  try {
    f();
    return MRID_DAMPER_OK;
  } catch (const mrid::Error& e) {
    return fail(MRID_DAMPER_ERROR_ARGUMENT, std::string(function) + ": " + e.what());
  } catch (const std::bad_alloc&) {
    return fail(MRID_DAMPER_ERROR_MEMORY, std::string(function) + ": out of memory");
  } catch (const std::exception& e) {
    return fail(MRID_DAMPER_ERROR_INTERNAL, std::string(function) + ": " + e.what());
  } catch (...) {
    return fail(MRID_DAMPER_ERROR_INTERNAL, std::string(function) + ": unknown error");
  }
}

bool in_range(int index, int count) { return index >= 0 && index < count; }

}  // namespace

extern "C" {

int mrid_damper_open(const char* fit_json, mrid_damper** out) {
  if (!out) return fail(MRID_DAMPER_ERROR_ARGUMENT, "mrid_damper_open: out is NULL");
  *out = nullptr;
  if (!fit_json) return fail(MRID_DAMPER_ERROR_ARGUMENT, "mrid_damper_open: fit_json is NULL");
  try {
    *out = new mrid_damper{mrid::Damper::load(fit_json)};
    return MRID_DAMPER_OK;
  } catch (const mrid::Error& e) {
    return fail(MRID_DAMPER_ERROR_FIT, e.what());
  } catch (const std::bad_alloc&) {
    return fail(MRID_DAMPER_ERROR_MEMORY, std::string(fit_json) + ": out of memory reading the fit record");
  } catch (const std::exception& e) {
    return fail(MRID_DAMPER_ERROR_FIT, std::string(fit_json) + ": " + e.what());
  }
}

void mrid_damper_close(mrid_damper* d) { delete d; }

const char* mrid_damper_last_error(void) { return last_error.c_str(); }

int mrid_damper_reset(mrid_damper* d, const double* state) {
  if (!d) return fail(MRID_DAMPER_ERROR_ARGUMENT, "mrid_damper_reset: the handle is NULL");
  if (!state) {
    d->damper.reset();
    return MRID_DAMPER_OK;
  }
  for (int j = 0; j < d->damper.state_count(); ++j)
    if (!std::isfinite(state[j]))
      return fail(MRID_DAMPER_ERROR_ARGUMENT, "mrid_damper_reset: state[" + std::to_string(j) + "] (" +
                                                  d->damper.state_names()[static_cast<std::size_t>(j)] +
                                                  ") is not a finite number");
  d->damper.reset(state);
  return MRID_DAMPER_OK;
}

int mrid_damper_step(mrid_damper* d, double x_mm, double v_mm_s, double current_a, double dt_s, double* force_n) {
  if (!d || !force_n) return fail(MRID_DAMPER_ERROR_ARGUMENT, "mrid_damper_step: the handle or force_n is NULL");
  return guarded("mrid_damper_step", [&] { *force_n = d->damper.step(x_mm, v_mm_s, current_a, dt_s); });
}

int mrid_damper_simulate(mrid_damper* d, size_t n, const double* t_s, const double* x_mm, const double* v_mm_s,
                         const double* current_a, double* force_n) {
  if (!d || (n && (!t_s || !x_mm || !current_a || !force_n)))
    return fail(MRID_DAMPER_ERROR_ARGUMENT, "mrid_damper_simulate: the handle, t_s, x_mm, current_a or force_n is NULL");
  return guarded("mrid_damper_simulate", [&] {
    using Map = Eigen::Map<const Eigen::VectorXd>;
    const auto size = static_cast<Eigen::Index>(n);
    const Eigen::VectorXd t = Map(t_s, size), x = Map(x_mm, size), i = Map(current_a, size);
    const mrid::Damper::Simulation s =
        v_mm_s ? d->damper.simulate(t, x, Map(v_mm_s, size), i) : d->damper.simulate(t, x, i);
    Eigen::Map<Eigen::VectorXd>(force_n, size) = s.force_n;
  });
}

const char* mrid_damper_family(const mrid_damper* d) { return d ? d->damper.family().c_str() : nullptr; }

int mrid_damper_parameter_count(const mrid_damper* d) { return d ? d->damper.parameter_count() : 0; }

const char* mrid_damper_parameter_name(const mrid_damper* d, int index) {
  if (!d || !in_range(index, d->damper.parameter_count())) return nullptr;
  return d->damper.parameter_names()[static_cast<std::size_t>(index)].c_str();
}

const char* mrid_damper_parameter_unit(const mrid_damper* d, int index) {
  if (!d || !in_range(index, d->damper.parameter_count())) return nullptr;
  return d->damper.parameter_units()[static_cast<std::size_t>(index)].c_str();
}

int mrid_damper_parameters(const mrid_damper* d, double current_a, double* values) {
  if (!d || !values) return fail(MRID_DAMPER_ERROR_ARGUMENT, "mrid_damper_parameters: the handle or values is NULL");
  if (!std::isfinite(current_a))
    return fail(MRID_DAMPER_ERROR_ARGUMENT, "mrid_damper_parameters: current_a is not a finite number");
  d->damper.parameters(current_a, values);
  return MRID_DAMPER_OK;
}

int mrid_damper_current_range(const mrid_damper* d, double* min_a, double* max_a) {
  if (!d || !min_a || !max_a)
    return fail(MRID_DAMPER_ERROR_ARGUMENT, "mrid_damper_current_range: the handle, min_a or max_a is NULL");
  *min_a = d->damper.current_min_a();
  *max_a = d->damper.current_max_a();
  return MRID_DAMPER_OK;
}

double mrid_damper_current_lag(const mrid_damper* d) { return d ? d->damper.current_lag_per_s() : NAN; }

int mrid_damper_state_count(const mrid_damper* d) { return d ? d->damper.state_count() : 0; }

const char* mrid_damper_state_name(const mrid_damper* d, int index) {
  if (!d || !in_range(index, d->damper.state_count())) return nullptr;
  return d->damper.state_names()[static_cast<std::size_t>(index)].c_str();
}

int mrid_damper_state(const mrid_damper* d, double* state) {
  if (!d || !state) return fail(MRID_DAMPER_ERROR_ARGUMENT, "mrid_damper_state: the handle or state is NULL");
  d->damper.state(state);
  return MRID_DAMPER_OK;
}

}  // extern "C"
