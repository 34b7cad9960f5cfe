// Time-varying coil current (white-noise tests with a current channel): the
// coil's lag against an independent integration, θ(u(t)) simulations against
// constant-current ones, their Jacobian (coefficients and η) against finite
// differences for every family, and the whole path — synthetic white-noise
// campaign, joint fit with η, held-out prediction — against known truth.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <sstream>
#include <algorithm>

#include "fit/fit_json.h"
#include "fit/folds.h"
#include "fit/model_choice.h"
#include "fit/pipeline.h"
#include "fit/validate.h"
#include "model/boucwen/family.h"
#include "model/family/family.h"
#include "model/family/varying.h"
#include "report/truth_compare.h"
#include "synthetic/family_synth.h"
#include "synthetic/white_noise.h"
#include "cli_support.h"
#include "test_io_support.h"

using namespace mrid;

namespace {

// A command switching among a few levels every 0.05 s, sampled at fs.
Eigen::VectorXd switching(Eigen::Index n, double fs) {
  Eigen::VectorXd i(n);
  const double levels[] = {0.0, 1.0, 0.25, 0.75, 0.5};
  for (Eigen::Index k = 0; k < n; ++k) i[k] = levels[static_cast<int>(k / (0.05 * fs)) % 5];
  return i;
}

struct Noise {
  Eigen::VectorXd x, v;
};

// Two incommensurate sines: a displacement without a period in the record.
Noise random_like(Eigen::Index n, double fs) {
  Noise s{Eigen::VectorXd(n), Eigen::VectorXd(n)};
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / fs;
    s.x[k] = 1.5 * std::sin(2 * M_PI * 7.3 * t) + 0.8 * std::sin(2 * M_PI * 17.9 * t + 1.0);
    s.v[k] = 1.5 * 2 * M_PI * 7.3 * std::cos(2 * M_PI * 7.3 * t) +
             0.8 * 2 * M_PI * 17.9 * std::cos(2 * M_PI * 17.9 * t + 1.0);
  }
  return s;
}

}  // namespace

