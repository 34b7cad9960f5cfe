// A C++ simulation using the installed damper (damper/damper.h): the same
// signal as controller_damper.c, simulated in one call; prints the force at
// every 100th sample.
#include <cmath>
#include <cstdio>

#include "damper/damper.h"

int main(int argc, char** argv) {
  if (argc != 2) return 1;
  mrid::Damper d = mrid::Damper::load(argv[1]);
  const int n = 1000;
  Eigen::VectorXd t(n), x(n), v(n), i(n);
  for (int k = 0; k < n; ++k) {
    t[k] = k * 1e-3;
    x[k] = 5.0 * std::sin(2 * M_PI * 2.0 * t[k]);
    v[k] = 5.0 * 2 * M_PI * 2.0 * std::cos(2 * M_PI * 2.0 * t[k]);
    i[k] = t[k] < 0.5 ? 0.2 : 0.8;
  }
  const mrid::Damper::Simulation s = d.simulate(t, x, v, i);
  for (int k = 0; k < n; k += 100) std::printf("%.17g\n", s.force_n[k]);
  return 0;
}
