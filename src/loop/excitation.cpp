#include "loop/excitation.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <map>
#include <numbers>
#include <random>
#include <sstream>
#include <unsupported/Eigen/FFT>

#include "core/error.h"
#include "io/csv.h"
#include "loop/spec_text.h"

namespace mrid {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Below this a random or recorded acceleration is not integrated: its
// displacement would drift without bound, and W_k has fallen to 1/16 there.
constexpr double kIntegrationCutoffHz = 0.1;

std::size_t grid_samples(const ExcitationSpec& spec, double dt_s) {
  if (!(spec.duration_s > 0.0) || !(dt_s > 0.0))
    throw Error("excitation '" + spec.name + "': the duration and the time step must be positive");
  return static_cast<std::size_t>(std::llround(spec.duration_s / dt_s)) + 1;
}

BaseMotion harmonic(const ExcitationSpec& spec, double dt_s, double f_hz) {
  const double Y = harmonic_amplitude_mm(spec, f_hz), w = kTwoPi * f_hz;
  BaseMotion m{dt_s, {}, {}, {}};
  const std::size_t n = grid_samples(spec, dt_s);
  for (auto* v : {&m.y_mm, &m.v_mm_s, &m.a_mm_s2}) v->reserve(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt_s;
    m.y_mm.push_back(Y * std::sin(w * t));
    m.v_mm_s.push_back(Y * w * std::cos(w * t));
    m.a_mm_s2.push_back(-Y * w * w * std::sin(w * t));
  }
  return m;
}

// y = H/2·(1 − cos(π τ)) for τ = (t − at)/rise in [0, 1]: a step whose
// velocity stays finite (a jump would give the damper an infinite ṡ).
BaseMotion step(const ExcitationSpec& spec, double dt_s) {
  if (!(spec.rise_s > 0.0)) throw Error("excitation '" + spec.name + "': the step's rise time must be positive");
  BaseMotion m{dt_s, {}, {}, {}};
  const std::size_t n = grid_samples(spec, dt_s);
  for (auto* v : {&m.y_mm, &m.v_mm_s, &m.a_mm_s2}) v->reserve(n);
  const double H = spec.step_mm, r = spec.rise_s, w = std::numbers::pi / r;
  for (std::size_t k = 0; k < n; ++k) {
    const double tau = static_cast<double>(k) * dt_s - spec.step_at_s;
    const bool rising = tau > 0.0 && tau < r;
    m.y_mm.push_back(tau <= 0.0 ? 0.0 : tau >= r ? H : 0.5 * H * (1.0 - std::cos(w * tau)));
    m.v_mm_s.push_back(rising ? 0.5 * H * w * std::sin(w * tau) : 0.0);
    m.a_mm_s2.push_back(rising ? 0.5 * H * w * w * std::cos(w * tau) : 0.0);
  }
  return m;
}

// The motion of a periodic acceleration given by its half spectrum
// (bins k/T, mm/s²), integrated bin by bin: exact derivatives of one
// another, as a periodic signal has them.
BaseMotion from_spectrum(std::vector<std::complex<double>> accel, std::size_t n, double dt_s) {
  const double T = static_cast<double>(n) * dt_s;
  std::vector<std::complex<double>> vel(accel.size()), disp(accel.size());
  for (std::size_t k = 0; k < accel.size(); ++k) {
    const double f = static_cast<double>(k) / T;
    if (f < kIntegrationCutoffHz) accel[k] = 0.0;
    const std::complex<double> iw(0.0, kTwoPi * f);
    vel[k] = f > 0.0 ? accel[k] / iw : 0.0;
    disp[k] = f > 0.0 ? vel[k] / iw : 0.0;
  }
  Eigen::FFT<double> fft;
  fft.SetFlag(Eigen::FFT<double>::HalfSpectrum);
  BaseMotion m{dt_s, {}, {}, {}};
  fft.inv(m.a_mm_s2, accel, static_cast<Eigen::Index>(n));
  fft.inv(m.v_mm_s, vel, static_cast<Eigen::Index>(n));
  fft.inv(m.y_mm, disp, static_cast<Eigen::Index>(n));
  return m;
}

double psd_at(const ExcitationSpec& spec, double f) {
  const auto& F = spec.psd_frequency_hz;
  const auto& S = spec.psd_m2_s4_hz;
  if (F.empty() || f < F.front() || f > F.back()) return 0.0;
  if (F.size() == 1) return S[0];
  const std::size_t i = std::min<std::size_t>(
      static_cast<std::size_t>(std::upper_bound(F.begin(), F.end(), f) - F.begin()), F.size() - 1);
  const double u = std::log(f / F[i - 1]) / std::log(F[i] / F[i - 1]);
  return std::exp(std::log(S[i - 1]) + u * (std::log(S[i]) - std::log(S[i - 1])));
}

void check_psd(const ExcitationSpec& spec) {
  const auto& F = spec.psd_frequency_hz;
  const auto& S = spec.psd_m2_s4_hz;
  if (F.empty() || F.size() != S.size())
    throw Error("excitation '" + spec.name + "': the PSD needs frequency:level points (psd=F1:S1;F2:S2…)");
  for (std::size_t i = 0; i < F.size(); ++i) {
    if (!(F[i] > 0.0) || !(S[i] > 0.0))
      throw Error("excitation '" + spec.name + "': PSD frequencies and levels must be positive");
    if (i && !(F[i] > F[i - 1]))
      throw Error("excitation '" + spec.name + "': PSD frequencies must increase");
  }
}

// Gaussian: each bin's cosine and sine amplitudes drawn N(0, S(f)·Δf), so
// the acceleration's variance is ∫S df (one-sided PSD) in expectation.
BaseMotion random(const ExcitationSpec& spec, double dt_s) {
  check_psd(spec);
  const std::size_t n = grid_samples(spec, dt_s) - 1;
  const double T = static_cast<double>(n) * dt_s, df = 1.0 / T;
  std::mt19937_64 rng(spec.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<std::complex<double>> accel(n / 2 + 1);
  for (std::size_t k = 1; k < accel.size(); ++k) {
    const double sd = 1000.0 * std::sqrt(psd_at(spec, static_cast<double>(k) * df) * df);  // mm/s²
    const double a = sd * normal(rng), b = sd * normal(rng);
    // x[j] = (1/n) Σ X_k e^{2πi jk/n}: a cosine of amplitude a is X_k = a·n/2.
    accel[k] = 0.5 * static_cast<double>(n) * std::complex<double>(a, -b);
  }
  BaseMotion m = from_spectrum(std::move(accel), n, dt_s);
  m.y_mm.push_back(m.y_mm.front());  // the periodic signal's first sample again, at t = T
  m.v_mm_s.push_back(m.v_mm_s.front());
  m.a_mm_s2.push_back(m.a_mm_s2.front());
  return m;
}

// The record's acceleration, linear between its samples, on the grid over
// its length; integrated as one period of a periodic signal.
BaseMotion record(const ExcitationSpec& spec, double dt_s) {
  const CsvTable table = read_csv(spec.file, CsvReadOptions{{spec.time_column, spec.value_column}, {}, {}});
  const Eigen::VectorXd& t = table.column(spec.time_column, spec.file);
  const Eigen::VectorXd& a = table.column(spec.value_column, spec.file);
  if (t.size() < 2) throw Error(spec.file.string() + ": the record needs at least two samples");
  for (Eigen::Index k = 1; k < t.size(); ++k)
    if (!(t[k] > t[k - 1]))
      throw Error(spec.file.string() + ":" + std::to_string(table.row_lines[static_cast<std::size_t>(k)]) +
                  ": column '" + spec.time_column + "' must increase from row to row");
  const double length = t[t.size() - 1] - t[0];
  const std::size_t n = static_cast<std::size_t>(std::floor(length / dt_s));
  if (n < 4) throw Error(spec.file.string() + ": the record is shorter than four time steps");
  std::vector<double> samples(n);
  Eigen::Index j = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double tk = t[0] + static_cast<double>(k) * dt_s;
    while (j + 2 < t.size() && t[j + 1] < tk) ++j;
    const double u = std::clamp((tk - t[j]) / (t[j + 1] - t[j]), 0.0, 1.0);
    samples[k] = 1000.0 * ((1.0 - u) * a[j] + u * a[j + 1]);  // m/s² → mm/s²
  }
  Eigen::FFT<double> fft;
  fft.SetFlag(Eigen::FFT<double>::HalfSpectrum);
  std::vector<std::complex<double>> spectrum;
  fft.fwd(spectrum, samples);
  BaseMotion m = from_spectrum(std::move(spectrum), n, dt_s);
  return m;
}

}  // namespace