TEST_CASE("the coil's lag matches an independent fine integration, and its eta derivative") {
  const double fs = 1000.0, eta = 190.0;
  const Eigen::VectorXd i = switching(400, fs);
  const LaggedCurrent c = lag_current(i.data(), i.size(), 1.0 / fs, eta);
  // RK4 on u' = −η(u − i(t)), i linear between samples, 200 steps per sample:
  // error ~(ηh)⁴ = (0.001)⁴, far below the 1e-9 checked.
  double u = i[0];
  for (Eigen::Index k = 1; k < i.size(); ++k) {
    const int m = 200;
    const double h = 1.0 / fs / m;
    for (int s = 0; s < m; ++s) {
      const auto in = [&](double frac) { return i[k - 1] + (i[k] - i[k - 1]) * frac; };
      const auto f = [&](double uu, double frac) { return -eta * (uu - in(frac)); };
      const double a = static_cast<double>(s) / m, b = (s + 0.5) / m, e = (s + 1.0) / m;
      const double k1 = f(u, a), k2 = f(u + 0.5 * h * k1, b), k3 = f(u + 0.5 * h * k2, b), k4 = f(u + h * k3, e);
      u += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    REQUIRE(c.u[k] == Approx(u).margin(1e-9));
  }
  // ∂u/∂η against central differences (step 1e-4·η: error ~1e-8 of the derivative's size).
  const double h = 1e-4 * eta;
  const LaggedCurrent up = lag_current(i.data(), i.size(), 1.0 / fs, eta + h);
  const LaggedCurrent dn = lag_current(i.data(), i.size(), 1.0 / fs, eta - h);
  const Eigen::VectorXd fd = (up.u - dn.u) / (2 * h);
  CHECK((fd - c.du_deta).cwiseAbs().maxCoeff() < 1e-7 * std::max(1e-3, fd.cwiseAbs().maxCoeff()));
  // No lag: u is the command itself.
  CHECK((lag_current(i.data(), i.size(), 1.0 / fs, INFINITY).u - i).cwiseAbs().maxCoeff() == 0.0);
}

TEST_CASE("at a constant current every family's varying-current simulation is its constant one") {
  const double fs = 2000.0;
  const Noise s = random_like(1500, fs);
  const Eigen::VectorXd current = Eigen::VectorXd::Constant(s.x.size(), 0.6);
  SamplePath p{s.x.data(), s.v.data(), s.x.size(), 200, 1.0 / fs};
  for (const Family* f : model_families()) {
    INFO(f->name());
    const FamilyModel m = default_family_truth(*f);
    const Eigen::VectorXd constant = simulate_force(*f, m.at(0.6), p);
    SamplePath pc = p;
    pc.current_a = current.data();
    Eigen::VectorXd varying(p.outputs());
    f->simulate_model(m, 190.0, pc, varying.data(), nullptr);
    // The same steps with the same θ: equal to round-off.
    CHECK((varying - constant).cwiseAbs().maxCoeff() < 1e-9 * constant.cwiseAbs().maxCoeff());
  }
}

TEST_CASE("every family's varying-current Jacobian agrees with finite differences, eta included") {
  const double fs = 2000.0;
  const Noise s = random_like(1200, fs);
  const Eigen::VectorXd current = switching(s.x.size(), fs);
  SamplePath p{s.x.data(), s.v.data(), s.x.size(), 100, 1.0 / fs};
  p.current_a = current.data();
  for (int threads : {1, 2}) {
    p.threads = threads;
    for (const Family* f : model_families()) {
      INFO(f->name() << ", " << threads << " thread(s)");
      FamilyModel m = default_family_truth(*f);
      for (auto& c : m.coefficients) c.resize(std::max<std::size_t>(c.size(), 2), 0.01);  // every slope live
      const double eta = 190.0;
      const int q = m.coefficient_count() + 1;
      const Eigen::Index n = p.outputs();
      Eigen::VectorXd F(n);
      Eigen::MatrixXd J(n, q);
      f->simulate_model(m, eta, p, F.data(), J.data());
      REQUIRE(F.allFinite());
      const auto force = [&](const FamilyModel& mm, double e) {
        Eigen::VectorXd out(n);
        f->simulate_model(mm, e, p, out.data(), nullptr);
        return out;
      };
      const std::vector<double> flat = m.flat();
      for (int j = 0; j < q; ++j) {
        INFO("column " << j);
        // Relative step 1e-6 as in test_model_family: truncation and rounding
        // both far below the 1e-5 of the force scale checked.
        const double x0 = j < q - 1 ? flat[static_cast<std::size_t>(j)] : eta;
        const double h = 1e-6 * std::max(1.0, std::abs(x0));
        Eigen::VectorXd fd;
        if (j < q - 1) {
          FamilyModel up = m, dn = m;
          std::vector<double> a = flat, b = flat;
          a[static_cast<std::size_t>(j)] += h;
          b[static_cast<std::size_t>(j)] -= h;
          up.set_flat(a);
          dn.set_flat(b);
          fd = (force(up, eta) - force(dn, eta)) / (2 * h);
        } else {
          fd = (force(m, eta + h) - force(m, eta - h)) / (2 * h);
        }
        const double scale = std::max(1.0, fd.cwiseAbs().maxCoeff());
        CHECK((fd - J.col(j)).cwiseAbs().maxCoeff() < 1e-5 * scale);
      }
    }
  }
}

namespace {

struct WhiteNoiseFit {
  FitRecord record;
  ValidationSummary held_out;
};

WhiteNoiseFit fit_white_noise(const std::string& family, const WhiteNoiseOptions& wn,
                              const testing::TempDir& dir) {
  const Family* f = find_family(family);
  REQUIRE(f);
  write_white_noise_campaign(default_family_truth(*f), wn, SynthOptions{}, dir.path());
  WhiteNoiseFit out;
  CampaignSettings cli;
  out.record = fit_campaign_record(load_campaign(dir / "campaign.toml"), cli, "test");
  REQUIRE(out.record.family);
  out.held_out = validate_campaign(out.record.family->joint, load_campaign(dir / "validate.toml"), cli);
  return out;
}

// θ of the fitted and the true joint model at a current, parameter by name.
double at(const FamilyModel& m, double current, const std::string& name) {
  return m.at(current)[static_cast<std::size_t>(m.family->index_of(name))];
}

// The joint model's own uncertainty (a varying-current fit has no per-run
// fits to give one): its exact identities, and η's error against its
// standard error. The parameters' errors are not tested against theirs: the
// measured x and v carry the sensors' noise, which biases a least-squares
// fit (errors in variables) by more than its standard errors (Spencer's c0
// is 0.4 % off at 5 standard errors of 0.08 %).
void check_joint_uncertainty(const FamilyJointFit& j, double true_eta) {
  const Family& f = *j.model.family;
  REQUIRE(j.std_errors.size() == j.model.coefficients.size());
  REQUIRE(j.levels.size() == 5);  // the synthetic current's five levels, 0 … 1 A
  for (std::size_t k = 0; k < j.levels.size(); ++k) CHECK(j.levels[k].current_a == Approx(0.25 * k).margin(1e-9));
  for (std::size_t p = 0; p < j.std_errors.size(); ++p) {
    INFO(f.parameters()[p].name);
    for (double se : j.std_errors[p]) CHECK((std::isfinite(se) && se > 0));
    // At 0 A an identity-link θ is its constant coefficient, with its error (delta method, gradient 1).
    if (!j.model.log_link[p]) CHECK(j.levels[0].std_error[p] == Approx(j.std_errors[p][0]).epsilon(1e-12));
    // A log-link θ = exp(c0) at 0 A: its error is θ times c0's.
    else CHECK(j.levels[0].std_error[p] == Approx(j.levels[0].value[p] * j.std_errors[p][0]).epsilon(1e-12));
  }
  const Eigen::MatrixXd& R = j.identifiability.correlation;
  REQUIRE(R.rows() == j.model.coefficient_count());
  CHECK((R - R.transpose()).cwiseAbs().maxCoeff() < 1e-12);
  CHECK((R.diagonal().array() - 1.0).abs().maxCoeff() < 1e-12);
  // η's error is noise (0.1–0.5 standard errors measured): within 4.
  CHECK(std::abs(j.eta_per_s - true_eta) < 4.0 * j.eta_std_error);
}

// A short white-noise record of the thesis model (the boucwen family's
// default truth) with its campaign.toml, for tests of the commands around it.
void write_short_white_noise(const testing::TempDir& dir, double duration_s, double fit_until_s) {
  WhiteNoiseOptions wn;
  wn.duration_s = duration_s;
  wn.fit_until_s = fit_until_s;
  write_white_noise_campaign(default_family_truth(boucwen_family()), wn, SynthOptions{}, dir.path());
}

}  // namespace

TEST_CASE("a synthetic white-noise test of the thesis model: eta, parameters and a held-out 10 s") {
  testing::TempDir dir;
  WhiteNoiseOptions wn;  // 3 kHz, 20 s: fit 0–10 s, predict 10–20 s
  const WhiteNoiseFit r = fit_white_noise("boucwen", wn, dir);
  const FamilyFitSummary& s = *r.record.family;
  CHECK(s.runs.empty());  // no per-run stage for a varying current
  REQUIRE(s.varying.size() == 1);
  CHECK_FALSE(s.varying[0].has_stroke);
  CHECK(r.record.strokes.empty());
  CHECK(s.joint.converged);
  // The tolerances are the 2 %; the fit's own standard errors are
  // 0.5–1 % of η and well under 1 % of A, c0, α at this noise.
  CHECK(s.joint.eta_per_s == Approx(wn.eta_per_s).epsilon(0.02));
  CHECK(s.joint.eta_std_error < 0.02 * wn.eta_per_s);
  check_joint_uncertainty(s.joint, wn.eta_per_s);
  const FamilyModel truth = default_family_truth(boucwen_family());
  for (double I : {0.0, 0.5, 1.0}) {
    INFO("I = " << I);
    for (const char* name : {"A", "c0", "alpha"})
      CHECK(at(s.joint.model, I, name) == Approx(at(truth, I, name)).epsilon(0.02));
    CHECK(at(s.joint.model, I, "r") == Approx(at(truth, I, "r")).margin(0.02 * 1.5));
    CHECK(at(s.joint.model, I, "f0") == Approx(at(truth, I, "f0")).margin(0.02 * 30));
    // k0·x is ~1 N of a 250 N force (x RMS 1 mm): its error is judged by its
    // effect, under 0.2 % of the peak force.
    CHECK(std::abs(at(s.joint.model, I, "k0") - at(truth, I, "k0")) * 3.0 < 0.002 * 250.0);
  }
  REQUIRE(r.held_out.runs.size() == 1);
  CHECK(r.held_out.runs[0].window.count == static_cast<Eigen::Index>(10 * wn.sample_rate_hz));
  CHECK(r.held_out.runs[0].scores.nrmse < 0.005);  // the 0.5 % of peak
}

TEST_CASE("a synthetic white-noise test of the Spencer model: eta, parameters and a held-out window") {
  testing::TempDir dir;
  WhiteNoiseOptions wn;
  wn.duration_s = 12.0;  // shorter than the 20 s so the sanitized suite stays quick
  // Fitted directly (6 s, less than twice the 3 s head once the filter's
  // edges are cut) and first on its head (7 s; family_fit.cpp:
  // fitted_on_heads).
  wn.fit_until_s = GENERATE(6.0, 7.0);
  INFO("fitted on the first " << wn.fit_until_s << " s");
  const WhiteNoiseFit r = fit_white_noise("spencer", wn, dir);
  const FamilyFitSummary& s = *r.record.family;
  CHECK(s.joint.converged);
  CHECK(s.joint.eta_per_s == Approx(wn.eta_per_s).epsilon(0.02));
  const FamilyModel truth = default_family_truth(*find_family("spencer"));
  for (double I : {0.0, 0.5, 1.0}) {
    INFO("I = " << I);
    for (const char* name : {"A", "alpha", "c0"})
      CHECK(at(s.joint.model, I, name) == Approx(at(truth, I, name)).epsilon(0.02));
    // c1, k0 and k1 act through the slow drift of the internal state y and
    // trade against each other (the family's gauge note): c1 within 5 %.
    CHECK(at(s.joint.model, I, "c1") == Approx(at(truth, I, "c1")).epsilon(0.05));
  }
  check_joint_uncertainty(s.joint, wn.eta_per_s);
  REQUIRE(r.held_out.runs.size() == 1);
  CHECK(r.held_out.runs[0].scores.nrmse < 0.005);
  // fit.json keeps the joint model's uncertainty, value for value.
  write_fit_json(dir / "fit.json", r.record);
  const FamilyJointFit back = read_fit_json(dir / "fit.json").family->joint;
  CHECK(back.std_errors == s.joint.std_errors);
  CHECK(back.identifiability.names == s.joint.identifiability.names);
  CHECK(back.identifiability.correlation == s.joint.identifiability.correlation);
  REQUIRE(back.levels.size() == s.joint.levels.size());
  for (std::size_t k = 0; k < back.levels.size(); ++k) {
    CHECK(back.levels[k].value == s.joint.levels[k].value);
    CHECK(back.levels[k].std_error == s.joint.levels[k].std_error);
  }
  // A value of the wrong type there is an error naming the file.
  nlohmann::json j = nlohmann::json::parse(testing::read_file(dir / "fit.json"));
  j["model"]["identifiability"]["parameters"] = "not a list";
  testing::write_file(dir / "bad.json", j.dump());
  CHECK_THROWS_WITH(read_fit_json(dir / "bad.json"), Catch::Contains((dir / "bad.json").string()));
}

TEST_CASE("a varying current in the thesis mode is refused, naming the campaign") {
  testing::TempDir dir;
  write_short_white_noise(dir, 2.0, 1.0);
  CampaignSettings thesis;
  thesis.thesis = true;
  CHECK_THROWS_WITH(fit_campaign_record(load_campaign(dir / "campaign.toml"), thesis, "test"),
                    Catch::Contains("white-noise.csv") && Catch::Contains("sinusoidal strokes"));
}

TEST_CASE("time-block folds: each fold predicts one block from the rest of the record, spans disjoint") {
  testing::TempDir dir;
  write_short_white_noise(dir, 8.0, 6.0);
  CampaignSettings cli;
  cli.fit.model = "boucwen";
  const Campaign c = load_campaign(dir / "campaign.toml");
  std::vector<ConditionedRun> runs{condition_run(c.runs.at(0), ConditionOptions{})};
  ConditionedRun sine = runs[0];  // a stroke run rides along, fitted whole in every fold
  sine.has_stroke = true;
  sine.current_series_a.resize(0);
  runs.push_back(sine);
  const Span whole = runs[0].span;
  const std::vector<Fold> folds = time_block_folds(runs, 5, 1.0);
  REQUIRE(folds.size() == 5);
  std::vector<int> scored(static_cast<std::size_t>(whole.first + whole.count), 0);
  for (const Fold& f : folds) {
    REQUIRE(f.test.size() == 1);
    const Span t = f.test[0].span;
    CHECK(t.count >= whole.count / 5);
    for (Eigen::Index k = t.first; k < t.first + t.count; ++k) ++scored[static_cast<std::size_t>(k)];
    // Training pieces of the record: outside the scored block, and with it the whole span.
    Eigen::Index trained = 0;
    int strokes = 0;
    for (const ConditionedRun& r : f.train) {
      if (r.has_stroke) {
        ++strokes;
        CHECK(r.span.count == sine.span.count);
        continue;
      }
      const bool before = r.span.first + r.span.count <= t.first, after = r.span.first >= t.first + t.count;
      CHECK((before || after));
      CHECK(r.span.first >= whole.first);
      CHECK(r.span.first + r.span.count <= whole.first + whole.count);
      trained += r.span.count;
    }
    CHECK(strokes == 1);
    CHECK(trained + t.count == whole.count);
  }
  // Every sample of the span is scored exactly once over the folds.
  for (Eigen::Index k = whole.first; k < whole.first + whole.count; ++k) CHECK(scored[static_cast<std::size_t>(k)] == 1);
  CHECK_THROWS_WITH(time_block_folds(runs, 5, 2.0), Catch::Contains("white-noise.csv") && Catch::Contains("too short"));
}

TEST_CASE("model auto on a white-noise record cross-validates by time blocks and picks the generating family") {
  // A boucwen-tanh damper (its c2·tanh(ẋ/v0) branch is what boucwen and tanh
  // lack; boucwen-power nests it and ties, losing on coefficients by the
  // choice rule). 6 s at 1 kHz: five 1.2 s blocks.
  testing::TempDir dir;
  WhiteNoiseOptions wn;
  wn.sample_rate_hz = 1000.0;
  wn.duration_s = 12.0;
  wn.fit_until_s = 6.0;
  write_white_noise_campaign(default_family_truth(*find_family("boucwen-tanh")), wn, SynthOptions{}, dir.path());
  CampaignSettings cli;
  cli.fit.model = "auto";
  const FitRecord r = fit_campaign_record(load_campaign(dir / "campaign.toml"), cli, "test");
  REQUIRE(r.selection);
  CHECK(r.selection->method == "5 time blocks");
  CHECK(r.selection->folds == 5);
  CHECK(r.selection->chosen == "boucwen-tanh");
  for (const FamilyScore& s : r.selection->scores) {
    INFO(s.family << ": " << s.error);
    CHECK(s.error.empty());  // every family is scored
    CHECK(std::isfinite(s.cv_nrmse));
  }
  REQUIRE(r.family);
  CHECK(r.family->family->name() == "boucwen-tanh");
  // The chosen joint model predicts the held-out 6 s as a fit of that family alone does:
  // within noise (load cell 3 N against ~250 N peaks: 1.2 %) plus model error.
  const ValidationSummary held = validate_campaign(r.family->joint, load_campaign(dir / "validate.toml"), cli);
  REQUIRE(held.runs.size() == 1);
  CHECK(held.runs[0].scores.nrmse < 0.02);
}

TEST_CASE("mrid fit and validate run in the campaign's folder on a white-noise record") {
  // The report finds each fitted run in the campaign by its file name relative
  // to the campaign's folder; the parent of a bare "campaign.toml" is "", and
  // a varying-current run has no constant current to fall back on.
  testing::TempDir dir;
  write_short_white_noise(dir, 2.0, 1.5);
  const auto r = testing::run_mrid("fit campaign.toml --model boucwen -o out", dir.path());
  INFO(r.err);
  CHECK(r.exit_code == 0);
  CHECK(std::filesystem::exists(dir / "out" / "report.html"));
  CHECK(read_fit_json(dir / "out" / "fit.json").family->varying.at(0).file == "white-noise.csv");
  // The later window, scored as white-noise tests are (RMSE / SD), with no stroke invented.
  std::string later = testing::read_file(dir / "campaign.toml");
  const auto at_window = later.find("window_s");
  REQUIRE(at_window != std::string::npos);
  later = later.substr(0, at_window) + "window_s = [1.5, 2.0]\n";
  testing::write_file(dir / "later.toml", later);
  const auto v = testing::run_mrid("validate out/fit.json later.toml -o val", dir.path());
  INFO(v.err);
  REQUIRE(v.exit_code == 0);
  CHECK_THAT(v.out, Catch::Contains("rms/sd%"));
  const auto j = nlohmann::json::parse(testing::read_file(dir / "val" / "validation.json"));
  const auto& run = j["runs"].at(0);
  CHECK(run["stroke"].is_null());
  CHECK(run["window"]["t0_s"].get<double>() == Approx(1.5).margin(1e-6));
  // RMSE / SD with the SD taken here from the CSV's force over the window
  // (samples 4500 … 5999 at 3 kHz; 1000 N/V, SynthOptions' calibration).
  const auto rows = testing::csv_cells(dir / "white-noise.csv");  // time_s, C1V, C2V, command_v
  std::vector<double> force;
  for (std::size_t k = 1 + 4500; k < rows.size(); ++k) force.push_back(1000.0 * std::stod(rows[k].at(2)));
  REQUIRE(force.size() == 1500);
  double mean = 0.0, ss = 0.0;
  for (double f : force) mean += f / static_cast<double>(force.size());
  for (double f : force) ss += (f - mean) * (f - mean);
  const double sd = std::sqrt(ss / static_cast<double>(force.size()));
  CHECK(run["nrmse_sd"].get<double>() == Approx(run["rmse_n"].get<double>() / sd).epsilon(1e-6));
}

TEST_CASE("a white-noise record with its LVDT at a rail is fitted with a warning on stderr and in the report") {
  testing::TempDir dir;
  write_short_white_noise(dir, 2.0, 1.5);
  // Clip C1V (the second column) at 60 % of its largest excursion.
  auto rows = testing::csv_cells(dir / "white-noise.csv");
  double peak = 0.0;
  for (std::size_t k = 1; k < rows.size(); ++k) peak = std::max(peak, std::abs(std::stod(rows[k].at(1))));
  std::string out;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    if (k > 0) {
      char v[64];
      std::snprintf(v, sizeof v, "%.10g", std::clamp(std::stod(rows[k][1]), -0.6 * peak, 0.6 * peak));
      rows[k][1] = v;
    }
    out += rows[k][0] + "," + rows[k][1] + "," + rows[k][2] + "," + rows[k][3] + "\n";
  }
  testing::write_file(dir / "white-noise.csv", out);
  const auto r = testing::run_mrid("fit campaign.toml --model boucwen -o out", dir.path());
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.err, Catch::Contains("white-noise.csv: displacement channel clipped"));
  CHECK_THAT(testing::read_file(dir / "out" / "report.html"), Catch::Contains("displacement channel clipped"));
}

