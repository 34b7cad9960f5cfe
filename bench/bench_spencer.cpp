// Integrators of the Spencer family measured against the tight-tolerance
// CVODES reference: force and Jacobian accuracy and the time of one
// force+Jacobian simulation, on a 37 000-sample band-limited random stroke
// at 3 kHz and on a 4 Hz, 4 mm sine at 1 kHz and 200 Hz, at Spencer et al.
// (1997) parameters converted to mrid's units and gauge.
// Usage: bench_spencer [voltage, default 1 V]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/heap.h"
#include "model/spencer/spencer.h"

using namespace mrid;

namespace {

struct Path {
  std::string name;
  Eigen::VectorXd x, v;
  double dt;
  SamplePath view() const { return {x.data(), v.data(), x.size(), 0, dt}; }
};

// A sum of random-phase sines from 0.2 to 20 Hz (flat amplitude), scaled to
// ±5 mm: band-limited random displacement with its exact velocity.
Path random_path(double fs, double seconds) {
  std::mt19937_64 rng(1997);
  std::uniform_real_distribution<double> phase(0.0, 2 * M_PI);
  const auto n = static_cast<Eigen::Index>(std::lround(fs * seconds));
  Path p{"random ±5 mm ≤20 Hz @3 kHz", Eigen::VectorXd::Zero(n), Eigen::VectorXd::Zero(n), 1.0 / fs};
  for (double f = 0.2; f <= 20.0; f += 0.2) {
    const double w = 2 * M_PI * f, ph = phase(rng);
    for (Eigen::Index k = 0; k < n; ++k) {
      p.x[k] += std::sin(w * k / fs + ph);
      p.v[k] += w * std::cos(w * k / fs + ph);
    }
  }
  const double s = 5.0 / p.x.cwiseAbs().maxCoeff();
  p.x *= s;
  p.v *= s;
  return p;
}

Path sine_path(double fs, double seconds) {
  const auto n = static_cast<Eigen::Index>(std::lround(fs * seconds));
  const double w = 2 * M_PI * 4.0;
  Path p{"sine 4 Hz 4 mm @" + std::to_string(static_cast<int>(fs)) + " Hz", Eigen::VectorXd(n),
         Eigen::VectorXd(n), 1.0 / fs};
  for (Eigen::Index k = 0; k < n; ++k) {
    p.x[k] = 4.0 * std::sin(w * k / fs);
    p.v[k] = 4.0 * w * std::cos(w * k / fs);
  }
  return p;
}

// Spencer et al. (1997), Table 1 (cm, V), in mm and the saturation gauge:
// z = z_sat·ζ with z_sat = √(A/(β+γ)), so A' = A/z_sat, α' = α·z_sat.
std::vector<double> spencer_1997(double volts) {
  const double gamma = 363e-2, beta = 363e-2, A = 301.0;  // γ, β in 1/mm²
  const double zsat = std::sqrt(A / (beta + gamma));       // mm
  const double alpha = (140.0 + 695.0 * volts) / 10.0;      // N/mm
  const double c0 = (21.0 + 3.5 * volts) / 10.0, c1 = (283.0 + 2.95 * volts) / 10.0;
  const double k0 = 46.9 / 10.0, k1 = 5.0 / 10.0, x0 = 143.0;
  return {A / zsat, (gamma - beta) * zsat / (A / zsat), alpha * zsat, c0, c1, k0, k1, -k1 * x0};
}

struct Result {
  Eigen::VectorXd F;
  Eigen::MatrixXd J;
  double seconds;
};

Result run(const Family& f, const std::vector<double>& th, const Path& p, int repeats) {
  Result r{Eigen::VectorXd(p.x.size()), Eigen::MatrixXd(p.x.size(), f.parameter_count()), 1e300};
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f.simulate(th.data(), p.view(), r.F.data(), r.J.data());
    r.seconds = std::min(r.seconds, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return r;
}

// Largest error relative to the reference's largest value, per column.
double rel_err(const Eigen::VectorXd& a, const Eigen::VectorXd& ref) {
  return (a - ref).cwiseAbs().maxCoeff() / std::max(ref.cwiseAbs().maxCoeff(), 1e-300);
}

// The RMS of the error relative to the reference's RMS: the fit's measure
// (isolated spikes at velocity reversals weigh little in a least-squares fit).
double rms_err(const Eigen::VectorXd& a, const Eigen::VectorXd& ref) {
  return (a - ref).norm() / std::max(ref.norm(), 1e-300);
}

void compare(const std::string& label, const Result& r, const Result& ref) {
  const char* names[] = {"A", "r", "alpha", "c0", "c1", "k0", "k1", "f0"};
  double jmax = 0.0, jrms = 0.0;
  int worst = 0;
  for (Eigen::Index j = 0; j < ref.J.cols(); ++j) {
    if (rel_err(r.J.col(j), ref.J.col(j)) > jmax) worst = static_cast<int>(j);
    jmax = std::max(jmax, rel_err(r.J.col(j), ref.J.col(j)));
    jrms = std::max(jrms, rms_err(r.J.col(j), ref.J.col(j)));
  }
  std::printf("  %-20s %8.3f s | force max %.1e (%.3g N) rms %.1e | Jacobian max %.1e (%s) rms %.1e\n",
              label.c_str(), r.seconds, rel_err(r.F, ref.F), (r.F - ref.F).cwiseAbs().maxCoeff(),
              rms_err(r.F, ref.F), jmax, names[worst], jrms);
}

}  // namespace

int main(int argc, char** argv) {
  mrid::prepare_heap();  // as mrid's main: the heap the commands run with
  const double volts = argc > 1 ? std::atof(argv[1]) : 1.0;
  const std::vector<double> th = spencer_1997(volts);
  std::printf("Spencer 1997 at %.2f V in mrid units: A %.4g r %.3g alpha %.4g c0 %.4g c1 %.4g k0 %.4g k1 %.4g f0 %.4g\n",
              volts, th[0], th[1], th[2], th[3], th[4], th[5], th[6], th[7]);
  std::printf("errors: max |Δ| / max |reference| (force, worst Jacobian column); time of one force+Jacobian\n");
  for (const Path& p : {random_path(3000.0, 12.3), sine_path(1000.0, 12.3), sine_path(200.0, 12.3)}) {
    std::printf("%s, %ld samples\n", p.name.c_str(), static_cast<long>(p.x.size()));
    SpencerIntegration ref_i{SpencerIntegration::Method::kCvodes, 0, 0, 0, true, spencer_cvodes_reference()};
    const Result ref = run(*make_spencer_family(ref_i), th, p, 1);
    std::printf("  %-28s %9.4f s   max |F| %.4g N\n", "CVODES reference 1e-10", ref.seconds, ref.F.cwiseAbs().maxCoeff());
    for (double rtol : {1e-6}) {
      SpencerIntegration c{SpencerIntegration::Method::kCvodes, 0, 0, 0, true, {}};
      c.cvodes.rtol = rtol;
      c.cvodes.atol = rtol * 1e-2;
      char label[64];
      std::snprintf(label, sizeof label, "CVODES rtol %.0e", rtol);
      compare(label, run(*make_spencer_family(c), th, p, 1), ref);
    }
    for (double rate : {1.0, 4000.0, 8000.0, 16000.0, 32000.0}) {
      SpencerIntegration s{SpencerIntegration::Method::kSdirk, rate, 0, 0, true, {}};
      const int k = std::max(1, static_cast<int>(std::ceil(rate * p.dt - 1e-9)));
      char label[64];
      std::snprintf(label, sizeof label, "SDIRK2 %d substep%s", k, k > 1 ? "s" : "");
      compare(label, run(*make_spencer_family(s), th, p, 3), ref);
    }
  }
}
