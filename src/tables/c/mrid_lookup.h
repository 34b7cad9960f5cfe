/* mrid_lookup.h: the two lookups a semi-active controller makes every
 * sample, in mrid's tables (written by `mrid tables` beside mrid_tables.h):
 * the force at a velocity and current, and the current for a demanded force.
 *
 * C99 and C++, header-only: no allocation, no library, no <math.h>, so it
 * runs on a microcontroller. The same rules as the C++ lookup (lookup.h,
 * TableSet::force / TableSet::current), to 1e-9 with MRID_LOOKUP_REAL double:
 *   - forward: bilinear in the forward grid; v and I clamped to the axes.
 *   - inverse: bilinear in the inverse grid where all four surrounding
 *     cells are achieved (saturation code 0), as MATLAB's interp2 does. Next
 *     to saturation, mixing a saturated current with achieved ones would be
 *     wrong, so there the forward grid's column at v is inverted exactly:
 *     the smallest current that gives F, else the current of the closest
 *     achievable force (0 A for a demand weaker than the 0 A force or of the
 *     wrong sign, the highest current for one stronger than it).
 *
 * Usage with mrid_tables.h (float arrays):
 *     #include "mrid_tables.h"
 *     #include "mrid_lookup.h"
 *     static const mrid_lookup_tables T = MRID_LOOKUP_TABLES_FROM_HEADER;
 *     float i = mrid_lookup_current(&T, f_demand, v, accelerating);
 * Units: mm/s, A, N. accelerating: the branch with a > 0 (nonzero), else a <= 0.
 * Inputs must be finite; every axis needs at least 2 ascending values. */
#ifndef MRID_LOOKUP_H
#define MRID_LOOKUP_H

#include <stddef.h>

/* The tables' and the arithmetic's type: float by default (the arrays of
 * mrid_tables.h; single-precision FPUs), double for tables of doubles. */
#ifndef MRID_LOOKUP_REAL
#define MRID_LOOKUP_REAL float
#endif
typedef MRID_LOOKUP_REAL mrid_real;

/* Saturation codes of the inverse cells (and of mrid_lookup_current_code). */
#define MRID_LOOKUP_ACHIEVED 0u
#define MRID_LOOKUP_BELOW_ACHIEVABLE 1u /* demand below every achievable force */
#define MRID_LOOKUP_ABOVE_ACHIEVABLE 2u /* demand above every achievable force */

typedef struct mrid_lookup_tables {
  size_t n_velocity, n_current, n_force;
  const mrid_real *velocity_mm_s, *current_a, *force_n; /* ascending axes */
  const mrid_real *force_accel_n, *force_decel_n;       /* [i * n_velocity + j] */
  const mrid_real *current_accel_a, *current_decel_a;   /* [j * n_force + k] */
  const unsigned char *current_accel_saturation, *current_decel_saturation;
} mrid_lookup_tables;

/* An initialiser from the arrays and sizes mrid_tables.h defines. */
#define MRID_LOOKUP_TABLES_FROM_HEADER                                                   \
  {MRID_TABLES_N_VELOCITY,        MRID_TABLES_N_CURRENT,          MRID_TABLES_N_FORCE,   \
   mrid_velocity_mm_s,            mrid_current_a,                 mrid_force_n,          \
   mrid_force_accel_n,            mrid_force_decel_n,             mrid_current_accel_a,  \
   mrid_current_decel_a,          mrid_current_accel_saturation,  mrid_current_decel_saturation}

static inline mrid_real mrid_lookup_clamp_(mrid_real x, const mrid_real* axis, size_t n) {
  if (x < axis[0]) return axis[0];
  if (x > axis[n - 1]) return axis[n - 1];
  return x;
}

/* Index i of the cell [axis[i], axis[i+1]] holding x (already clamped: the
 * largest i <= n-2 with axis[i] <= x, as std::upper_bound gives it) and the
 * fraction *w of the way across. The evenly spaced axes mrid writes make the
 * first guess exact or one off; the loops settle any axis. */
static inline size_t mrid_lookup_locate_(const mrid_real* axis, size_t n, mrid_real x, mrid_real* w) {
  const mrid_real span = axis[n - 1] - axis[0];
  mrid_real guess = (x - axis[0]) / span * (mrid_real)(n - 1);
  size_t i;
  mrid_real f;
  if (!(guess > 0)) guess = 0;
  i = guess >= (mrid_real)(n - 2) ? n - 2 : (size_t)guess;
  while (i + 2 < n && axis[i + 1] <= x) ++i;
  while (i > 0 && axis[i] > x) --i;
  f = (x - axis[i]) / (axis[i + 1] - axis[i]);
  *w = f < 0 ? (mrid_real)0 : f > 1 ? (mrid_real)1 : f;
  return i;
}

/* Bilinear value of the rows x cols grid g at fractions (u across row cell
 * i, w across column cell j), in the C++ lookup's order of operations. */
static inline mrid_real mrid_lookup_bilinear_(const mrid_real* g, size_t rows, size_t cols, size_t i,
                                              mrid_real u, size_t j, mrid_real w) {
  const size_t i1 = i + 1 < rows ? i + 1 : rows - 1, j1 = j + 1 < cols ? j + 1 : cols - 1;
  return (1 - u) * ((1 - w) * g[i * cols + j] + w * g[i * cols + j1]) +
         u * ((1 - w) * g[i1 * cols + j] + w * g[i1 * cols + j1]);
}

