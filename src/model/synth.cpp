#include "model/synth.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <string>

#include "core/error.h"
#include "model/boucwen/cvode.h"

namespace mrid {
namespace {

// SplitMix64 finaliser: turns (seed, run index) into well-separated engine
// seeds, so each run's noise is independent of how many runs precede it.
std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t run_index) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (run_index + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Portable normal deviates: mt19937_64 is fully specified by the standard,
// std::normal_distribution is not.
class NoiseSource {
 public:
  explicit NoiseSource(std::uint64_t seed) : engine_(seed) {}

  // Uniform in (0, 1]: 53 random bits, offset so log() never sees 0.
  double uniform_open0() { return (static_cast<double>(engine_() >> 11) + 1.0) * 0x1.0p-53; }

  // Two independent standard normal deviates (Box–Muller).
  std::pair<double, double> normal_pair() {
    const double radius = std::sqrt(-2.0 * std::log(uniform_open0()));
    const double angle = 2.0 * M_PI * uniform_open0();
    return {radius * std::cos(angle), radius * std::sin(angle)};
  }

 private:
  std::mt19937_64 engine_;
};

void require_positive(double value, const char* what) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    std::ostringstream msg;
    msg << "synthetic campaign: " << what << " must be positive, got " << value;
    throw Error(msg.str());
  }
}

void validate(const SynthOptions& o) {
  require_positive(o.sample_rate_hz, "sample_rate_hz");
  require_positive(o.duration_s, "duration_s");
  require_positive(o.stroke.frequency_hz, "stroke frequency_hz");
  require_positive(o.stroke.amplitude_mm, "stroke amplitude_mm");
  require_positive(o.mm_per_volt, "mm_per_volt");
  require_positive(o.newton_per_volt, "newton_per_volt");
  require_positive(o.truth.n, "truth n");
  require_positive(o.truth.beta + o.truth.gamma, "truth beta + gamma (z must saturate)");
  require_positive(o.noise.adc_range_v, "noise adc_range_v");
  if (o.noise.adc_bits < 2 || o.noise.adc_bits > 32)
    throw Error("synthetic campaign: noise adc_bits must be in 2…32, got " +
                std::to_string(o.noise.adc_bits));
  if (o.currents_a.empty()) throw Error("synthetic campaign: no currents given");
  if (o.truth.alpha_poly.empty() || o.truth.k0_poly.empty())
    throw Error("synthetic campaign: the alpha and k0 polynomials need at least one coefficient");
  if (std::llround(o.duration_s * o.sample_rate_hz) < 2)
    throw Error("synthetic campaign: duration_s × sample_rate_hz gives fewer than 2 samples");
}

// What a signed ADC with 2^bits codes over ±range records for `volts`:
// the nearest code, saturating at the ends like a real converter.
double quantise(double volts, const SynthNoise& noise) {
  const double step = noise.adc_step_v();
  const double half_codes = std::ldexp(1.0, noise.adc_bits - 1);
  const double code = std::clamp(std::round(volts / step), -half_codes, half_codes - 1.0);
  return code * step;
}

struct Kinematics {
  Eigen::VectorXd t, x, v, z;
};


// Displacement and velocity of a RigProfile motion at time t.
struct PathPoint {
  double x, v;
};
PathPoint rig_path(const RigProfile& p, const Stroke& s, double t) {
  const double f = s.frequency_hz, X = s.amplitude_mm;
  // Cycles of motion done by time t (frozen during the pause and at rest).
  const double moving1 = std::clamp(t - p.lead_in_s, 0.0, (p.ramp_up_cycles + p.hold_cycles) / f);
  const double after_pause = std::max(0.0, t - p.hold2_start_s(f));
  const double total_after = (p.hold2_cycles + p.ramp_down_cycles) / f;
  const double moving2 = std::min(after_pause, total_after);
  const double tau = f * (moving1 + moving2);
  const bool moving = (t > p.lead_in_s && t < p.hold_end_s(f)) ||
                      (after_pause > 0.0 && after_pause < total_after);
  // Envelope and its slope per cycle.
  double env = 1.0, denv = 0.0;
  const double down_start = p.ramp_up_cycles + p.hold_cycles + p.hold2_cycles;
  if (tau < p.ramp_up_cycles) {
    env = tau / p.ramp_up_cycles;
    denv = 1.0 / p.ramp_up_cycles;
  } else if (tau >= down_start && p.ramp_down_cycles > 0.0) {
    env = std::max(0.0, 1.0 - (tau - down_start) / p.ramp_down_cycles);
    denv = env > 0.0 ? -1.0 / p.ramp_down_cycles : 0.0;
  }
  const double phase = 2.0 * M_PI * tau;
  const double x = p.offset_mm + env * X * std::sin(phase);
  const double v = moving ? f * X * (denv * std::sin(phase) + env * 2.0 * M_PI * std::cos(phase)) : 0.0;
  return {x, v};
}

// x and v sampled at k/fs, and z from CVODE along the same path.
template <typename Path>
Kinematics sampled_kinematics(const SynthOptions& o, Path path) {
  const auto n = static_cast<Eigen::Index>(std::llround(o.duration_s * o.sample_rate_hz));
  Kinematics k;
  k.t.resize(n);
  k.x.resize(n);
  k.v.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    k.t[i] = static_cast<double>(i) / o.sample_rate_hz;
    const PathPoint p = path(k.t[i]);
    k.x[i] = p.x;
    k.v[i] = p.v;
  }
  k.z = integrate_z_cvode(o.truth.shape(), [&](double t) { return path(t).v; }, k.t, 0.0);
  return k;
}

