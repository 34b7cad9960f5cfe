/* The identified damper for C controllers and for Simulink / LabVIEW
 * wrappers: an opaque handle over mrid::Damper (damper/damper.h), C99.
 * Units mm, mm/s, A, s, N. Every function returns MRID_DAMPER_OK or an error
 * code; mrid_damper_last_error() then holds a message naming the file or the
 * argument (per thread, until the thread's next failing call).
 *
 *   mrid_damper* d;
 *   if (mrid_damper_open("fit.json", &d) != MRID_DAMPER_OK) { puts(mrid_damper_last_error()); ... }
 *   mrid_damper_reset(d, NULL);                  first sample: the rest state
 *   each sample: mrid_damper_step(d, x_mm, v_mm_s, current_a, dt_s, &force_n);
 *   mrid_damper_close(d);
 *
 * mrid_damper_step allocates nothing and makes no system call. A handle is
 * not to be shared between threads without a lock; separate handles are
 * independent. */
#ifndef MRID_DAMPER_H
#define MRID_DAMPER_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

enum {
  MRID_DAMPER_OK = 0,
  MRID_DAMPER_ERROR_ARGUMENT = 1, /* a null pointer, a non-finite number, dt <= 0, an index out of range */
  MRID_DAMPER_ERROR_FIT = 2,      /* fit.json missing, unreadable or not a fit record */
  MRID_DAMPER_ERROR_MEMORY = 3,
  MRID_DAMPER_ERROR_INTERNAL = 4
};

typedef struct mrid_damper mrid_damper;

/* Opens the joint model of a fit.json written by `mrid fit`; *out is NULL on failure. */
int mrid_damper_open(const char* fit_json, mrid_damper** out);
void mrid_damper_close(mrid_damper* d); /* NULL is accepted */

/* The message of the calling thread's last failed call ("" when none). */
const char* mrid_damper_last_error(void);

/* The next step is the first sample of a signal: its state is the rest state
 * (state NULL; what `mrid validate` starts from) or state[0 .. state_count-1]. */
int mrid_damper_reset(mrid_damper* d, const double* state);

/* Advances from the previous sample over dt_s (ignored on the first sample
 * after a reset) to this one and writes the force here. */
int mrid_damper_step(mrid_damper* d, double x_mm, double v_mm_s, double current_a, double dt_s, double* force_n);

/* n samples from the rest state: t_s strictly increasing; v_mm_s NULL for the
 * three-point derivative of x_mm; force_n receives n values. */
int mrid_damper_simulate(mrid_damper* d, size_t n, const double* t_s, const double* x_mm, const double* v_mm_s,
                         const double* current_a, double* force_n);

/* The model: its family ("boucwen", "boucwen-tanh", "boucwen-power", "tanh",
 * "spencer"), parameters (names, units, values at a coil current), the
 * currents it was fitted over, the coil lag eta [1/s] (HUGE_VAL: none) and
 * its internal states. Strings live as long as the handle. */
const char* mrid_damper_family(const mrid_damper* d);
int mrid_damper_parameter_count(const mrid_damper* d);
const char* mrid_damper_parameter_name(const mrid_damper* d, int index); /* NULL out of range */
const char* mrid_damper_parameter_unit(const mrid_damper* d, int index);
int mrid_damper_parameters(const mrid_damper* d, double current_a, double* values); /* parameter_count values */
int mrid_damper_current_range(const mrid_damper* d, double* min_a, double* max_a);
double mrid_damper_current_lag(const mrid_damper* d);
int mrid_damper_state_count(const mrid_damper* d);
const char* mrid_damper_state_name(const mrid_damper* d, int index);
int mrid_damper_state(const mrid_damper* d, double* state); /* state_count values */

#ifdef __cplusplus
}
#endif

#endif /* MRID_DAMPER_H */