TEST_CASE("mrid compare scores a white-noise fit against its truth: parameters, eta, loops at a stroke") {
  testing::TempDir dir;
  WhiteNoiseOptions wn;
  wn.duration_s = 3.0;
  wn.fit_until_s = 2.5;
  const FamilyModel truth = default_family_truth(boucwen_family());
  write_white_noise_campaign(truth, wn, SynthOptions{}, dir.path());
  REQUIRE(testing::run_mrid("fit campaign.toml --model boucwen -o out --no-report", dir.path()).exit_code == 0);

  // The truth's own model scores zero everywhere: the comparison is of like with like.
  const auto white_noise = read_white_noise_truth(dir / "truth.json");
  REQUIRE(white_noise);
  CHECK(white_noise->eta_per_s == wn.eta_per_s);
  CHECK(white_noise->levels_a.size() == static_cast<std::size_t>(wn.levels));
  FitRecord exact = read_fit_json(dir / "out" / "fit.json");
  exact.family->joint.model.coefficients = truth.coefficients;
  exact.family->joint.eta_per_s = wn.eta_per_s;
  const WhiteNoiseFidelity self = compare_with_white_noise_truth(exact, *white_noise, Stroke{2.0, 3.0});
  for (const auto& level : self.levels) {
    for (double e : level.error) CHECK(e == 0.0);
    CHECK(level.loop_error == Approx(0.0).margin(1e-12));
  }
  CHECK_THROWS_WITH(read_truth_json(dir / "truth.json"), Catch::Contains("runs"));  // not a sine truth

  // The fit, from the command line.
  const auto plain = testing::run_mrid("compare out truth.json", dir.path());
  INFO(plain.err);
  CHECK(plain.exit_code == 0);
  CHECK_THAT(plain.out, Catch::Contains("white-noise truth (boucwen)") && Catch::Contains("pass --stroke"));
  const auto loops = testing::run_mrid("compare out truth.json --stroke 2,3 --max-loop-error 1", dir.path());
  INFO(loops.err);
  CHECK(loops.exit_code == 0);  // within 1 % of peak: the synthetic targets are tighter
  CHECK_THAT(loops.out, Catch::Contains("worst steady-loop error"));
  CHECK(testing::run_mrid("compare out truth.json --stroke 2,3 --max-loop-error 1e-9", dir.path()).exit_code == 5);
  const auto no_stroke = testing::run_mrid("compare out truth.json --max-loop-error 1", dir.path());
  CHECK(no_stroke.exit_code == 2);
  CHECK_THAT(no_stroke.err, Catch::Contains("truth.json") && Catch::Contains("needs --stroke"));
  // A fit of other runs (the thesis model on the bench) is refused, naming both files.
  const std::string bench = testing::quoted(std::filesystem::path(MRID_SOURCE_DIR) / "fixtures/bench");
  REQUIRE(testing::run_mrid("fit " + bench + " -o bench-fit --no-report", dir.path()).exit_code == 0);
  const auto other = testing::run_mrid("compare bench-fit truth.json", dir.path());
  CHECK(other.exit_code == 2);
  CHECK_THAT(other.err, Catch::Contains("bench-fit/fit.json against truth.json") && Catch::Contains("'boucwen' family"));
}

