// Kwok et al. (2006): F = c·ẋ + k·x + α·tanh(β·ẋ + δ·sgn(x)) + f0. No state:
// the hysteresis is the shift δ of the tanh between the two halves of the stroke.
#include "model/tanh/tanh.h"

#include <cmath>

#include "model/family/state_space.h"

namespace mrid {

namespace {

struct TanhModel {
  static constexpr int kParams = 6;  // c, k, alpha, beta, delta, f0
  static constexpr int kStates = 0;
  template <class T>
  static void rest(const T*, T*) {}
  template <class T>
  static void step(const T*, T*, const Interval&) {}
  template <class T>
  static T force(const T* p, const T*, double x, double v) {
    using std::tanh;
    const double sx = x > 0 ? 1.0 : (x < 0 ? -1.0 : 0.0);
    return p[0] * v + p[1] * x + p[2] * tanh(p[3] * v + p[4] * sx) + p[5];
  }
};

}  // namespace

const Family& tanh_family() {
  static const StateSpaceFamily<TanhModel> family(
      "tanh", "F = c·ẋ + k·x + α·tanh(β·ẋ + δ·sgn(x)) + f0 (Kwok et al. 2006)",
      "α ≥ 0 and β > 0 (tanh is odd: (α, β, δ) and (−α, −β, −δ) are the same model); "
      "sgn(x) of the centred displacement",
      [] {
        const double inf = INFINITY;
        return std::vector<ParameterSpec>{
            {"c", "N·s/mm", 0.0, inf, 3, false, true, "viscous damping"},
            {"k", "N/mm", -inf, inf, 3, false, true, "stiffness"},
            {"alpha", "N", 0.0, inf, 3, false, true, "hysteretic force amplitude"},
            {"beta", "s/mm", 1e-6, inf, 0, true, true, "inverse velocity scale of the tanh"},
            {"delta", "-", -50.0, 50.0, 0, false, false, "hysteretic shift with sgn(x)"},
            {"f0", "N", -inf, inf, 0, false, false, "force offset"},
        };
      }(),
      [](const Family& f, const SamplePath& path, const double* force, double) {
        double vp = 1e-6;
        for (Eigen::Index k = path.prelude; k < path.size; ++k) vp = std::max(vp, std::abs(path.v_mm_s[k]));
        std::vector<std::vector<double>> grid;
        for (double b : {1.0, 3.0, 10.0, 30.0, 100.0})
          for (double d : {-1.0, -0.3, 0.0, 0.3, 1.0}) grid.push_back({0, 0, 0, b / vp, d, 0});
        return linear_grid_starts(f, path, force, {0, 1, 2, 5}, grid, 4);
      });
  return family;
}

}  // namespace mrid