/* Force [N] at velocity v [mm/s] and current i [A] on a branch. */
static inline mrid_real mrid_lookup_force(const mrid_lookup_tables* t, mrid_real v, mrid_real i, int accelerating) {
  mrid_real u, w;
  size_t r, c;
  i = mrid_lookup_clamp_(i, t->current_a, t->n_current);
  v = mrid_lookup_clamp_(v, t->velocity_mm_s, t->n_velocity);
  r = mrid_lookup_locate_(t->current_a, t->n_current, i, &u);
  c = mrid_lookup_locate_(t->velocity_mm_s, t->n_velocity, v, &w);
  return mrid_lookup_bilinear_(accelerating ? t->force_accel_n : t->force_decel_n, t->n_current,
                               t->n_velocity, r, u, c, w);
}

/* Current [A] for the demand f [N] at velocity v [mm/s] on a branch; *code
 * (when not NULL) gets its saturation code. */
static inline mrid_real mrid_lookup_current_code(const mrid_lookup_tables* t, mrid_real f, mrid_real v,
                                                 int accelerating, unsigned* code) {
  const unsigned char* sat = accelerating ? t->current_accel_saturation : t->current_decel_saturation;
  const mrid_real* fwd = accelerating ? t->force_accel_n : t->force_decel_n;
  const size_t nv = t->n_velocity, nf = t->n_force, ni = t->n_current;
  mrid_real w, u = 0, best_gap = 0, best_i = t->current_a[0], prev_g = 0;
  size_t j, j1, n;
  unsigned best_code = MRID_LOOKUP_ACHIEVED;
  v = mrid_lookup_clamp_(v, t->velocity_mm_s, nv);
  j = mrid_lookup_locate_(t->velocity_mm_s, nv, v, &w);
  j1 = j + 1 < nv ? j + 1 : nv - 1;
  {
    /* The inverse cells around (v, f); beyond the force axis, its edge cells. */
    const int inside = f >= t->force_n[0] && f <= t->force_n[nf - 1];
    const size_t k0 = inside ? mrid_lookup_locate_(t->force_n, nf, f, &u) : f < t->force_n[0] ? 0 : nf - 1;
    const size_t k1 = inside && k0 + 1 < nf ? k0 + 1 : k0;
    const unsigned s = sat[j * nf + k0];
    const mrid_real* cur = accelerating ? t->current_accel_a : t->current_decel_a;
    if (s == sat[j * nf + k1] && s == sat[j1 * nf + k0] && s == sat[j1 * nf + k1]) {
      if (s == MRID_LOOKUP_ACHIEVED && inside) {
        if (code) *code = s;
        return mrid_lookup_bilinear_(cur, nv, nf, j, w, k0, u);
      }
      /* All four cells saturated alike at the same end of the current axis,
       * and f at least as far beyond reach as they are (inside the axis, or
       * beyond its end on their side): the demand lies beyond both columns'
       * reach, whose closest force is at that end, and so is the closest
       * force of any mix of the two columns. */
      if ((inside && s != MRID_LOOKUP_ACHIEVED) || (!inside && k0 == 0 && s == MRID_LOOKUP_BELOW_ACHIEVABLE) ||
          (!inside && k0 == nf - 1 && s == MRID_LOOKUP_ABOVE_ACHIEVABLE)) {
        const mrid_real c = cur[j * nf + k0];
        if (c == cur[j * nf + k1] && c == cur[j1 * nf + k0] && c == cur[j1 * nf + k1] &&
            (c == t->current_a[0] || c == t->current_a[ni - 1])) {
          if (code) *code = s;
          return c;
        }
      }
    }
  }
  /* The forward column at v (exact at the grid currents), inverted as a
   * piecewise-linear F(I): the first crossing, else the closest node. */
  for (n = 0; n < ni; ++n) {
    const mrid_real g = (1 - w) * fwd[n * nv + j] + w * fwd[n * nv + j1] - f;
    const mrid_real gap = g < 0 ? -g : g;
    if (n > 0) {
      if (prev_g == 0) {
        if (code) *code = MRID_LOOKUP_ACHIEVED;
        return t->current_a[n - 1];
      }
      if ((prev_g < 0) != (g < 0) || g == 0) {
        if (code) *code = MRID_LOOKUP_ACHIEVED;
        return t->current_a[n - 1] + (t->current_a[n] - t->current_a[n - 1]) * prev_g / (prev_g - g);
      }
    }
    if (n == 0 || gap < best_gap) {
      best_gap = gap;
      best_i = t->current_a[n];
      best_code = g > 0 ? MRID_LOOKUP_BELOW_ACHIEVABLE : MRID_LOOKUP_ABOVE_ACHIEVABLE;
    }
    prev_g = g;
  }
  if (code) *code = best_code;
  return best_i;
}

static inline mrid_real mrid_lookup_current(const mrid_lookup_tables* t, mrid_real f, mrid_real v, int accelerating) {
  return mrid_lookup_current_code(t, f, v, accelerating, NULL);
}

#endif /* MRID_LOOKUP_H */
