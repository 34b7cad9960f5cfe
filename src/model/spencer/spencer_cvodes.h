// The Spencer model integrated in time with CVODES (BDF, dense direct solver,
// forward sensitivities of all eight parameters): the reference the family's
// fixed-step integrator is measured and tested against.
#pragma once
#include "model/family/family.h"

namespace mrid {

struct SpencerCvodesOptions {
  double rtol = 1e-8;
  double atol = 1e-10;  // u [mm] and z [-] alike: both are O(1) or smaller
  long max_steps = 100000;  // per sample interval
  bool sensitivities_in_error_test = true;
};

// Tolerances at which CVODES is the reference (the tests and bench_spencer):
// 1e-10 relative is ~1e-7 N on forces of hundreds of N, far below any
// integrator error measured against it. (At 1e-11 the sensitivities' error
// test stalls at the kinks of |ẋ − ẏ| on the stiff random stroke.)
SpencerCvodesOptions spencer_cvodes_reference();

// As Family::simulate for the Spencer family (θ in its order: A, r, alpha,
// c0, c1, k0, k1, f0): ẋ linear between samples, the integration stopped at
// every sample (ẋ has a kink there). Throws mrid::Error on a CVODES failure.
void simulate_spencer_cvodes(const double* theta, const SamplePath& path, double* force,
                             double* jacobian, const SpencerCvodesOptions& options = {});

}  // namespace mrid
