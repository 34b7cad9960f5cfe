// The synthetic-campaign generator and the committed fixtures it wrote.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "io/campaign.h"
#include "io/csv.h"
#include "io/mat.h"
#include "model/synth.h"
#include "synthetic/synth_writer.h"

namespace fs = std::filesystem;

namespace {

const fs::path kFixtures = fs::path(MRID_SOURCE_DIR) / "fixtures";

nlohmann::json read_json(const fs::path& file) {
  std::ifstream in(file);
  REQUIRE(in.good());
  return nlohmann::json::parse(in);
}

// The thesis's eq. 3.4 and 3.5, written out independently of polynomial_value.
double thesis_alpha(double I) { return -0.23 * I * I * I + 5.10 * I * I + 8.10 * I + 44.00; }
double thesis_k0(double I) { return 0.01 * I * I * I + 0.16 * I * I - 1.40 * I + 1.90; }

double standard_deviation(const Eigen::VectorXd& e) {
  const double mean = e.mean();
  return std::sqrt((e.array() - mean).square().sum() / static_cast<double>(e.size() - 1));
}

// Generation takes ~0.1 s; share one campaign between test cases.
const std::vector<mrid::SynthRun>& default_bench_runs() {
  static const auto runs = mrid::generate_synthetic_campaign(mrid::SynthOptions{});
  return runs;
}

}  // namespace

TEST_CASE("truth.json holds the thesis polynomials and shared values at every current") {
  for (const char* campaign : {"bench", "csv"}) {
    INFO(campaign);
    const auto truth = read_json(kFixtures / campaign / "truth.json");
    const auto& runs = truth.at("runs");
    REQUIRE(runs.size() == 12);
    for (std::size_t i = 0; i < runs.size(); ++i) {
      const auto& r = runs[i];
      const double I = r.at("current_a").get<double>();
      INFO("current " << I);
      // 0.0:0.1:1.1 as MATLAB's colon would produce them (0.1·k, compared loosely).
      CHECK(I == Approx(0.1 * static_cast<double>(i)).margin(1e-12));
      // Rounding differences between Horner and the expanded form are ~1e-14.
      CHECK(r.at("alpha").get<double>() == Approx(thesis_alpha(I)).epsilon(1e-12));
      CHECK(r.at("k0").get<double>() == Approx(thesis_k0(I)).epsilon(1e-12));
      CHECK(r.at("gamma").get<double>() == 2.0915);
      CHECK(r.at("beta").get<double>() == -0.4165);
      CHECK(r.at("A").get<double>() == 31.7313);
      CHECK(r.at("c0").get<double>() == 2.3264);
      CHECK(r.at("f0").get<double>() == -29.4830);
      CHECK(r.at("n").get<double>() == 2.0);
      const double zs = std::sqrt(31.7313 / (2.0915 - 0.4165));
      CHECK(r.at("hysteretic_force_amplitude_n").get<double>() ==
            Approx(thesis_alpha(I) * zs).epsilon(1e-12));
    }
    CHECK(truth.at("truth").at("alpha_poly_ascending") ==
          nlohmann::json::array({44.00, 8.10, 5.10, -0.23}));
    CHECK(truth.at("truth").at("k0_poly_ascending") ==
          nlohmann::json::array({1.90, -1.40, 0.16, 0.01}));
  }
}

TEST_CASE("regenerating with the default options reproduces the bench fixtures exactly") {
  const auto& runs = default_bench_runs();
  REQUIRE(runs.size() == 12);
  for (const auto& run : runs) {
    const fs::path file = kFixtures / "bench" / mrid::bench_file_name(run.current_a, 4.0);
    INFO(file.string());
    const Eigen::VectorXd c1v = mrid::read_mat_vector(file, "C1V");
    const Eigen::VectorXd c2v = mrid::read_mat_vector(file, "C2V");
    REQUIRE(c1v.size() == run.C1V.size());
    REQUIRE(c2v.size() == run.C2V.size());
    CHECK((c1v.array() == run.C1V.array()).all());
    CHECK((c2v.array() == run.C2V.array()).all());
  }
}