TEST_CASE("the current levels of a noisy switching command are its settings, not its noise") {
  // A 0 / 2.25 V command through a DAQ: 3 mV of noise would spread the 0 V
  // setting over the 10 mA bins -0.01, 0 and +0.01 (10 % of its samples
  // beyond ±5 mV), each dwelt in for well over 0.5 % of the record.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.003);
  const Eigen::Index n = 30000;
  ConditionedRun run;
  run.current_series_a.resize(n);
  for (Eigen::Index k = 0; k < n; ++k) run.current_series_a[k] = ((k / 300) % 2 ? 2.25 : 0.0) + noise(rng);
  const std::vector<double> levels = current_levels({run});
  REQUIRE(levels.size() == 2);
  CHECK(levels[0] == Approx(0.0).margin(1e-3));  // the mean of 15 000 samples of 3 mV noise: ±0.03 mV
  CHECK(levels[1] == Approx(2.25).margin(1e-3));
  // The width follows the noise (6σ = 18 mV), and is 10 mA without noise.
  CHECK(level_bin_width(run.current_series_a) == Approx(0.018).epsilon(0.1));
  for (Eigen::Index k = 0; k < n; ++k) run.current_series_a[k] = (k / 300) % 2 ? 2.25 : 0.0;
  CHECK(level_bin_width(run.current_series_a) == 0.01);
  CHECK(current_levels({run}).size() == 2);
  // A slow ramp 0 → 1 A visits many levels (10 mA bins: its steps are 33 µA).
  for (Eigen::Index k = 0; k < n; ++k) run.current_series_a[k] = static_cast<double>(k) / (n - 1);
  CHECK(current_levels({run}).size() > 90);
}

