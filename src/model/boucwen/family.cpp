// The thesis model as a family: F = c0·ẋ + k0·x + α·z + f0, n = 2, in mrid's
// saturation gauge (A, r). `mrid fit --model boucwen` keeps its own fitter
// (fit/run_fit.cpp: exact Riccati sensitivities, thesis mode, free n); the
// family serves validation, tables and model choice.
#include "model/boucwen/family.h"

#include <cmath>

#include "model/boucwen/boucwen.h"
#include "model/family/state_space.h"

namespace mrid {

namespace {

struct BoucWenModel : SaturationZ<BoucWenModel> {
  static constexpr int kParams = 6;  // A, r, c0, k0, alpha, f0
  template <class T>
  static T force(const T* p, const T* s, double x, double v) {
    return p[2] * v + p[3] * x + p[4] * s[0] + p[5];
  }
};

}  // namespace

std::vector<ParameterSpec> saturation_shape_specs() {
  const double inf = INFINITY;
  return {
      {"A", "1/mm", 1e-6, inf, 3, true, true,
       "z's rate of approach to saturation per mm of travel (z saturates at 1)"},
      {"r", "-", -1000.0, 1000.0, 0, false, false, "asymmetry (γ − β)/A; γ = A(1+r)/2, β = A(1−r)/2"},
  };
}

std::vector<std::vector<double>> saturation_shape_grid(double amplitude_mm, int parameters) {
  // A·X from 0.25 (nearly viscous) to 64 (nearly Coulomb), a factor of 2
  // apart, and unloading/loading ratios up to the strongly asymmetric shapes of
  // real dampers (as fit/start_values.cpp for the thesis model).
  std::vector<std::vector<double>> grid;
  const double X = std::max(amplitude_mm, 1e-3);
  for (int i = 0; i < 9; ++i)
    for (double r : {-0.5, 0.5, 1.5, 2.5, 6.0, 15.0}) {
      std::vector<double> theta(static_cast<std::size_t>(parameters), 0.0);
      theta[0] = 0.25 * std::pow(2.0, i) / X;
      theta[1] = r;
      grid.push_back(std::move(theta));
    }
  return grid;
}

const Family& boucwen_family() {
  static const StateSpaceFamily<BoucWenModel> family(
      "boucwen", "F = c0·ẋ + k0·x + α·z + f0 (thesis Bouc-Wen, n = 2)",
      "z saturation fixed to 1 (A = β + γ): α is the hysteretic force amplitude in N",
      [] {
        const double inf = INFINITY;
        auto specs = saturation_shape_specs();
        specs.push_back({"c0", "N·s/mm", 0.0, inf, 3, false, true, "viscous damping"});
        specs.push_back({"k0", "N/mm", -inf, inf, 3, false, true, "stiffness"});
        specs.push_back({"alpha", "N", 0.0, inf, 3, false, true, "hysteretic force amplitude"});
        specs.push_back({"f0", "N", -inf, inf, 0, false, false, "force offset"});
        return specs;
      }(),
      [](const Family& f, const SamplePath& path, const double* force, double amplitude) {
        return linear_grid_starts(f, path, force, {2, 3, 4, 5},
                                  saturation_shape_grid(amplitude, f.parameter_count()), 4);
      });
  return family;
}

}  // namespace mrid