TEST_CASE("regenerating the CSV rig reproduces its fixtures' ADC codes exactly") {
  const auto options = mrid::csv_campaign_options(mrid::SynthOptions{});
  const auto runs = mrid::generate_synthetic_campaign(options);
  const double step = options.noise.adc_step_v();
  for (const auto& run : runs) {
    const fs::path file = kFixtures / "csv" / mrid::csv_run_file_name(run.current_a);
    INFO(file.string());
    const auto table = mrid::read_csv(file);
    const auto& t = table.column("time_s", file);
    const auto& lvdt = table.column("lvdt_V", file);
    const auto& load = table.column("loadcell_V", file);
    REQUIRE(lvdt.size() == run.C1V.size());
    // Ten significant digits: the text differs from the double by < 1e-9 V,
    // far below half an ADC step (1.5e-4 V), so the codes must agree exactly.
    CHECK(((lvdt / step).array().round() == (run.C1V / step).array().round()).all());
    CHECK(((load / step).array().round() == (run.C2V / step).array().round()).all());
    CHECK((t - run.t_s).cwiseAbs().maxCoeff() < 1e-12);
  }
}

TEST_CASE("recorded force noise has the combined white, hum and quantisation sigma") {
  const mrid::SynthOptions options;
  const double expected = options.noise.force_noise_sigma_n(options.newton_per_volt);
  REQUIRE(expected == Approx(std::sqrt(9.0 + 2.0 + 0.30517578125 * 0.30517578125 / 12.0)));
  const double expected_x = options.noise.displacement_noise_sigma_mm(options.mm_per_volt);
  for (const auto& run : default_bench_runs()) {
    INFO("current " << run.current_a);
    // Standard error of a standard deviation from N = 2000 samples is about
    // 1/√(2N) ≈ 1.6 %; 5 % is three of those and well inside the 15 % budget,
    // while missing noise (0.09 N) or a doubled σ would fail by far.
    const Eigen::VectorXd force_error = run.C2V * options.newton_per_volt - run.force_n;
    CHECK(standard_deviation(force_error) == Approx(expected).epsilon(0.05));
    const Eigen::VectorXd x_error = run.C1V * options.mm_per_volt - run.displacement_mm;
    CHECK(standard_deviation(x_error) == Approx(expected_x).epsilon(0.05));
    // Zero-mean noise: the mean error is within 4 standard errors σ/√N.
    const double n = static_cast<double>(force_error.size());
    CHECK(std::abs(force_error.mean()) < 4.0 * expected / std::sqrt(n));
    CHECK(std::abs(x_error.mean()) < 4.0 * expected_x / std::sqrt(n));
  }
}

TEST_CASE("recorded volts are whole ADC codes") {
  const mrid::SynthOptions options;
  const double step = options.noise.adc_step_v();
  REQUIRE(step == 20.0 / 65536.0);
  for (const auto& run : default_bench_runs()) {
    // Multiples of a power-of-two fraction of 10 are exact in binary.
    CHECK(((run.C1V / step).array() == (run.C1V / step).array().round()).all());
    CHECK(((run.C2V / step).array() == (run.C2V / step).array().round()).all());
  }
}

TEST_CASE("the noise-free stroke is the sinusoid from x = 0 and z starts on the tanh curve") {
  const mrid::SynthOptions options;
  const auto& run = default_bench_runs().front();
  const double w = 2.0 * M_PI * 4.0;
  REQUIRE(run.t_s.size() == 2000);  // 2.5 s at 800 Hz
  for (Eigen::Index k = 0; k < run.t_s.size(); ++k) {
    const double t = static_cast<double>(k) / 800.0;
    REQUIRE(run.t_s[k] == t);
    REQUIRE(run.displacement_mm[k] == Approx(4.0 * std::sin(w * t)).margin(1e-12));
    REQUIRE(run.velocity_mm_s[k] == Approx(4.0 * w * std::cos(w * t)).margin(1e-10));
  }
  // First quarter cycle (x rising from 0 to X, z from 0): dz/dx = A − (β+γ)z²,
  // so z = zs·tanh(√(A(β+γ))·x). 1e-8 as in test_model_cvode.
  const auto& p = run.truth;
  const double zs = std::sqrt(p.A / (p.beta + p.gamma));
  const double k_rate = std::sqrt(p.A * (p.beta + p.gamma));
  for (Eigen::Index k = 0; k <= 50; ++k)  // 50 samples = 1/16 s = a quarter cycle
    REQUIRE(run.z[k] == Approx(zs * std::tanh(k_rate * run.displacement_mm[k])).margin(1e-8));
  // Force is the model equation evaluated on those states.
  for (Eigen::Index k = 0; k < run.t_s.size(); k += 97)
    CHECK(run.force_n[k] == Approx(p.c0 * run.velocity_mm_s[k] + p.k0 * run.displacement_mm[k] +
                                   p.alpha * run.z[k] + p.f0)
                                .margin(1e-9));
}