double harmonic_amplitude_mm(const ExcitationSpec& spec, double f_hz) {
  if (!(f_hz > 0.0)) throw Error("excitation '" + spec.name + "': the frequency must be positive");
  if (spec.amplitude_mm > 0.0) return spec.amplitude_mm;
  if (!(spec.accel_g > 0.0))
    throw Error("excitation '" + spec.name + "': give a displacement amplitude (mm=) or an acceleration (g=)");
  const double w = kTwoPi * f_hz;
  return spec.accel_g * kStandardGravity / (w * w);
}

ExcitationSpec with_default_timing(ExcitationSpec spec) {
  const auto set = [&](double duration, double settle) {
    if (!(spec.duration_s > 0.0)) spec.duration_s = duration;
    if (spec.settle_s < 0.0) spec.settle_s = settle;
  };
  switch (spec.kind) {
    case ExcitationKind::harmonic: set(8.0, 3.0); break;
    case ExcitationKind::step: set(4.0, 0.5); break;
    case ExcitationKind::random: set(60.0, 2.0); break;
    case ExcitationKind::record: set(0.0, 2.0); break;
    case ExcitationKind::sweep: set(6.0, 3.0); break;
  }
  if (spec.kind != ExcitationKind::record && !(spec.settle_s < spec.duration_s))
    throw Error("excitation '" + spec.name + "': the settling time must be shorter than the duration");
  return spec;
}

