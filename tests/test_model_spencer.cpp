// The Spencer family: its CVODES reference against the closed-form linear
// case and its own sensitivities against finite differences, and the
// registered fixed-step (SDIRK) integrator against the tight-tolerance
// CVODES reference at bench and real-data sample rates.
#include <catch2/catch.hpp>
#include <cmath>
#include <complex>

#include "model/spencer/spencer.h"

using namespace mrid;

namespace {

struct Sine {
  Eigen::VectorXd x, v;
  double dt;
  SamplePath path(Eigen::Index prelude = 0) const { return {x.data(), v.data(), x.size(), prelude, dt}; }
};

constexpr double kW = 2 * M_PI * 4.0, kX = 4.0;  // the bench stroke: 4 Hz, 4 mm

Sine sine(double fs, double seconds) {
  const auto n = static_cast<Eigen::Index>(std::lround(seconds * fs)) + 1;
  Sine s{Eigen::VectorXd(n), Eigen::VectorXd(n), 1.0 / fs};
  for (Eigen::Index k = 0; k < n; ++k) {
    s.x[k] = kX * std::sin(kW * k / fs);
    s.v[k] = kX * kW * std::cos(kW * k / fs);
  }
  return s;
}

// The test_model_family values (forces of a few hundred N, mildly stiff).
const std::vector<double> kTypical{1.2, 0.3, 150.0, 0.8, 2.0, 3.0, 0.5, -20.0};
// Spencer et al. (1997) at 1 V in mm and the saturation gauge (bench_spencer):
// eigenvalues up to ~5e3 1/s on this stroke, stiff at every sample rate here.
const std::vector<double> k1997{46.75, 0.0, 537.7, 2.45, 28.595, 4.69, 0.5, -71.5};

// A white-noise fit at 1.1 A (bench_white_noise spencer1997): r < 0, β > γ.
const std::vector<double> kNegativeR{51.9, -0.795, 640.0, 2.73, 14.4, 6.8, 0.0, -71.0};

// 1 s at 3 kHz of two sines, f1 Hz at 4.5 mm and 23 Hz at 3 mm: velocities
// up to ~2.4 m/s, as in the 4 mm RMS white-noise records.
Sine fast_reversals(double f1) {
  const double fs = 3000.0;
  const Eigen::Index n = 3001;
  Sine s{Eigen::VectorXd(n), Eigen::VectorXd(n), 1.0 / fs};
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = k / fs, w1 = 2 * M_PI * f1, w2 = 2 * M_PI * 23.0;
    s.x[k] = 4.5 * std::sin(w1 * t) + 3.0 * std::sin(w2 * t + 1.0);
    s.v[k] = 4.5 * w1 * std::cos(w1 * t) + 3.0 * w2 * std::cos(w2 * t + 1.0);
  }
  return s;
}

Eigen::VectorXd cvodes_force(const std::vector<double>& th, const SamplePath& p,
                             const SpencerCvodesOptions& o = spencer_cvodes_reference()) {
  Eigen::VectorXd F(p.outputs());
  simulate_spencer_cvodes(th.data(), p, F.data(), nullptr, o);
  return F;
}

double max_abs(const Eigen::VectorXd& a) { return a.cwiseAbs().maxCoeff(); }

}  // namespace

TEST_CASE("with alpha zero the CVODES force is the linear model's periodic solution") {
  // α = 0 leaves ẏ = (c0·ẋ + k0·(x − y))/(c0 + c1): for x = X sin ωt,
  // F = Im(X·H(iω)·e^{iωt}) + f0 with H(s) = c1·s·(c0·s + k0)/((c0 + c1)·s + k0) + k1.
  // k0 = 30 N/mm makes the transient decay at k0/(c0 + c1) ≈ 11 1/s, so after
  // 1.5 s it is e^-16 ≈ 1e-7 of its size.
  std::vector<double> th = kTypical;
  th[2] = 0.0;
  th[5] = 30.0;
  const double c0 = th[3], c1 = th[4], k0 = th[5], k1 = th[6], f0 = th[7];
  // 10 kHz: ẋ linear between samples is within X·ω³·dt²/8 ≈ 8e-5 mm/s of
  // the sine, i.e. < 1e-3 N of force through c1 (the tolerance below).
  const Sine s = sine(10000.0, 2.0);
  const Eigen::Index prelude = 15000;
  const Eigen::VectorXd F = cvodes_force(th, s.path(prelude));
  const std::complex<double> iw(0.0, kW);
  const std::complex<double> H = c1 * iw * (c0 * iw + k0) / ((c0 + c1) * iw + k0) + k1;
  double worst = 0.0;
  for (Eigen::Index k = 0; k < F.size(); ++k) {
    const double t = (k + prelude) * s.dt;
    const double ref = std::imag(kX * H * std::exp(iw * t)) + f0;
    worst = std::max(worst, std::abs(F[k] - ref));
  }
  INFO("force amplitude " << kX * std::abs(H) << " N");
  CHECK(worst < 1e-3);
}

