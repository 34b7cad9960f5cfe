#include "synthetic/white_noise.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <random>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/format.h"
#include "io/csv.h"
#include "model/family/varying.h"
#include "synthetic/family_synth.h"

namespace mrid {

namespace fs = std::filesystem;

namespace {

constexpr int kFine = 8;

void check(const WhiteNoiseOptions& o) {
  if (!(o.sample_rate_hz > 0) || !(o.duration_s > 0) || !(o.band_hz > 0) || !(o.rms_mm > 0) ||
      !(o.current_max_a > 0) || !(o.eta_per_s > 0) || !(o.command_a_per_volt > 0) ||
      !(o.dwell_min_s > 0) || !(o.dwell_max_s >= o.dwell_min_s) || o.levels < 2)
    throw Error("white-noise campaign: rates, durations, band, RMS, current, lag and gain must be positive");
  if (o.band_hz >= 0.4 * o.sample_rate_hz)
    throw Error("white-noise campaign: the band must stay below 0.4 × the sample rate");
  if (!(o.fit_until_s > 0 && o.fit_until_s < o.duration_s))
    throw Error("white-noise campaign: the fit window must end inside the record");
}

// Σ sines at 0.1 Hz spacing over the band with random phases, scaled to the
// RMS. Each sine is a phasor rotated sample by sample (re-anchored every
// 1024 samples against round-off): 500 sines × 480 k fine samples of sin/cos
// took 10 s.
void displacement(const WhiteNoiseOptions& o, std::mt19937_64& rng, Eigen::Index n, double dt,
                  Eigen::VectorXd& x, Eigen::VectorXd& v) {
  std::uniform_real_distribution<double> phase(0.0, 2.0 * M_PI);
  x = Eigen::VectorXd::Zero(n);
  v = Eigen::VectorXd::Zero(n);
  int count = 0;
  for (double f = 0.2; f <= o.band_hz + 1e-9; f += 0.1, ++count) {
    const double p = phase(rng), w = 2.0 * M_PI * f;
    const double cr = std::cos(w * dt), sr = std::sin(w * dt);
    double c = 0.0, s = 0.0;
    for (Eigen::Index k = 0; k < n; ++k) {
      if (k % 1024 == 0) {
        c = std::cos(w * static_cast<double>(k) * dt + p);
        s = std::sin(w * static_cast<double>(k) * dt + p);
      } else {
        const double cn = c * cr - s * sr;
        s = s * cr + c * sr;
        c = cn;
      }
      x[k] += s;
      v[k] += w * c;
    }
  }
  // Each unit sine has RMS 1/√2.
  const double scale = o.rms_mm / std::sqrt(0.5 * count);
  x *= scale;
  v *= scale;
}

// Levels held for random dwell times, switching on the coarse sample grid.
Eigen::VectorXd command(const WhiteNoiseOptions& o, std::mt19937_64& rng, Eigen::Index n) {
  std::uniform_real_distribution<double> dwell(o.dwell_min_s, o.dwell_max_s);
  std::uniform_int_distribution<int> level(0, o.levels - 1);
  Eigen::VectorXd i(n);
  Eigen::Index k = 0;
  int current = 0;
  while (k < n) {
    int next = level(rng);
    while (next == current) next = level(rng);
    current = next;
    const auto len = static_cast<Eigen::Index>(std::ceil(dwell(rng) * o.sample_rate_hz));
    const double value = o.current_max_a * current / (o.levels - 1);
    for (Eigen::Index e = std::min(n, k + len); k < e; ++k) i[k] = value;
  }
  return i;
}

}  // namespace

WhiteNoiseRun white_noise_truth(const FamilyModel& truth, const WhiteNoiseOptions& o, std::uint64_t seed) {
  check(o);
  std::mt19937_64 rng(seed);
  const auto n = static_cast<Eigen::Index>(std::llround(o.duration_s * o.sample_rate_hz));
  const Eigen::Index nf = (n - 1) * kFine + 1;
  WhiteNoiseRun r;
  r.t_s = Eigen::VectorXd::LinSpaced(n, 0.0, static_cast<double>(n - 1) / o.sample_rate_hz);
  Eigen::VectorXd xf, vf;
  displacement(o, rng, nf, 1.0 / (kFine * o.sample_rate_hz), xf, vf);
  r.command_a = command(o, rng, n);
  // The recorded command is all anyone knows of the driver's input: linear
  // between its samples on the fine path, as the fitter reads it.
  Eigen::VectorXd cf(nf);
  for (Eigen::Index k = 0; k < nf; ++k) {
    const Eigen::Index c = k / kFine, m = k % kFine;
    cf[k] = m == 0 ? r.command_a[c] : r.command_a[c] + (r.command_a[c + 1] - r.command_a[c]) * m / kFine;
  }
  SamplePath fine{xf.data(), vf.data(), nf, 0, 1.0 / (kFine * o.sample_rate_hz)};
  fine.current_a = cf.data();
  Eigen::VectorXd ff(nf);
  truth.family->simulate_model(truth, o.eta_per_s, fine, ff.data(), nullptr);
  const LaggedCurrent coil = lag_current(cf.data(), nf, fine.dt_s, o.eta_per_s);
  r.x_mm.resize(n);
  r.v_mm_s.resize(n);
  r.coil_a.resize(n);
  r.force_n.resize(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    r.x_mm[k] = xf[k * kFine];
    r.v_mm_s[k] = vf[k * kFine];
    r.coil_a[k] = coil.u[k * kFine];
    r.force_n[k] = ff[k * kFine];
  }
  return r;
}

void write_white_noise_campaign(const FamilyModel& truth, const WhiteNoiseOptions& o,
                                const SynthOptions& noise, const fs::path& dir) {
  const WhiteNoiseRun t = white_noise_truth(truth, o, noise.seed);
  SynthRun run;
  run.t_s = t.t_s;
  run.displacement_mm = t.x_mm;
  run.force_n = t.force_n;
  record_noisy_run(noise, 0, run);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error(dir.string() + ": cannot create folder: " + ec.message());
  write_csv(dir / "white-noise.csv", {"time_s", "C1V", "C2V", "command_v"},
            {t.t_s, run.C1V, run.C2V, t.command_a / o.command_a_per_volt});
  const auto manifest = [&](const std::string& purpose, double t0, double t1) {
    return fmt::format("# {} of a synthetic white-noise test (mrid synth --white-noise; truth.json)\n"
                  "name = \"{}-white-noise\"\n\n[columns]\ndisplacement = \"C1V\"\nforce = \"C2V\"\n"
                  "time = \"time_s\"\ncurrent = \"command_v\"\n\n[calibration]\n"
                  "displacement_mm_per_volt = {:.10g}\nforce_n_per_volt = {:.10g}\ncurrent_a_per_volt = {:.10g}\n\n"
                  "[model]\nfamily = \"{}\"\n\n[[run]]\nfile = \"white-noise.csv\"\nwindow_s = [{:.10g}, {:.10g}]\n",
                       purpose, truth.family->name(), noise.mm_per_volt, noise.newton_per_volt,
                       o.command_a_per_volt, truth.family->name(), t0, t1);
  };
  const std::string fit = manifest("The fit window", 0.0, o.fit_until_s);
  const std::string held = manifest("The held-out window", o.fit_until_s, o.duration_s);
  write_text_atomically(dir / "campaign.toml", [&](std::ostream& out) { out << fit; });
  write_text_atomically(dir / "validate.toml", [&](std::ostream& out) { out << held; });
  const Family& family = *truth.family;
  const nlohmann::ordered_json poly = truth_polynomials_json(truth);
  nlohmann::ordered_json levels = nlohmann::ordered_json::array();
  for (int l = 0; l < o.levels; ++l) {
    const double current = o.current_max_a * l / (o.levels - 1);
    levels.push_back({{"current_a", current}, {"params", named_parameters_json(family, truth.at(current))}});
  }
  const nlohmann::ordered_json doc{
      {"generator", "mrid synthetic white-noise test (synthetic/white_noise.h)"},
      {"model_family", family.name()},
      {"force", family.summary()},
      {"units", "mm, mm/s, N, A, s"},
      {"seed", noise.seed},
      {"sample_rate_hz", o.sample_rate_hz},
      {"duration_s", o.duration_s},
      {"displacement", {{"band_hz", o.band_hz}, {"rms_mm", o.rms_mm}}},
      {"current", {{"max_a", o.current_max_a}, {"levels", o.levels}, {"dwell_s", {o.dwell_min_s, o.dwell_max_s}},
                   {"command_a_per_volt", o.command_a_per_volt}}},
      {"current_lag", {{"eta_per_s", o.eta_per_s}, {"corner_hz", o.eta_per_s / (2.0 * M_PI)}}},
      {"fit_window_s", {0.0, o.fit_until_s}},
      {"held_out_window_s", {o.fit_until_s, o.duration_s}},
      {"truth", poly},
      {"levels", levels}};
  const std::string text = doc.dump(2) + "\n";
  write_text_atomically(dir / "truth.json", [&](std::ostream& out) { out << text; });
}

}  // namespace mrid
