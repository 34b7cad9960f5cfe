#include "synthetic/family_synth.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "io/campaign.h"
#include "io/mat.h"
#include "model/spencer/spencer_cvodes.h"

namespace mrid {

namespace fs = std::filesystem;

FamilyModel default_family_truth(const Family& family) {
  FamilyModel m;
  m.family = &family;
  const std::string& name = family.name();
  if (name == "boucwen") {
    // The seed's shape (γ 2.0915, β −0.4165, A 31.7313) in the saturation
    // gauge: z_sat = √(A/(β+γ)) = 4.352, A' = A/z_sat, α' = α·z_sat.
    const SynthTruth t;
    const double zs = z_saturation(t.shape());
    std::vector<double> alpha = t.alpha_poly;
    for (double& c : alpha) c *= zs;
    m.coefficients = {{std::log(t.A / zs)}, {(t.gamma - t.beta) / (t.gamma + t.beta)}, {t.c0},
                      t.k0_poly, alpha, {t.f0}};
  } else if (name == "boucwen-tanh") {
    m.coefficients = {{std::log(7.3), -0.1}, {1.5}, {1.6, 0.3}, {1.9, -1.4, 0.16}, {150.0, 60.0, 15.0},
                      {40.0, 30.0}, {std::log(8.0)}, {-29.5}};
  } else if (name == "boucwen-power") {
    // boucwen-tanh's truth with a shear-thinning viscous term (m = 0.6: the
    // real damper of fixtures/real gives 0.32–0.67), c0 the viscous force / ẋ
    // at 100 mm/s.
    m.coefficients = {{std::log(7.3), -0.1}, {1.5}, {1.6, 0.3}, {0.6}, {1.9, -1.4, 0.16}, {150.0, 60.0, 15.0},
                      {40.0, 30.0}, {std::log(8.0)}, {-29.5}};
  } else if (name == "tanh") {
    m.coefficients = {{2.26, 0.1}, {1.49, -1.28, 0.3}, {197.0, 37.0, 23.0}, {std::log(0.075)}, {1.65}, {-29.5}};
  } else if (name == "spencer") {
    // Spencer et al. 1997 (α, c0, c1 linear in the command) in mm, with a
    // wider z transition (A 5 /mm) so the 4 mm stroke resolves it.
    m.coefficients = {{std::log(5.0)}, {0.0}, {220.0, 280.0}, {2.1, 0.4}, {20.0, 8.0}, {4.69}, {0.5}, {-30.0}};
  } else {
    throw Error("no synthetic truth for model family '" + name + "'");
  }
  for (const ParameterSpec& p : family.parameters()) m.log_link.push_back(p.log_link);
  return m;
}

Eigen::VectorXd family_truth_force(const FamilyModel& truth, double current_a, const SynthOptions& o) {
  constexpr int kFine = 8;
  const auto n = static_cast<Eigen::Index>(std::llround(o.duration_s * o.sample_rate_hz));
  const Eigen::Index nf = (n - 1) * kFine + 1;
  const double w = 2 * M_PI * o.stroke.frequency_hz, X = o.stroke.amplitude_mm;
  Eigen::VectorXd x(nf), v(nf);
  for (Eigen::Index k = 0; k < nf; ++k) {
    const double t = static_cast<double>(k) / (kFine * o.sample_rate_hz);
    x[k] = X * std::sin(w * t);
    v[k] = X * w * std::cos(w * t);
  }
  const SamplePath path{x.data(), v.data(), nf, 0, 1.0 / (kFine * o.sample_rate_hz)};
  const std::vector<double> theta = truth.at(current_a);
  Eigen::VectorXd fine(nf);
  if (truth.family->name() == "spencer") {
    SpencerCvodesOptions tight = spencer_cvodes_reference();
    simulate_spencer_cvodes(theta.data(), path, fine.data(), nullptr, tight);
  } else {
    truth.family->simulate(theta.data(), path, fine.data(), nullptr);
  }
  Eigen::VectorXd f(n);
  for (Eigen::Index k = 0; k < n; ++k) f[k] = fine[k * kFine];
  return f;
}

nlohmann::ordered_json truth_polynomials_json(const FamilyModel& truth) {
  nlohmann::ordered_json poly = nlohmann::ordered_json::object();
  for (std::size_t j = 0; j < truth.coefficients.size(); ++j)
    poly[truth.family->parameters()[j].name] = {{"coefficients", truth.coefficients[j]},
                                                {"link", truth.log_link[j] ? "log" : "identity"}};
  return poly;
}

nlohmann::ordered_json named_parameters_json(const Family& family, const std::vector<double>& theta) {
  nlohmann::ordered_json params = nlohmann::ordered_json::object();
  for (std::size_t j = 0; j < theta.size(); ++j) params[family.parameters()[j].name] = theta[j];
  return params;
}

void write_family_campaign(const FamilyModel& truth, const SynthOptions& o, const fs::path& dir) {
  if (o.currents_a.empty()) throw Error("synthetic campaign: no currents given");
  if (!(o.sample_rate_hz > 0) || !(o.duration_s > 0) || !(o.stroke.frequency_hz > 0) || !(o.stroke.amplitude_mm > 0))
    throw Error("synthetic campaign: sample rate, duration, stroke frequency and amplitude must be positive");
  const Family& family = *truth.family;
  // Every run is recorded before any is written: a run that cannot be (its
  // channel would clip) leaves no partial campaign behind.
  std::vector<SynthRun> recorded;
  for (std::size_t i = 0; i < o.currents_a.size(); ++i) {
    SynthRun run;
    run.current_a = o.currents_a[i];
    const auto n = static_cast<Eigen::Index>(std::llround(o.duration_s * o.sample_rate_hz));
    run.t_s = Eigen::VectorXd::LinSpaced(n, 0.0, static_cast<double>(n - 1) / o.sample_rate_hz);
    const double w = 2 * M_PI * o.stroke.frequency_hz;
    run.displacement_mm = o.stroke.amplitude_mm * (w * run.t_s.array()).sin();
    run.force_n = family_truth_force(truth, run.current_a, o);
    record_noisy_run(o, i, run);
    recorded.push_back(std::move(run));
  }
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error(dir.string() + ": cannot create folder: " + ec.message());
  nlohmann::ordered_json runs = nlohmann::ordered_json::array();
  for (const SynthRun& run : recorded) {
    const std::string file = bench_file_name(run.current_a, o.stroke.frequency_hz);
    write_mat(dir / file, {{"C1V", run.C1V}, {"C2V", run.C2V}}, MatVersion::v5);
    const nlohmann::ordered_json params = named_parameters_json(family, truth.at(run.current_a));
    runs.push_back({{"file", file}, {"current_a", run.current_a}, {"params", params},
                    {"hum_phase_rad", run.hum_phase_rad}});
  }
  const nlohmann::ordered_json poly = truth_polynomials_json(truth);
  const nlohmann::ordered_json doc{
      {"generator", "mrid synthetic campaign of a model family (synthetic/family_synth.h)"},
      {"model_family", family.name()},
      {"force", family.summary()},
      {"units", "mm, mm/s, N, A, s"},
      {"seed", o.seed},
      {"sample_rate_hz", o.sample_rate_hz},
      {"duration_s", o.duration_s},
      {"stroke", {{"frequency_hz", o.stroke.frequency_hz}, {"amplitude_mm", o.stroke.amplitude_mm}}},
      {"calibration", {{"displacement_mm_per_volt", o.mm_per_volt}, {"force_n_per_volt", o.newton_per_volt}}},
      {"truth", poly},
      {"runs", runs}};
  const std::string text = doc.dump(2) + "\n";
  write_text_atomically(dir / "truth.json", [&](std::ostream& out) { out << text; });
}

}  // namespace mrid