// The stroke and its hysteretic state, shared by all runs because z depends
// only on the shape parameters, which do not vary with current.
Kinematics stroke_kinematics(const SynthOptions& o) {
  if (o.profile.active())
    return sampled_kinematics(o, [&](double t) { return rig_path(o.profile, o.stroke, t); });
  const double w = 2.0 * M_PI * o.stroke.frequency_hz;
  const double X = o.stroke.amplitude_mm;
  return sampled_kinematics(
      o, [=](double t) { return PathPoint{X * std::sin(w * t), X * w * std::cos(w * t)}; });
}

SynthRun make_run(const SynthOptions& o, const Kinematics& k, std::size_t run_index) {
  SynthRun run;
  run.current_a = o.currents_a[run_index];
  run.truth = o.truth.at(run.current_a);
  run.t_s = k.t;
  run.displacement_mm = k.x;
  run.velocity_mm_s = k.v;
  run.z = k.z;

  const Eigen::Index n = k.t.size();
  run.force_n.resize(n);
  // The LVDT offset is the sensor's, not a preload: the damper's force
  // depends on the displacement from the stroke's centre.
  for (Eigen::Index i = 0; i < n; ++i)
    run.force_n[i] = bouc_wen_force(run.truth, k.x[i] - o.profile.offset_mm, k.v[i], k.z[i]);
  record_noisy_run(o, run_index, run);
  return run;
}

}  // namespace

void record_noisy_run(const SynthOptions& o, std::size_t run_index, SynthRun& run) {
  NoiseSource noise(mix_seed(o.seed, run_index));
  run.hum_phase_rad = 2.0 * M_PI * noise.uniform_open0();
  const double hum_w = 2.0 * M_PI * o.noise.hum_frequency_hz;
  const Eigen::Index n = run.t_s.size();
  run.C1V.resize(n);
  run.C2V.resize(n);
  // A generator that clips its own channels hides that from every fit of the
  // record (a clipped LVDT is a path the model never saw): refuse instead.
  const auto within_range = [&](double volts, const char* channel, double value, const char* unit, double per_volt,
                                  const char* remedy) {
    if (std::abs(volts) <= o.noise.adc_range_v) return;
    throw Error("synthetic record " + std::to_string(run_index) + " (" + std::to_string(run.current_a) +
                " A): the " + channel + " reaches " + std::to_string(value) + " " + unit + " = " +
                std::to_string(volts) + " V, beyond the ADC's ±" + std::to_string(o.noise.adc_range_v) + " V at " +
                std::to_string(per_volt) + " " + unit + "/V; it would be clipped: " + remedy);
  };
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto [lvdt_noise, loadcell_noise] = noise.normal_pair();
    const double x_meas = run.displacement_mm[i] + o.noise.lvdt_sigma_mm * lvdt_noise;
    const double f_meas = run.force_n[i] + o.noise.loadcell_sigma_n * loadcell_noise +
                          o.noise.hum_amplitude_n * std::sin(hum_w * run.t_s[i] + run.hum_phase_rad);
    within_range(x_meas / o.mm_per_volt, "displacement", x_meas, "mm", o.mm_per_volt,
                 "a smaller stroke (--amplitude) or a larger SynthOptions::mm_per_volt");
    within_range(f_meas / o.newton_per_volt, "force", f_meas, "N", o.newton_per_volt,
                 "a smaller stroke or a larger SynthOptions::newton_per_volt");
    run.C1V[i] = quantise(x_meas / o.mm_per_volt, o.noise);
    run.C2V[i] = quantise(f_meas / o.newton_per_volt, o.noise);
  }
}

double polynomial_value(const std::vector<double>& c, double x) {
  double value = 0.0;
  for (auto it = c.rbegin(); it != c.rend(); ++it) value = value * x + *it;
  return value;
}

BoucWenParams SynthTruth::at(double current_a) const {
  BoucWenParams p;
  p.gamma = gamma;
  p.beta = beta;
  p.A = A;
  p.c0 = c0;
  p.k0 = polynomial_value(k0_poly, current_a);
  p.alpha = polynomial_value(alpha_poly, current_a);
  p.f0 = f0;
  p.n = n;
  return p;
}

double SynthNoise::adc_step_v() const { return 2.0 * adc_range_v / std::ldexp(1.0, adc_bits); }

double SynthNoise::force_noise_sigma_n(double newton_per_volt) const {
  const double q = adc_step_v() * newton_per_volt;
  return std::sqrt(loadcell_sigma_n * loadcell_sigma_n +
                   0.5 * hum_amplitude_n * hum_amplitude_n + q * q / 12.0);
}

double SynthNoise::displacement_noise_sigma_mm(double mm_per_volt) const {
  const double q = adc_step_v() * mm_per_volt;
  return std::sqrt(lvdt_sigma_mm * lvdt_sigma_mm + q * q / 12.0);
}

std::vector<SynthRun> generate_synthetic_campaign(const SynthOptions& options) {
  validate(options);
  const Kinematics kinematics = stroke_kinematics(options);
  std::vector<SynthRun> runs;
  runs.reserve(options.currents_a.size());
  for (std::size_t i = 0; i < options.currents_a.size(); ++i)
    runs.push_back(make_run(options, kinematics, i));
  return runs;
}

double hysteretic_force_amplitude(const BoucWenParams& p) {
  return p.alpha * z_saturation(shape_of(p));
}

}  // namespace mrid