std::vector<double> sweep_frequencies(const ExcitationSpec& spec) {
  if (!(spec.sweep_f0_hz > 0.0) || !(spec.sweep_f1_hz > spec.sweep_f0_hz) || spec.sweep_points < 2)
    throw Error("excitation '" + spec.name + "': a sweep needs 0 < f0 < f1 and at least 2 points");
  std::vector<double> f;
  const double r = std::log(spec.sweep_f1_hz / spec.sweep_f0_hz) / (spec.sweep_points - 1);
  for (int k = 0; k < spec.sweep_points; ++k) f.push_back(spec.sweep_f0_hz * std::exp(r * k));
  return f;
}

BaseMotion base_motion(const ExcitationSpec& spec, double dt_s, double f_hz) {
  switch (spec.kind) {
    case ExcitationKind::harmonic:
    case ExcitationKind::sweep: return harmonic(spec, dt_s, f_hz);
    case ExcitationKind::step: return step(spec, dt_s);
    case ExcitationKind::random: return random(spec, dt_s);
    case ExcitationKind::record: return record(spec, dt_s);
  }
  throw Error("excitation '" + spec.name + "': unknown kind");
}

BaseMotion base_motion(const ExcitationSpec& spec, double dt_s) { return base_motion(spec, dt_s, spec.frequency_hz); }

namespace {

std::map<std::string, std::string> key_values(const std::string& text, const std::string& body) {
  return loop_spec::options("excitation", text, body);
}

double number_of(const std::string& text, const std::string& key, const std::string& value) {
  return loop_spec::number("excitation", text, key, value);
}

// "1:0.01;20:0.01" → frequencies and levels.
void parse_psd(ExcitationSpec& spec, const std::string& text, const std::string& value) {
  std::stringstream in(value);
  std::string point;
  while (std::getline(in, point, ';')) {
    const std::size_t colon = point.find(':');
    if (colon == std::string::npos) throw Error("excitation '" + text + "': PSD point '" + point + "' is not F:S");
    spec.psd_frequency_hz.push_back(number_of(text, "psd", point.substr(0, colon)));
    spec.psd_m2_s4_hz.push_back(number_of(text, "psd", point.substr(colon + 1)));
  }
}

}  // namespace

ExcitationSpec parse_excitation(const std::string& text) {
  const std::size_t colon = text.find(':');
  const std::string kind = text.substr(0, colon);
  const std::map<std::string, std::string> kv =
      key_values(text, colon == std::string::npos ? std::string() : text.substr(colon + 1));
  ExcitationSpec s;
  s.name = text;
  const std::map<std::string, ExcitationKind> kinds{{"harmonic", ExcitationKind::harmonic},
                                                    {"step", ExcitationKind::step},
                                                    {"random", ExcitationKind::random},
                                                    {"record", ExcitationKind::record},
                                                    {"sweep", ExcitationKind::sweep}};
  const auto k = kinds.find(kind);
  if (k == kinds.end())
    throw Error("excitation '" + text + "': unknown kind '" + kind + "' (harmonic, step, random, record, sweep)");
  s.kind = k->second;
  for (const auto& [key, value] : kv) {
    const auto num = [&] { return number_of(text, key, value); };
    if (key == "f") s.frequency_hz = num();
    else if (key == "mm" && s.kind == ExcitationKind::step) s.step_mm = num();
    else if (key == "mm") s.amplitude_mm = num();
    else if (key == "g") s.accel_g = num();
    else if (key == "at") s.step_at_s = num();
    else if (key == "rise") s.rise_s = num();
    else if (key == "psd") parse_psd(s, text, value);
    else if (key == "seed") s.seed = static_cast<unsigned long long>(num());
    else if (key == "file") s.file = value;
    else if (key == "time") s.time_column = value;
    else if (key == "column") s.value_column = value;
    else if (key == "f0") s.sweep_f0_hz = num();
    else if (key == "f1") s.sweep_f1_hz = num();
    else if (key == "points") s.sweep_points = static_cast<int>(num());
    else if (key == "duration") s.duration_s = num();
    else if (key == "settle") s.settle_s = num();
    else
      throw Error("excitation '" + text + "': unknown key '" + key +
                  "' (f, mm, g, at, rise, psd, seed, file, time, column, f0, f1, points, duration, settle)");
  }
  if (s.kind == ExcitationKind::record && s.file.empty())
    throw Error("excitation '" + text + "': a record needs file=CSV");
  return s;
}

std::vector<ExcitationSpec> default_excitations() {
  ExcitationSpec h4;
  h4.name = "harmonic 4 Hz";
  h4.frequency_hz = 4.0;
  ExcitationSpec h5 = h4;
  h5.name = "harmonic 5 Hz";
  h5.frequency_hz = 5.0;
  ExcitationSpec st;
  st.name = "step 50 mm";
  st.kind = ExcitationKind::step;
  return {h4, h5, st};
}

}  // namespace mrid
