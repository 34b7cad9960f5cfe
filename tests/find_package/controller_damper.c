/* A C controller's use of the installed damper (damper/mrid_damper.h),
 * compiled as strict C99: opens a fit.json, drives the model sample by
 * sample along x = 5·sin(2π·2t) mm at 1 kHz and a current stepping from 0.2
 * to 0.8 A at t = 0.5 s, checks mrid_damper_simulate against the steps, and
 * prints the family, the parameters at 0.5 A and the force at every 100th
 * sample. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "damper/mrid_damper.h"

#define N 1000

int main(int argc, char** argv) {
  static double t[N], x[N], v[N], i[N], stepped[N], simulated[N];
  const double pi = 3.14159265358979323846, dt = 1e-3;
  mrid_damper* d = NULL;
  double values[16], lo = 0, hi = 0, peak = 0, worst = 0;
  int k, n;
  if (argc != 2) return 1;
  if (mrid_damper_open(argv[1], &d) != MRID_DAMPER_OK) {
    fprintf(stderr, "%s\n", mrid_damper_last_error());
    return 2;
  }
  n = mrid_damper_parameter_count(d);
  if (n > 16 || mrid_damper_parameters(d, 0.5, values) != MRID_DAMPER_OK) return 3;
  mrid_damper_current_range(d, &lo, &hi);
  printf("family %s states %d range %.6g %.6g\n", mrid_damper_family(d), mrid_damper_state_count(d), lo, hi);
  for (k = 0; k < n; ++k)
    printf("%s [%s] %.17g\n", mrid_damper_parameter_name(d, k), mrid_damper_parameter_unit(d, k), values[k]);
  for (k = 0; k < N; ++k) {
    t[k] = k * dt;
    x[k] = 5.0 * sin(2 * pi * 2.0 * t[k]);
    v[k] = 5.0 * 2 * pi * 2.0 * cos(2 * pi * 2.0 * t[k]);
    i[k] = t[k] < 0.5 ? 0.2 : 0.8;
  }
  mrid_damper_reset(d, NULL);
  for (k = 0; k < N; ++k)
    if (mrid_damper_step(d, x[k], v[k], i[k], dt, &stepped[k]) != MRID_DAMPER_OK) {
      fprintf(stderr, "%s\n", mrid_damper_last_error());
      return 4;
    }
  if (mrid_damper_step(d, 0.0, 0.0, 0.5, -1.0, &peak) != MRID_DAMPER_ERROR_ARGUMENT) return 5;
  if (mrid_damper_simulate(d, N, t, x, v, i, simulated) != MRID_DAMPER_OK) return 6;
  peak = 0;
  for (k = 0; k < N; ++k) {
    if (fabs(stepped[k]) > peak) peak = fabs(stepped[k]);
    if (fabs(stepped[k] - simulated[k]) > worst) worst = fabs(stepped[k] - simulated[k]);
  }
  if (!(worst <= 1e-9 * peak)) {
    fprintf(stderr, "step and simulate differ by %g of %g N\n", worst, peak);
    return 7;
  }
  for (k = 0; k < N; k += 100) printf("%.17g\n", stepped[k]);
  mrid_damper_close(d);
  return 0;
}
