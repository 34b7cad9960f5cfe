/* Built with -std=c99 -Wall -Wextra -Werror -pedantic (src/CMakeLists.txt):
 * mrid_lookup.h must stay plain C99 without a warning. */
#include "mrid_lookup_double.h"

double mrid_c99_force(const mrid_lookup_tables* t, double v_mm_s, double current_a, int accelerating) {
  return mrid_lookup_force(t, v_mm_s, current_a, accelerating);
}

double mrid_c99_current(const mrid_lookup_tables* t, double force_n, double v_mm_s, int accelerating,
                        unsigned* code) {
  return mrid_lookup_current_code(t, force_n, v_mm_s, accelerating, code);
}

long mrid_c99_stdc_version(void) { return __STDC_VERSION__; }
