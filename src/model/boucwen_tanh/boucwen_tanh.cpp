// Bouc-Wen plus a viscous tanh: F = c0·ẋ + k0·x + α·z + c2·tanh(ẋ/v0) + f0,
// z as in the thesis model. The tanh term rounds the force at velocity
// reversal, where the thesis model has a kink a real damper does not show.
#include "model/boucwen_tanh/boucwen_tanh.h"

#include <cmath>

#include "model/boucwen/family.h"
#include "model/family/state_space.h"

namespace mrid {

namespace {

struct BoucWenTanhModel : SaturationZ<BoucWenTanhModel> {
  static constexpr int kParams = 8;  // A, r, c0, k0, alpha, c2, v0, f0
  template <class T>
  static T force(const T* p, const T* s, double x, double v) {
    using std::tanh;
    return p[2] * v + p[3] * x + p[4] * s[0] + p[5] * tanh(v / p[6]) + p[7];
  }
};

double peak_speed(const SamplePath& p) {
  double m = 0.0;
  for (Eigen::Index k = p.prelude; k < p.size; ++k) m = std::max(m, std::abs(p.v_mm_s[k]));
  return std::max(m, 1e-6);
}

}  // namespace

const Family& boucwen_tanh_family() {
  static const StateSpaceFamily<BoucWenTanhModel> family(
      "boucwen-tanh", "F = c0·ẋ + k0·x + α·z + c2·tanh(ẋ/v0) + f0, z as in the thesis model",
      "z saturation fixed to 1 (A = β + γ): α and c2 are force amplitudes in N; v0 > 0 "
      "(tanh is odd, so (c2, v0) and (−c2, −v0) are the same model)",
      [] {
        const double inf = INFINITY;
        auto specs = saturation_shape_specs();
        specs.push_back({"c0", "N·s/mm", 0.0, inf, 3, false, true, "viscous damping"});
        specs.push_back({"k0", "N/mm", -inf, inf, 3, false, true, "stiffness"});
        specs.push_back({"alpha", "N", 0.0, inf, 3, false, true, "hysteretic force amplitude"});
        specs.push_back({"c2", "N", 0.0, inf, 3, false, true, "viscous tanh amplitude"});
        specs.push_back({"v0", "mm/s", 1e-3, inf, 0, true, true, "velocity scale of the tanh"});
        specs.push_back({"f0", "N", -inf, inf, 0, false, false, "force offset"});
        return specs;
      }(),
      [](const Family& f, const SamplePath& path, const double* force, double amplitude) {
        std::vector<std::vector<double>> grid;
        const double vp = peak_speed(path);
        for (std::vector<double> theta : saturation_shape_grid(amplitude, f.parameter_count()))
          for (double v0 : {0.02, 0.1, 0.4}) {
            theta[6] = v0 * vp;
            grid.push_back(theta);
          }
        return linear_grid_starts(f, path, force, {2, 3, 4, 5, 7}, grid, 4);
      });
  return family;
}

}  // namespace mrid