TEST_CASE("CVODES sensitivities agree with central finite differences of the CVODES force") {
  const Sine s = sine(1000.0, 0.4);
  for (const auto& th : {kTypical, k1997}) {
    const SamplePath p = s.path(100);
    const Eigen::Index n = p.outputs();
    Eigen::VectorXd F(n);
    Eigen::MatrixXd J(n, 8);
    simulate_spencer_cvodes(th.data(), p, F.data(), J.data(), spencer_cvodes_reference());
    for (int j = 0; j < 8; ++j) {
      INFO("parameter " << j << " at alpha " << th[2]);
      // Relative step 1e-4. ∂²F/∂θ² jumps where ẋ − ẏ changes sign (the |w|
      // kink), so there central differences are only first order: an error
      // ~h·|jump|, plus the reference's tolerance noise (1e-10 relative,
      // ~1e-7 N) over 2h. Measured against the scale below: up to 5.2e-4 for
      // k0 (whose column is < 1 N per N/mm, so the scale is 1; the value moves
      // by ±25 % with the rounding of the state equation), ≤ 1.6e-4 for the
      // others. 1e-3 bounds both; a wrong sensitivity term is off by O(1).
      const double h = 1e-4 * std::max(1.0, std::abs(th[j]));
      std::vector<double> up = th, dn = th;
      up[j] += h;
      dn[j] -= h;
      const Eigen::VectorXd fd = (cvodes_force(up, p) - cvodes_force(dn, p)) / (2 * h);
      CHECK(max_abs(fd - J.col(j)) < 1e-3 * std::max(1.0, max_abs(fd)));
    }
  }
}

TEST_CASE("the SDIRK family agrees with tight-tolerance CVODES at bench and real-data rates") {
  const Family& f = spencer_family();
  for (double fs : {200.0, 1000.0, 3000.0}) {
    for (const auto& th : {kTypical, k1997}) {
      INFO(fs << " Hz, alpha " << th[2]);
      const Sine s = sine(fs, 1.25);
      const SamplePath p = s.path(static_cast<Eigen::Index>(fs / 4.0));
      const Eigen::Index n = p.outputs();
      Eigen::VectorXd F(n), Fr(n);
      Eigen::MatrixXd J(n, 8), Jr(n, 8);
      f.simulate(th.data(), p, F.data(), J.data());
      simulate_spencer_cvodes(th.data(), p, Fr.data(), Jr.data(), spencer_cvodes_reference());
      // SDIRK2 with steps of ≤ 0.03 mm of travel (the default rule) is second
      // order in the force; the worst case here, 200 Hz at the 1997
      // parameters' sharp z switch (A = 47 /mm), measured 1.8e-3 of peak; 2e-3 leaves margin, one substep per 1 ms
      // sample (11 %) would fail. The discrete Jacobian is exact for the
      // discrete model (test_model_family checks it by finite differences)
      // but only first order against the continuous sensitivities at the
      // |w| kinks, where it spikes at velocity reversal: checked in the
      // least-squares (RMS) norm the fit uses. The fit itself is unaffected
      // (its Jacobian is the discrete model's own); what this error reaches
      // is the standard errors, through JᵀJ. Measured worst: c1 at the 1997
      // parameters, 7 % at 200 Hz and 3.5 % at 1 kHz, so standard errors good
      // to 10 % — the bound checked — which is as well as a HAC estimate
      // from one record knows them anyway.
      CHECK(max_abs(F - Fr) < 2e-3 * max_abs(Fr));
      for (int j = 0; j < 8; ++j) {
        INFO("parameter " << j);
        CHECK((J.col(j) - Jr.col(j)).norm() < 0.10 * std::max(1e-9, Jr.col(j).norm()));
      }
    }
  }
}