TEST_CASE("the seed controls the noise and nothing else") {
  mrid::SynthOptions options;
  options.currents_a = {0.5};
  options.duration_s = 0.5;
  const auto a = mrid::generate_synthetic_campaign(options);
  const auto b = mrid::generate_synthetic_campaign(options);
  CHECK((a[0].C2V.array() == b[0].C2V.array()).all());
  options.seed = 2;
  const auto c = mrid::generate_synthetic_campaign(options);
  CHECK((a[0].force_n.array() == c[0].force_n.array()).all());
  CHECK((a[0].C2V.array() != c[0].C2V.array()).count() > 300);  // of 400 samples
  CHECK(a[0].hum_phase_rad != c[0].hum_phase_rad);
}

TEST_CASE("unusable synth options are rejected with the offending option named") {
  mrid::SynthOptions options;
  options.sample_rate_hz = 0.0;
  REQUIRE_THROWS_WITH(mrid::generate_synthetic_campaign(options), Catch::Contains("sample_rate_hz"));
  options = {};
  options.currents_a.clear();
  REQUIRE_THROWS_WITH(mrid::generate_synthetic_campaign(options), Catch::Contains("no currents"));
  options = {};
  options.truth.beta = -3.0;  // β + γ < 0: z never saturates
  REQUIRE_THROWS_WITH(mrid::generate_synthetic_campaign(options), Catch::Contains("beta + gamma"));
  // A stroke beyond the ADC's ±10 V would be clipped in the record: refused, not written.
  options = {};
  options.stroke.amplitude_mm = 12.0;  // at 1 mm/V
  REQUIRE_THROWS_WITH(mrid::generate_synthetic_campaign(options),
                      Catch::Contains("displacement reaches") && Catch::Contains("beyond the ADC"));
  options.mm_per_volt = 2.0;
  CHECK_NOTHROW(mrid::generate_synthetic_campaign(options));
  options = {};
  options.newton_per_volt = 50.0;  // the thesis force (~1 kN) at 50 N/V is 20 V
  REQUIRE_THROWS_WITH(mrid::generate_synthetic_campaign(options), Catch::Contains("force reaches"));
}

TEST_CASE("written campaigns load back through load_campaign with their calibration") {
  const fs::path dir = fs::temp_directory_path() / "mrid_test_synth_campaigns";
  fs::remove_all(dir);
  mrid::SynthOptions options;
  options.currents_a = {0.0, 0.5, 1.0};
  options.duration_s = 2.0;
  mrid::write_synthetic_campaigns(options, dir);

  const auto bench = mrid::load_campaign(dir / "bench");
  REQUIRE(bench.runs.size() == 3);
  const auto bench_truth = mrid::generate_synthetic_campaign(options);
  CHECK(bench.runs[1].current_a == 0.5);
  CHECK(bench.runs[1].sample_rate_hz == 800.0);
  CHECK((bench.runs[1].force_n - bench_truth[1].C2V * 1000.0).cwiseAbs().maxCoeff() < 1e-9);

  const auto csv = mrid::load_campaign(dir / "csv");
  REQUIRE(csv.runs.size() == 3);
  const auto csv_truth = mrid::generate_synthetic_campaign(mrid::csv_campaign_options(options));
  CHECK(csv.runs[2].current_a == 1.0);
  CHECK(csv.runs[2].sample_rate_hz == Approx(1000.0));
  CHECK(csv.stroke_amplitude_mm == 4.0);
  // Text volts carry ≤ 5e-10 V rounding; ×500 N/V and ×2 mm/V keep it < 1e-6.
  CHECK((csv.runs[2].force_n - csv_truth[2].C2V * 500.0).cwiseAbs().maxCoeff() < 1e-6);
  CHECK((csv.runs[2].displacement_mm - csv_truth[2].C1V * 2.0).cwiseAbs().maxCoeff() < 1e-6);
  fs::remove_all(dir);
}
