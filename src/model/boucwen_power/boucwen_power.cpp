// Bouc-Wen plus a viscous tanh with a shear-thinning viscous term:
// F = c0·ẋ·((ẋ² + v0²)/v_ref²)^((m−1)/2) + k0·x + α·z + c2·tanh(ẋ/v0) + f0,
// v_ref = 100 mm/s, z as in the thesis model.
//
// Why: an MR fluid past yield thins with shear rate (Herschel-Bulkley), so a
// real damper's force grows less than linearly with speed. Fitted on the
// real strokes of fixtures/real, boucwen-tanh's linear c0 took the slope of
// the slow strokes (c0 ≈ 11 N·s/mm at 1 A up to 39 mm/s, 3 at up to
// 123 mm/s) and predicted the fast stroke 21 % of peak off; fitted to two
// strokes at a time, this family's m is 0.32, 0.58 and 0.67 (0.65 on all
// three). c0 is the viscous force over ẋ at 100 mm/s (its tangent slope
// there is about m·c0). Below v0 the term is linear, so the force
// stays smooth through reversal; m = 1 is boucwen-tanh, the family it
// extends (its fit is a start point, so this family fits at least as well).
#include "model/boucwen_power/boucwen_power.h"

#include <cmath>

#include "model/boucwen/family.h"
#include "model/boucwen_tanh/boucwen_tanh.h"
#include "model/family/state_space.h"

namespace mrid {

namespace {

struct BoucWenPowerModel : SaturationZ<BoucWenPowerModel> {
  static constexpr int kParams = 9;  // A, r, c0, m, k0, alpha, c2, v0, f0
  static constexpr double kReferenceSpeed = 100.0;  // mm/s: c0 is the force / ẋ there
  template <class T>
  static T force(const T* p, const T* s, double x, double v) {
    using std::pow;
    using std::tanh;
    const T speed2 = (T(v * v) + p[7] * p[7]) * (1.0 / (kReferenceSpeed * kReferenceSpeed));
    const T viscous = p[2] * v * pow(speed2, T(0.5) * (p[3] - T(1.0)));
    return viscous + p[4] * x + p[5] * s[0] + p[6] * tanh(v / p[7]) + p[8];
  }
};

}  // namespace

const Family& boucwen_power_family() {
  static const StateSpaceFamily<BoucWenPowerModel> family(
      "boucwen-power",
      "F = c0·ẋ·((ẋ² + v0²)/(100 mm/s)²)^((m−1)/2) + k0·x + α·z + c2·tanh(ẋ/v0) + f0, z as in "
      "the thesis model",
      "as boucwen-tanh (z saturation fixed to 1, v0 > 0); m is shared by every current. Where "
      "the strokes stay below v0 or span a narrow speed range, m and c0 trade against each "
      "other (the correlation matrix shows it) and m = 1 (boucwen-tanh) is as good",
      [] {
        auto specs = boucwen_tanh_family().parameters();
        specs[2].description = "viscous damping: the viscous force / ẋ at 100 mm/s (tangent slope ≈ m·c0)";
        specs.insert(specs.begin() + 3,
                     ParameterSpec{"m", "-", 0.05, 3.0, 0, false, true,
                                   "power of the viscous term in the speed (1: linear, < 1: shear thinning)"});
        return specs;
      }(),
      [](const Family& f, const SamplePath& path, const double* force, double amplitude) {
        // m = 1 comes from the nested boucwen-tanh fit; the grid adds the
        // shear-thinning side at the tanh family's own start points.
        std::vector<std::vector<double>> starts;
        for (const std::vector<double>& t : boucwen_tanh_family().start_candidates(path, force, amplitude))
          starts.push_back({t[0], t[1], t[2], 0.6, t[3], t[4], t[5], t[6], t[7]});
        return linear_grid_starts(f, path, force, {2, 4, 5, 6, 8}, starts, 2);
      },
      {&boucwen_tanh_family(), [](const std::vector<double>& t) {
         return std::vector<double>{t[0], t[1], t[2], 1.0, t[3], t[4], t[5], t[6], t[7]};
       }});
  return family;
}

}  // namespace mrid
