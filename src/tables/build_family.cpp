// Grids of any model family: forward cells from the steady loop of the model
// at each grid current (the family's closed form where it has one, else the
// ideal stroke simulated until it repeats itself),
// inverse cells from the forward grid, linear in I between grid currents —
// the interpolation a controller applies to the forward grid.
#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/parallel.h"
#include "tables/tables.h"

namespace mrid {

namespace {

// A stroke cycle x = X·sin φ sampled at phases 0 … 2π: uniform steps plus
// each grid velocity's phase on both branches, so forward cells are read
// exactly where they are, not interpolated.
struct CyclePath {
  std::vector<double> x, v;
  std::vector<std::size_t> accel_index, decel_index;  // per grid velocity
  double dt_s = 0.0;  // largest step (the path's steps vary slightly)
  std::vector<double> phase;
};

CyclePath cycle_path(const Stroke& stroke, const std::vector<double>& velocities, int steps) {
  const double peak = stroke.peak_velocity_mm_s();
  std::vector<double> phases;
  for (int k = 0; k <= steps; ++k) phases.push_back(2 * M_PI * k / steps);
  std::vector<double> accel, decel;
  CyclePath c;
  for (double v : velocities) {
    const double u = std::clamp(v / peak, -1.0, 1.0);
    // v = X·ω·cos φ: decelerating (ẍ ≤ 0) for φ ∈ [0, π], accelerating beyond.
    decel.push_back(std::acos(u));
    accel.push_back(2 * M_PI - std::acos(u));
  }
  phases.insert(phases.end(), accel.begin(), accel.end());
  phases.insert(phases.end(), decel.begin(), decel.end());
  std::sort(phases.begin(), phases.end());
  phases.erase(std::unique(phases.begin(), phases.end()), phases.end());
  const auto index_of = [&](double p) {
    return static_cast<std::size_t>(std::lower_bound(phases.begin(), phases.end(), p) - phases.begin());
  };
  for (std::size_t j = 0; j < velocities.size(); ++j) {
    c.accel_index.push_back(index_of(accel[j]));
    c.decel_index.push_back(index_of(decel[j]));
  }
  const double w = 2 * M_PI * stroke.frequency_hz;
  for (double p : phases) {
    c.x.push_back(stroke.amplitude_mm * std::sin(p));
    c.v.push_back(stroke.amplitude_mm * w * std::cos(p));
  }
  c.phase = phases;
  return c;
}

// Forces over the last of `cycles` repetitions of the cycle from the rest state.
Eigen::VectorXd cycle_forces(const Family& family, const std::vector<double>& theta,
                             const CyclePath& c, const Stroke& stroke, int cycles, int outputs) {
  const std::size_t m = c.x.size() - 1;  // the phase 2π is the next cycle's 0
  const double w = 2 * M_PI * stroke.frequency_hz;
  std::vector<double> x, v, t;
  const std::size_t total = static_cast<std::size_t>(cycles) * m + 1;
  x.reserve(total);
  v.reserve(total);
  t.reserve(total);
  for (int k = 0; k < cycles; ++k)
    for (std::size_t i = 0; i < m; ++i) {
      x.push_back(c.x[i]);
      v.push_back(c.v[i]);
      t.push_back((2 * M_PI * k + c.phase[i]) / w);
    }
  x.push_back(c.x[0]);  // φ = 2π is φ = 0 (sin 2π is −2.4e-16 in doubles: sgn(x) would flip)
  v.push_back(c.v[0]);
  t.push_back(2 * M_PI * cycles / w);
  SamplePath p{x.data(), v.data(), static_cast<Eigen::Index>(x.size()),
               static_cast<Eigen::Index>((cycles - outputs) * m), 0.0, t.data()};
  Eigen::VectorXd f(p.outputs());
  family.simulate(theta.data(), p, f.data(), nullptr);
  return f;
}

// The steady loop's forces at the cycle's phases: more cycles until two
// successive ones agree to 1e-9 of the force. The first cycle carries the
// transient from rest; at realistic parameters Spencer's stiff internal state
// repeats itself from the second on (on the real sine campaign's fit cycles
// 2 and 3 differ by 4e-12 N), so 3 cycles mostly settle — 8 took 470 of the
// tables' 490 ms. Slower models (a long internal time constant (c0 + c1)/k0)
// go on to more.
Eigen::VectorXd steady_cycle_force(const Family& family, const std::vector<double>& theta,
                                   const CyclePath& c, const Stroke& stroke, bool& settled) {
  const auto m = static_cast<Eigen::Index>(c.x.size() - 1);
  Eigen::VectorXd f;
  for (int cycles : {3, 8, 32, 128, 512}) {
    f = cycle_forces(family, theta, c, stroke, cycles, 2);
    const double change = (f.segment(m, m + 1) - f.head(m + 1)).cwiseAbs().maxCoeff();
    settled = std::isfinite(change) && change <= 1e-9 * std::max(1.0, f.cwiseAbs().maxCoeff());
    if (settled) break;
  }
  return f.tail(m + 1);
}

void check_family_model(const FamilyModel& m, const Stroke& stroke) {
  for (const auto& c : m.coefficients)
    for (double v : c)
      if (!std::isfinite(v)) throw Error("build_tables: the model has a non-finite polynomial coefficient");
  if (!(stroke.frequency_hz > 0) || !(stroke.amplitude_mm > 0))
    throw Error("build_tables: the stroke needs a positive frequency and amplitude (got " +
                std::to_string(stroke.frequency_hz) + " Hz, " + std::to_string(stroke.amplitude_mm) + " mm)");
}

// Forward cells from the simulated steady loop at each grid current.
void simulate_forward(const FamilyModel& model, const Stroke& stroke, const TableOptions& options,
                      const std::vector<std::vector<double>>& thetas, TableSet& t) {
  const CyclePath c = cycle_path(stroke, t.velocity_mm_s, options.steps_per_cycle);
  const std::size_t ni = thetas.size(), nv = t.velocity_mm_s.size();
  std::vector<char> settled(ni, 1);
  parallel_for(ni, thread_count(0, ni), [&](std::size_t i) {
    bool ok = false;
    const Eigen::VectorXd f = steady_cycle_force(*model.family, thetas[i], c, stroke, ok);
    settled[i] = ok;
    for (std::size_t j = 0; j < nv; ++j) {
      t.force_accel_n.values[i * nv + j] = f[static_cast<Eigen::Index>(c.accel_index[j])];
      t.force_decel_n.values[i * nv + j] = f[static_cast<Eigen::Index>(c.decel_index[j])];
    }
  });
  for (std::size_t i = 0; i < ni; ++i)
    if (!settled[i]) {
      t.warnings.push_back("the model's loop at " + std::to_string(t.current_a[i]) +
                           " A did not settle within 512 cycles: its cells are the last cycle's");
      break;
    }
}

}  // namespace

Eigen::VectorXd family_steady_loop(const Family& family, const std::vector<double>& theta, const Stroke& stroke,
                                   int samples_per_cycle, bool* settled) {
  bool ok = false;
  const Eigen::VectorXd f = steady_cycle_force(family, theta, cycle_path(stroke, {}, samples_per_cycle), stroke, ok);
  if (settled) *settled = ok;
  return f.head(samples_per_cycle);  // the last phase, 2π, is the first again
}

TableSet build_tables(const FamilyModel& model, const Stroke& stroke, const TableOptions& options) {
  check_family_model(model, stroke);
  TableSet t = model_table_axes(stroke, options);
  const std::size_t ni = t.current_a.size(), nv = t.velocity_mm_s.size();
  t.force_accel_n = {ni, nv, std::vector<double>(ni * nv)};
  t.force_decel_n = t.force_accel_n;
  t.force_accel_flags = {ni, nv, std::vector<std::uint8_t>(ni * nv, kForwardExact)};
  const double peak = stroke.peak_velocity_mm_s();
  for (std::size_t j = 0; j < nv; ++j)
    if (std::abs(t.velocity_mm_s[j]) > peak)
      for (std::size_t i = 0; i < ni; ++i) t.force_accel_flags.values[i * nv + j] = kBeyondPeakVelocity;
  t.force_decel_flags = t.force_accel_flags;
  std::vector<std::vector<double>> thetas;
  thetas.reserve(ni);
  for (double I : t.current_a) thetas.push_back(model.at(I));
  if (!model.family->exact_steady_branches(thetas, stroke, t.velocity_mm_s, t.force_accel_n.values,
                                           t.force_decel_n.values))
    simulate_forward(model, stroke, options, thetas, t);
  apply_forward_force_axis(t, options);
  fill_inverse_from_forward(t, t.force_accel_n, t.current_accel_a, t.current_accel_saturation);
  fill_inverse_from_forward(t, t.force_decel_n, t.current_decel_a, t.current_decel_saturation);
  return t;
}

}  // namespace mrid