TEST_CASE("a campaign may mix constant-current sine runs with a white-noise run") {
  // fixtures/bench (the thesis model at 12 currents, 800 Hz) and a white-noise
  // record of the same damper (the boucwen family's truth is the thesis
  // model's in mrid's gauge) in one joint fit.
  testing::TempDir dir;
  WhiteNoiseOptions wn;
  wn.duration_s = 6.0;
  wn.fit_until_s = 6.0 - 1.0 / wn.sample_rate_hz;
  write_white_noise_campaign(default_family_truth(boucwen_family()), wn, SynthOptions{}, dir.path());
  std::string manifest = "[columns]\ndisplacement = \"C1V\"\nforce = \"C2V\"\n[calibration]\n"
                         "current_a_per_volt = 0.5\n";
  const std::vector<double> currents{0.0, 0.3, 0.6, 0.9, 1.1};
  for (double I : currents) {
    char name[32];
    std::snprintf(name, sizeof name, "%gA4Hz.mat", I);
    std::filesystem::copy_file(std::filesystem::path(MRID_SOURCE_DIR) / "fixtures/bench" / name, dir / name);
    manifest += "[[run]]\nfile = \"" + std::string(name) + "\"\nsample_rate_hz = 800\ncurrent_a = " +
                std::to_string(I) + "\n";
  }
  manifest += "[[run]]\nfile = \"white-noise.csv\"\n[run.columns]\ntime = \"time_s\"\ncurrent = \"command_v\"\n";
  testing::write_file(dir / "mixed.toml", manifest);
  CampaignSettings cli;
  cli.fit.model = "boucwen";
  const FitRecord r = fit_campaign_record(load_campaign(dir / "mixed.toml"), cli, "test");
  REQUIRE(r.family);
  CHECK(r.family->runs.size() == currents.size());  // the sine runs have their per-run fits
  REQUIRE(r.family->varying.size() == 1);
  REQUIRE(r.strokes.size() == 1);  // the white-noise record adds no stroke
  CHECK(r.family->joint.converged);
  CHECK(r.family->joint.eta_per_s == Approx(wn.eta_per_s).epsilon(0.02));
  const FamilyModel truth = default_family_truth(boucwen_family());
  for (double I : {0.0, 0.5, 1.0})
    CHECK(at(r.family->joint.model, I, "alpha") == Approx(at(truth, I, "alpha")).epsilon(0.02));
}
