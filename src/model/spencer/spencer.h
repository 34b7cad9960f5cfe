// Spencer, Dyke, Sain & Carlson (1997) modified Bouc-Wen model as a family:
// F = c1·ẏ + k1·(x − x0), ẏ = (α·z + c0·ẋ + k0·(x − y)) / (c0 + c1), n = 2,
// parameters A, r, alpha, c0, c1, k0, k1, f0 (f0 = −k1·x0). See equations.h.
#pragma once
#include <memory>

#include "model/family/family.h"
#include "model/spencer/spencer_cvodes.h"

namespace mrid {

// How a Spencer family integrates its stiff state equation.
struct SpencerIntegration {
  enum class Method { kSdirk, kCvodes };
  Method method = Method::kSdirk;
  // L-stable 2-stage SDIRK: substeps per sample interval ≥ ⌈rate·dt⌉ (so
  // coarse real-data sampling gets more of them). bench_spencer measured the
  // default against the CVODES reference.
  double substep_rate_hz = 0.0;
  // … and at least travel / substep_mm of them (the default rule), and
  // A·travel / substep_a_travel of them (sharp z transitions; 0 = off): the
  // travel is |Δx|, or to the turn and back where the velocity changes sign.
  double substep_mm = 0.03;
  double substep_a_travel = 0.6;
  // The Jacobian from sensitivities carried in double (default) or from
  // ceres::Jet through the same steps: the same numbers, the first 4× faster.
  bool explicit_sensitivities = true;
  SpencerCvodesOptions cvodes;  // for Method::kCvodes
};

// The registered family (fixed-step SDIRK with automatic differentiation).
const Family& spencer_family();

// The same family with another integrator (bench_spencer, tests).
std::unique_ptr<Family> make_spencer_family(const SpencerIntegration& integration);

}  // namespace mrid