TEST_CASE("a step that overshoots z's invariant interval is projected back (r < 0, fast reversals)") {
  // A white-noise fit at 1.1 A (bench_white_noise spencer1997): β > γ, so
  // beyond |z| = 1 with the wrong sign ż grows like z² and a state that
  // leaves [−1, 1] runs away. The exact dynamics never leave it (at z = ±1,
  // ż points inside while γ ≥ 0); a coarse step near a 2 m/s reversal did.
  const std::vector<double>& th = kNegativeR;
  for (double f1 : {63.0, 71.0, 79.0}) {
    INFO("main component " << f1 << " Hz");
    const Sine s = fast_reversals(f1);
    const SamplePath p = s.path();
    Eigen::VectorXd F(p.outputs()), J(p.outputs() * 8);
    spencer_family().simulate(th.data(), p, F.data(), nullptr);
    const Eigen::VectorXd Fr = cvodes_force(th, p);
    // Unprojected, these paths ran away: 5e4–3e5 N off against peaks of
    // 5 700–6 700 N. Projected, what is left is SDIRK's error at reversals of
    // 2 m/s: measured 0.42–0.65 % of peak at worst and 0.037–0.054 % RMS
    // (3.4–4.4 % and 0.2–0.3 % while a reversal's steps were counted by its
    // net displacement, at half the steps' A·Δx: next test); 1 % and 0.1 %
    // leave margin and still fail any runaway by three orders of magnitude.
    const auto rms = [](const Eigen::VectorXd& e) { return std::sqrt(e.squaredNorm() / e.size()); };
    CHECK(max_abs(F - Fr) < 0.01 * max_abs(Fr));
    CHECK(rms(F - Fr) < 0.001 * max_abs(Fr));
    spencer_family().simulate(th.data(), p, F.data(), J.data());  // the sensitivity path steps alike
    CHECK(max_abs(F - Fr) < 0.01 * max_abs(Fr));
    CHECK(rms(F - Fr) < 0.001 * max_abs(Fr));
  }
}

TEST_CASE("with projected steps the explicit sensitivities still equal the automatic-differentiation ones") {
  // The projection is part of the discrete model, so both Jacobians are its
  // exact derivative: a projected z has none, on both paths alike.
  SpencerIntegration jets;
  jets.explicit_sensitivities = false;
  const auto by_jets = make_spencer_family(jets);
  const Sine s = fast_reversals(71.0);
  const SamplePath p = s.path();
  const Eigen::Index n = p.outputs();
  Eigen::VectorXd F1(n), F2(n);
  Eigen::MatrixXd J1(n, 8), J2(n, 8);
  spencer_family().simulate(kNegativeR.data(), p, F1.data(), J1.data());
  by_jets->simulate(kNegativeR.data(), p, F2.data(), J2.data());
  CHECK(max_abs(F1 - F2) <= 1e-9 * max_abs(F2));
  for (int j = 0; j < 8; ++j) {
    INFO("parameter " << j);
    CHECK(max_abs(J1.col(j) - J2.col(j)) <= 1e-9 * std::max(1.0, max_abs(J2.col(j))));
  }
}

TEST_CASE("explicit SDIRK sensitivities equal the automatic-differentiation ones") {
  // Both differentiate the same discrete steps (implicit function theorem at
  // each converged stage), so they agree to rounding: 1e-9 of each column.
  SpencerIntegration jets;
  jets.explicit_sensitivities = false;
  const auto by_jets = make_spencer_family(jets);
  const Family& fast = spencer_family();
  for (const auto& th : {kTypical, k1997}) {
    const Sine s = sine(1000.0, 1.25);
    const SamplePath p = s.path(250);
    const Eigen::Index n = p.outputs();
    Eigen::VectorXd F1(n), F2(n);
    Eigen::MatrixXd J1(n, 8), J2(n, 8);
    fast.simulate(th.data(), p, F1.data(), J1.data());
    by_jets->simulate(th.data(), p, F2.data(), J2.data());
    CHECK(max_abs(F1 - F2) <= 1e-9 * max_abs(F2));
    for (int j = 0; j < 8; ++j) {
      INFO("parameter " << j);
      CHECK(max_abs(J1.col(j) - J2.col(j)) <= 1e-9 * std::max(1.0, max_abs(J2.col(j))));
    }
  }
}

