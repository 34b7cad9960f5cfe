/* The C99 lookup (mrid_lookup.h) on tables of doubles, compiled as C99 in
 * mrid_lookup_double.c: what the test suite compares with the C++ lookup,
 * and what bench_lookup times. */
#ifndef MRID_LOOKUP_DOUBLE_H
#define MRID_LOOKUP_DOUBLE_H
#define MRID_LOOKUP_REAL double
#include "mrid_lookup.h"

#ifdef __cplusplus
extern "C" {
#endif
double mrid_c99_force(const mrid_lookup_tables* t, double v_mm_s, double current_a, int accelerating);
double mrid_c99_current(const mrid_lookup_tables* t, double force_n, double v_mm_s, int accelerating,
                        unsigned* code);
/* The C compiler's __STDC_VERSION__, so that the test can say it was C99. */
long mrid_c99_stdc_version(void);
#ifdef __cplusplus
}
#endif
#endif
