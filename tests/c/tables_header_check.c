/* A controller's use of the generated tables: mrid_tables.h (float arrays)
 * with mrid_lookup.h, compiled by tests/test_tables_lookup_c.cpp as strict
 * C99. Reads "v I F accelerating" per line, prints "force current". */
#include <stdio.h>

#include "mrid_tables.h"
#include "mrid_lookup.h"

static const mrid_lookup_tables T = MRID_LOOKUP_TABLES_FROM_HEADER;

int main(void) {
  double v, i, f, acc;
  while (scanf("%lf %lf %lf %lf", &v, &i, &f, &acc) == 4)
    printf("%.9g %.9g\n", (double)mrid_lookup_force(&T, (float)v, (float)i, acc != 0),
           (double)mrid_lookup_current(&T, (float)f, (float)v, acc != 0));
  return 0;
}