TEST_CASE("a varying current's Jacobian on two threads is the one-thread Jacobian, bit for bit") {
  // Two threads hand the stage states from the one that solves them to the
  // one that carries the columns, through a ring of 4 096 states: 6 s of
  // fast reversals at 3 kHz at a sharp transition (A = 47 /mm, several
  // SDIRK steps per sample) pass 5.4·10⁵ states through it, 132 times round.
  // (With one usable core the one-thread path runs twice: equal too.)
  Sine s = fast_reversals(3.7);
  const Eigen::Index reps = 6, n1 = s.x.size();
  Sine longer{Eigen::VectorXd(reps * n1), Eigen::VectorXd(reps * n1), s.dt};
  for (Eigen::Index r = 0; r < reps; ++r) {
    longer.x.segment(r * n1, n1) = s.x;
    longer.v.segment(r * n1, n1) = s.v;
  }
  Eigen::VectorXd current(longer.x.size());
  for (Eigen::Index k = 0; k < current.size(); ++k) current[k] = (k / 150) % 3 == 0 ? 0.0 : 0.5 * ((k / 150) % 3);
  FamilyModel m;
  m.family = &spencer_family();
  for (std::size_t j = 0; j < k1997.size(); ++j) {
    m.coefficients.push_back({j == 0 ? std::log(k1997[j]) : k1997[j], j == 0 ? 0.0 : 0.1 * k1997[j]});
    m.log_link.push_back(j == 0);
  }
  SamplePath p = longer.path(300);
  p.current_a = current.data();
  const Eigen::Index n = p.outputs();
  const int q = m.coefficient_count() + 1;
  Eigen::VectorXd F1(n), F2(n);
  Eigen::MatrixXd J1(n, q), J2(n, q);
  p.threads = 1;
  spencer_family().simulate_model(m, 190.0, p, F1.data(), J1.data());
  p.threads = 2;
  spencer_family().simulate_model(m, 190.0, p, F2.data(), J2.data());
  REQUIRE(F1.allFinite());
  REQUIRE(J1.allFinite());
  CHECK((F1.array() == F2.array()).all());
  CHECK((J1.array() == J2.array()).all());
}

TEST_CASE("a velocity reversal inside a sample interval is stepped by the travel to the turn and back") {
  // At 3 kHz a 2 m/s white-noise record reverses within one sample: the
  // displacement nets ~0.001 mm of a 0.01–0.03 mm travel. Stepped by the net
  // displacement, a sharp z (A ≈ 50 /mm, the published-1997 case) crossed
  // its switch in one step, whose stage equations then had roots outside
  // [−1, 1] only. Against CVODES at the samples right after a reversal:
  const std::vector<double>& th = GENERATE(k1997, kNegativeR);
  const Sine s = fast_reversals(71.0);
  const SamplePath p = s.path();
  Eigen::VectorXd F(p.outputs());
  spencer_family().simulate(th.data(), p, F.data(), nullptr);
  const Eigen::VectorXd Fr = cvodes_force(th, p);
  double worst = 0.0;
  int reversals = 0;
  for (Eigen::Index k = 1; k < p.size; ++k)
    if (s.v[k - 1] * s.v[k] < 0) {
      ++reversals;
      worst = std::max(worst, std::abs(F[k] - Fr[k]));
    }
  // Measured 0.20 % (1997) and 0.42 % (r < 0) of peak; by the net
  // displacement (and A·Δx ≤ 0.3, half the steps' size now) 0.62 % and 3.4 %:
  // 0.5 % fails both.
  REQUIRE(reversals > 100);
  CHECK(worst < 0.005 * max_abs(Fr));
}

TEST_CASE("a reversal whose turn rounds onto an interval's end is stepped as one piece") {
  // v from +100 to −1e-20 mm/s: v0/(v0 − v1) rounds to 1, so a second piece
  // would have zero length (and a zero step to divide by).
  const double fs = 3000.0;
  Eigen::VectorXd x(4), v(4);
  v << 100.0, -1e-20, -100.0, -100.0;
  x << 0.0, 100.0 / (2 * fs), 100.0 / (2 * fs) - 100.0 / (2 * fs), -100.0 / fs;
  const SamplePath p{x.data(), v.data(), x.size(), 0, 1.0 / fs};
  for (const auto* th : {&k1997, &kNegativeR}) {
    Eigen::VectorXd F(p.outputs()), J(p.outputs() * 8);
    spencer_family().simulate(th->data(), p, F.data(), nullptr);
    CHECK(F.allFinite());
    spencer_family().simulate(th->data(), p, F.data(), J.data());
    CHECK(F.allFinite());
    CHECK(J.allFinite());
  }
}
