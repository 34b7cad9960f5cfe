// The Spencer family. Its internal state (u = x − y, z) has no exact step and
// is stiff at realistic parameters (eigenvalues ~1e4 1/s against sample rates
// of 200–3000 Hz), so it is stepped with an L-stable 2-stage SDIRK (Alexander
// 1977, γ = 1 − 1/√2, stiffly accurate, order 2): A-stability alone (the
// trapezoidal rule) would let the fast mode ring at λ·h ≫ 1. Newton on the
// 2×2 stage equations runs in double; with Jets one more Newton step with
// the converged matrix gives the derivative part exactly (implicit function
// theorem), so the Jacobian is that of the discrete simulation.
#include "model/spencer/spencer.h"

#include <ceres/jet.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <thread>
#include <type_traits>
#include <vector>

#include "model/boucwen/family.h"
#include "core/parallel.h"
#include "model/family/interval.h"
#include "model/family/shared_least_squares.h"
#include "model/family/state_space.h"
#include "model/family/varying.h"
#include "model/spencer/equations.h"

namespace mrid {

namespace {

using namespace spencer;
using Jet = ceres::Jet<double, kParams>;

constexpr double kGamma = 0.29289321881345248;  // 1 − 1/√2


inline double value_of(double t) { return t; }
inline double value_of(const Jet& t) { return t.a; }

// d = M⁻¹·r for the stage matrix M = I − gh·∂f/∂(u, z).
struct StageMatrix {
  double m00, m01, m10, m11, inv_det;
  StageMatrix(const Linearization& L, double gh)
      : m00(1 - gh * L.w_u), m01(-gh * L.w_z), m10(-gh * L.g_u), m11(1 - gh * L.g_z),
        inv_det(1.0 / (m00 * m11 - m01 * m10)) {}
  template <class T>
  void solve(const T& r0, const T& r1, T& d0, T& d1) const {
    d0 = (m11 * r0 - m01 * r1) * inv_det;
    d1 = (m00 * r1 - m10 * r0) * inv_det;
  }
};

// Y = base + gh·f(Y) at velocity v; Y holds the initial guess. The |w| kink
// can make plain Newton alternate between its two sides, so steps are
// halved once it has not converged in a few iterations.
template <class T>
void solve_stage(const T* p, const Coefficients& c, const T* base, double v, double gh, T* Y) {
  const double b0 = value_of(base[0]), b1 = value_of(base[1]);
  double y0 = value_of(Y[0]), y1 = value_of(Y[1]);
  for (int it = 0; it < 60; ++it) {
    const Linearization L = linearize_state(c, y0, y1, v);
    double d0, d1;
    StageMatrix(L, gh).solve(y0 - b0 - gh * L.w, y1 - b1 - gh * L.g, d0, d1);
    const double damping = it < 8 ? 1.0 : 0.5;
    y0 -= damping * d0;
    y1 -= damping * d1;
    // Not looser: stopping at 1e-9 saved 5 % of the iterations and left the
    // fits alone, but a sharp model's 10 s held-out prediction (Spencer et
    // al.'s parameters, white noise) went from 2.4 % to 8.6 % of peak.
    if (std::abs(d0) <= 1e-13 * (1 + std::abs(y0)) && std::abs(d1) <= 1e-13) break;
  }
  if constexpr (std::is_same_v<T, double>) {
    Y[0] = y0;
    Y[1] = y1;
  } else {
    const StageMatrix M(linearize_state(c, y0, y1, v), gh);
    const T u(y0), z(y1);
    const T w = relative_velocity(p, u, z, T(v));
    T d0, d1;
    M.solve(u - base[0] - gh * w, z - base[1] - gh * z_rate(p, z, w), d0, d1);
    Y[0] = u - d0;
    Y[1] = z - d1;
  }
}

// One sample interval in ⌈rate·dt⌉ SDIRK steps, ẋ linear across it.
// SDIRK steps for one sample interval: enough that none moves the displacement
// by more than `mm` (the error lives where z switches, over a relative travel
// of ~1/A, so it follows the travel per step, not the time step), and at least
// rate·dt of them when a rate is set.
// With a sharp transition the travel per step must shrink with it too: at
// A = 47 /mm (Spencer et al.'s published z) 0.03 mm steps (A·Δx = 1.4) left
// the stage Newton unconverged on fast reversals, and a fitted model
// predicted 3 s of a record 47 % off that 0.005 mm steps predict within
// 1.6 %; A·Δx ≤ `a_travel`. That was with reversals' steps counted by their
// net displacement (below), at 0.3; with the travel counted, 0.6 is 5× more
// accurate than that was at fast reversals (against CVODES, 2.4 m/s: worst
// 0.65 against 3.4–4.4 % of peak, RMS 0.05 against 0.2–0.3 %; 0.3 would give
// 0.21 and 0.016 %) and fits the published-1997 white-noise case in half the
// time, its held-out prediction the same to 0.001 % of peak.
// At most 200 steps per piece of a sample interval (one piece, or two where
// the velocity reverses: below): a model whose z switches within 1/60 of a
// sample's travel (A·Δx > 60) is stepped more coarsely there. No record
// resolves such a transition; it is where a solver's trial steps wander
// (A = 3·10⁵ /mm on a synthetic tanh campaign, 1000 steps per sample, one
// run's fit 33 s), not where fits end (on the real sine campaign 99.98 % of
// the intervals need fewer than 28).
constexpr int kMaxSubsteps = 200;

// The travel is the distance covered, not the net displacement, and no step
// straddles a velocity reversal: where the velocity changes sign inside an
// interval (v linear in time) the way to the turn and the way back are
// stepped as two pieces, each by its own travel ½·|v|·t. Counted by the net
// displacement in one piece, a reversal at 3 kHz from +70 to −64 mm/s (0.001
// of a 0.011 mm travel) was one step across the switch of a sharp z
// (A = 52 /mm, the published-1997 white-noise case), whose stage equations
// then had roots outside [−1, 1] only — z = 1.23 or −2.63, projected to ±1 —
// between which θ's last digits chose: the force there jumped by 1 600 N and
// the fit's cost by 0.15 %.
struct StepRule {
  double mm, rate_hz, a_travel;
  // step(dt, v0, v1, count) for each piece of interval k (into sample k).
  template <class Step>
  void pieces(const SamplePath& path, Eigen::Index k, double A, Step&& step) const {
    pieces(Interval{path.step_s(k), path.x_mm[k - 1], path.x_mm[k], path.v_mm_s[k - 1], path.v_mm_s[k]}, A, step);
  }
  template <class Step>
  void pieces(const Interval& iv, double A, Step&& step) const {
    const double dt = iv.dt_s, v0 = iv.v0_mm_s, v1 = iv.v1_mm_s;
    const double turn = v0 * v1 < 0.0 ? turn_time(dt, v0, v1) : 0.0;
    // One piece also where the turn rounds onto an end (|v1| ≪ |v0|): a piece
    // of zero length would divide by its zero step.
    if (!(turn > 0.0 && turn < dt))
      return step(dt, v0, v1, count(dt, std::abs(iv.x1_mm - iv.x0_mm), A));
    step(turn, v0, 0.0, count(turn, 0.5 * std::abs(v0) * turn, A));
    step(dt - turn, 0.0, v1, count(dt - turn, 0.5 * std::abs(v1) * (dt - turn), A));
  }
  int count(double dt, double travel_mm, double A) const {
    double step = mm;
    if (a_travel > 0 && A > 0) step = step > 0 ? std::min(step, a_travel / A) : a_travel / A;
    const double by_travel = step > 0 ? travel_mm / step : 0.0;
    return std::clamp(static_cast<int>(std::ceil(std::max(by_travel, rate_hz * dt) - 1e-9)), 1, kMaxSubsteps);
  }
};

// z ∈ [−1, 1] is invariant while γ ≥ 0 (r ≥ −1): at z = ±1, ż is zero or
// points back inside. A step that overshoots it where β > γ (r < 0) lands
// where ż grows like z² and the state runs away: one such step, on a 2 m/s
// stretch of a white-noise record, took a fitted model's prediction of the
// next 10 s from 2 % to 10.5 % of peak (20 000 N off for 20 ms; steps 10×
// finer, or CVODES, stay within the interval there). So a step's z is
// projected back onto the interval, which leaves every step that stays in it
// untouched; a projected z does not depend on θ. Below r = −1 (γ < 0) the
// interval is not invariant and nothing is projected: the force may jump
// where a trial step takes r across −1 on a step that overshoots (no fit
// ends there: z then grows without bound on every loading reversal).
inline bool z_bounded(const double* p) { return p[kR] >= -1.0; }

template <class T>
bool project_z(T& z) {
  if (!(std::abs(value_of(z)) > 1.0)) return false;  // NaN stays NaN
  z = T(value_of(z) > 0 ? 1.0 : -1.0);
  return true;
}

// Newton's first guess for a stage: the state extrapolated along the last
// step's rate (2.88 → 2.61 iterations per stage on a white-noise fit), z
// kept inside [−1, 1]. Only a guess: where z may leave the interval (r < −1,
// trial steps of a fit) an unclamped one ran away, and Spencer's
// cross-validation on fixtures/real took 10.4 s instead of 7.8.
double guess_z(double z) { return std::clamp(z, -1.0, 1.0); }

// The guesses for one step's two stages: the first from the last step's
// rates, the second from the first stage's state (at γh) extrapolated to h.
struct StepRates {
  double du_dt = 0.0, dz_dt = 0.0;
  void first_stage(double u, double z, double h, double& u1, double& z1) const {
    u1 = u + kGamma * h * du_dt;
    z1 = guess_z(z + kGamma * h * dz_dt);
  }
  static void second_stage(double u, double z, double u1, double z1, double& u2, double& z2) {
    u2 = u + (u1 - u) / kGamma;
    z2 = guess_z(z + (z1 - z) / kGamma);
  }
  void took(double u, double z, double u2, double z2, double h) {
    du_dt = (u2 - u) / h;
    dz_dt = (z2 - z) / h;
  }
};

template <class T>
void step_interval(const T* p, const double* pv, T* s, StepRates& rate, double dt, double v0, double v1, int k) {
  const double h = dt / k;
  const Coefficients c(pv);
  const bool bounded = z_bounded(pv);
  for (int j = 0; j < k; ++j) {
    const double va = v0 + (v1 - v0) * (j + kGamma) / k, vb = v0 + (v1 - v0) * (j + 1.0) / k;
    const double u0 = value_of(s[0]), z0 = value_of(s[1]);
    double g0, g1;
    rate.first_stage(u0, z0, h, g0, g1);
    T Y1[2] = {T(g0), T(g1)};
    solve_stage(p, c, s, va, kGamma * h, Y1);
    // f(Y1) = (Y1 − s)/(γh) exactly at the stage solution: no evaluation.
    const double e = (1 - kGamma) / kGamma;
    const T base[2] = {s[0] + e * (Y1[0] - s[0]), s[1] + e * (Y1[1] - s[1])};
    StepRates::second_stage(u0, z0, value_of(Y1[0]), value_of(Y1[1]), g0, g1);
    T Y2[2] = {T(g0), T(g1)};
    solve_stage(p, c, base, vb, kGamma * h, Y2);
    rate.took(u0, z0, value_of(Y2[0]), value_of(Y2[1]), h);
    s[0] = Y2[0];
    s[1] = Y2[1];
    if (bounded) project_z(s[1]);
  }
}

// theta(k, mid): the parameters at sample k, or over the interval into it.
template <class T, class Theta, class Sink>
void run_sdirk(Theta&& theta, const SamplePath& path, const StepRule& rule, Sink&& sink) {
  double pv[kParams];
  T s[2] = {T(0.0), T(0.0)};  // rest: y = x, z = 0
  StepRates rate;
  for (Eigen::Index k = 0; k < path.size; ++k) {
    if (k > 0) {
      const T* p = theta(k, true);
      for (int i = 0; i < kParams; ++i) pv[i] = value_of(p[i]);
      rule.pieces(path, k, pv[kA], [&](double dt, double v0, double v1, int count) {
        step_interval(p, pv, s, rate, dt, v0, v1, count);
      });
    }
    if (k < path.prelude) continue;
    const T* p = theta(k, false);
    const T w = relative_velocity(p, s[0], s[1], T(path.v_mm_s[k]));
    sink(k - path.prelude, force(p, w, path.x_mm[k], path.v_mm_s[k]));
  }
}

template <class T>
auto fixed(const T* theta) {
  return [theta](Eigen::Index, bool) { return theta; };
}

// The same stepping in double with the sensitivities carried explicitly:
// at a converged stage Y = base + γh·f(Y), the implicit function theorem gives
// dY/dθ = M⁻¹·(dbase/dθ + γh·∂f/∂θ), M = I − γh·∂f/∂Y — exactly what the
// Jet version computes, without evaluating f in 8-lane Jets (4× faster).
struct Sensitive {
  double u = 0.0, z = 0.0;
  double du[kParams] = {}, dz[kParams] = {};
};

// The stage's state (Newton in double; Y's u and z hold the guess).
template <class S>
void solve_state(const double* p, const Coefficients& c, const S& base, double v, double gh, S& Y) {
  double y[2] = {Y.u, Y.z};
  const double b[2] = {base.u, base.z};
  solve_stage(p, c, b, v, gh, y);
  Y.u = y[0];
  Y.z = y[1];
}

// The stage's state and the linearisation there that its sensitivities need.
template <class S>
Linearization solve_stage_state(const double* p, const Coefficients& c, const S& base, double v, double gh, S& Y) {
  solve_state(p, c, base, v, gh, Y);
  return linearize(p, c, Y.u, Y.z, v);
}

void sensitive_stage(const double* p, const Coefficients& c, const Sensitive& base, double v, double gh,
                     Sensitive& Y) {
  const Linearization L = solve_stage_state(p, c, base, v, gh, Y);
  const StageMatrix M(L, gh);
  for (int i = 0; i < kParams; ++i)
    M.solve(base.du[i] + gh * L.w_p[i], base.dz[i] + gh * L.g_p[i], Y.du[i], Y.dz[i]);
}

// The stages' states of one step, kept from step to step: a SensitiveQ is
// 1 KB, and copying (or zeroing) three of them per SDIRK step cost more than
// the few columns a thread carries.
template <class S>
struct StageStates {
  S y1, base, y2;
  StepRates rate;
};

// One sample interval in k SDIRK steps carrying the sensitivity columns
// lo … hi−1; stage(base, v, γh, Y) solves one stage with its sensitivities
// (Y's u and z hold the initial guess; it writes Y's columns lo … hi−1);
// `bounded`: z is projected onto [−1, 1] (z_bounded).
template <class S, class Stage>
void sensitive_steps(S& s, StageStates<S>& w, double dt, double v0, double v1, int k, int lo, int hi,
                     bool bounded, Stage&& stage) {
  const double h = dt / k, c = (1 - kGamma) / kGamma;
  for (int j = 0; j < k; ++j) {
    const double va = v0 + (v1 - v0) * (j + kGamma) / k, vb = v0 + (v1 - v0) * (j + 1.0) / k;
    w.rate.first_stage(s.u, s.z, h, w.y1.u, w.y1.z);
    stage(s, va, kGamma * h, w.y1);
    w.base.u = s.u + c * (w.y1.u - s.u);
    w.base.z = s.z + c * (w.y1.z - s.z);
    for (int i = lo; i < hi; ++i) {
      w.base.du[i] = s.du[i] + c * (w.y1.du[i] - s.du[i]);
      w.base.dz[i] = s.dz[i] + c * (w.y1.dz[i] - s.dz[i]);
    }
    StepRates::second_stage(s.u, s.z, w.y1.u, w.y1.z, w.y2.u, w.y2.z);
    stage(w.base, vb, kGamma * h, w.y2);
    w.rate.took(s.u, s.z, w.y2.u, w.y2.z, h);
    s.u = w.y2.u;
    s.z = w.y2.z;
    const bool projected = bounded && project_z(s.z);
    for (int i = lo; i < hi; ++i) {
      s.du[i] = w.y2.du[i];
      s.dz[i] = projected ? 0.0 : w.y2.dz[i];
    }
  }
}

void sensitive_interval(const double* p, const Coefficients& c, Sensitive& s, StageStates<Sensitive>& w,
                        double dt, double v0, double v1, int k) {
  sensitive_steps(s, w, dt, v0, v1, k, 0, kParams, z_bounded(p),
                  [p, &c](const Sensitive& base, double v, double gh, Sensitive& Y) {
    sensitive_stage(p, c, base, v, gh, Y);
  });
}

void run_sdirk_sensitivities(const double* p, const SamplePath& path, const StepRule& rule, double* F, double* J) {
  Sensitive s;
  StageStates<Sensitive> w;
  const Coefficients c(p);
  const Eigen::Index n = path.outputs();
  for (Eigen::Index k = 0; k < path.size; ++k) {
    if (k > 0)
      rule.pieces(path, k, p[kA], [&](double dt, double v0, double v1, int count) {
        sensitive_interval(p, c, s, w, dt, v0, v1, count);
      });
    if (k < path.prelude) continue;
    const double v = path.v_mm_s[k], x = path.x_mm[k];
    const Linearization L = linearize(p, c, s.u, s.z, v);
    const Eigen::Index o = k - path.prelude;
    F[o] = force(p, L.w, x, v);
    // F = c1·(v − w) + k1·x + f0 with w(u, z; θ).
    for (int i = 0; i < kParams; ++i)
      J[i * n + o] = -p[kC1] * (L.w_u * s.du[i] + L.w_z * s.dz[i] + L.w_p[i]);
    J[kC1 * n + o] += v - L.w;
    J[kK1 * n + o] += x;
    J[kF0 * n + o] += 1.0;
  }
}

// The same with parameters that follow a varying current: sensitivities to
// the joint model's coefficients and η (VaryingTheta's columns), the
// parameters' own partials chained through ∂θ/∂q at each stage.
constexpr int kMaxColumns = 64;  // 8 parameters × degree ≤ 6 (the manifest's limit) + η

struct SensitiveQ {
  double u = 0.0, z = 0.0;
  std::array<double, kMaxColumns> du{}, dz{};
};

struct VaryingStep {
  const VaryingTheta& vt;
  VaryingTheta::Point point;  // θ over the interval, at the coil's current there
  int lo, hi;                 // the columns carried
};

// Y's columns, given its state (Y.u, Y.z) and the linearisation there.
void stage_columns_q(const Linearization& L, const VaryingStep& st, const SensitiveQ& base, double gh,
                     SensitiveQ& Y) {
  const StageMatrix M(L, gh);
  double wq[kMaxColumns], gq[kMaxColumns];
  st.vt.chain(st.point, L.w_p, wq);
  st.vt.chain(st.point, L.g_p, gq);
  for (int i = st.lo; i < st.hi; ++i) M.solve(base.du[i] + gh * wq[i], base.dz[i] + gh * gq[i], Y.du[i], Y.dz[i]);
}

void sensitive_stage_q(const double* p, const Coefficients& c, const VaryingStep& st, const SensitiveQ& base,
                       double v, double gh, SensitiveQ& Y) {
  stage_columns_q(solve_stage_state(p, c, base, v, gh, Y), st, base, gh, Y);
}

// The stage states of one simulation, handed from the thread that solves
// them to the one that carries the sensitivities: a single-producer,
// single-consumer ring. The consumer runs the same loop and knows how many
// states to take. Positions are published in batches, so that the two cores
// do not trade a cache line for every state.
class StageStream {
 public:
  void push(double u, double z) {
    if (written_ == free_until_) wait_for_room();
    ring_[written_ & kMask] = {u, z};
    if ((++written_ & (kBatch - 1)) == 0) published_.store(written_, std::memory_order_release);
  }
  // The producer's last states, however few.
  void flush() { published_.store(written_, std::memory_order_release); }
  void pop(double& u, double& z) {
    if (read_ == available_until_) wait_for_states();
    const auto& state = ring_[read_ & kMask];
    u = state[0];
    z = state[1];
    if ((++read_ & (kBatch - 1)) == 0) consumed_.store(read_, std::memory_order_release);
  }
  // Either side gives up (an exception): the other stops waiting.
  void abandon() { abandoned_.store(true, std::memory_order_release); }
  struct Abandoned {};

 private:
  // 64 KiB of states (in the cores' L2 caches), 16 batches: a full ring
  // holds only published batches, so the producer never waits on states it
  // has not yet published.
  static constexpr std::size_t kCapacity = std::size_t{1} << 12, kMask = kCapacity - 1, kBatch = 256;
  static_assert(kCapacity % kBatch == 0 && (kBatch & (kBatch - 1)) == 0);
  void wait_for_room() {
    for (int spins = 0;; ++spins) {
      free_until_ = consumed_.load(std::memory_order_acquire) + kCapacity;
      if (written_ != free_until_) return;
      pause(spins);
    }
  }
  void wait_for_states() {
    for (int spins = 0;; ++spins) {
      available_until_ = published_.load(std::memory_order_acquire);
      if (read_ != available_until_) return;
      pause(spins);
    }
  }
  void pause(int spins) const {
    if (abandoned_.load(std::memory_order_acquire)) throw Abandoned{};
    if (spins > 64) std::this_thread::yield();
  }

  std::vector<std::array<double, 2>> ring_ = std::vector<std::array<double, 2>>(kCapacity);
  alignas(64) std::size_t written_ = 0, free_until_ = kCapacity;  // the producer's
  alignas(64) std::size_t read_ = 0, available_until_ = 0;        // the consumer's
  alignas(64) std::atomic<std::size_t> published_{0};
  alignas(64) std::atomic<std::size_t> consumed_{0};
  alignas(64) std::atomic<bool> abandoned_{false};
};

// How a sensitivity pass gets its stages' states: each solved where the
// pass runs (kSolve), solved and handed on (kSolveAndSend, no columns
// carried), or taken from the thread that solves them (kReceive).
enum class StageSource { kSolve, kSolveAndSend, kReceive };

void sensitive_interval_q(const double* p, const VaryingStep& st, SensitiveQ& s, StageStates<SensitiveQ>& w,
                          double dt, double v0, double v1, int k, StageSource source, StageStream* stream) {
  const Coefficients c(p);
  sensitive_steps(s, w, dt, v0, v1, k, st.lo, st.hi, z_bounded(p),
                  [p, &c, &st, source, stream](const SensitiveQ& base, double v, double gh, SensitiveQ& Y) {
                    switch (source) {
                      case StageSource::kSolve:
                        return sensitive_stage_q(p, c, st, base, v, gh, Y);
                      case StageSource::kSolveAndSend:
                        solve_state(p, c, base, v, gh, Y);
                        return stream->push(Y.u, Y.z);
                      case StageSource::kReceive:
                        stream->pop(Y.u, Y.z);
                        return stage_columns_q(linearize(p, c, Y.u, Y.z, v), st, base, gh, Y);
                    }
                  });
}

// Columns lo … hi−1 of J (and F when given), the stages' states as `source`
// says (with kSolveAndSend only the states, sent on `stream`).
void run_varying_sensitivities(const VaryingTheta& vt, const LaggedCurrent& coil, const SamplePath& path,
                               const StepRule& rule, double* F, double* J, int lo, int hi,
                               StageSource source = StageSource::kSolve, StageStream* stream = nullptr) {
  SensitiveQ s;
  StageStates<SensitiveQ> w;
  double p[kParams];
  const Eigen::Index n = path.outputs();
  for (Eigen::Index k = 0; k < path.size; ++k) {
    if (k > 0) {
      const VaryingStep st{vt, vt.at(interval_mean(coil.u, k), interval_mean(coil.du_deta, k)), lo, hi};
      rule.pieces(path, k, st.point.theta[kA], [&](double dt, double v0, double v1, int count) {
        sensitive_interval_q(st.point.theta, st, s, w, dt, v0, v1, count, source, stream);
      });
    }
    if (k < path.prelude || source == StageSource::kSolveAndSend) continue;
    const VaryingTheta::Point at_k = vt.at(coil.u[k], coil.du_deta[k]);
    std::copy_n(at_k.theta, kParams, p);
    const double v = path.v_mm_s[k], x = path.x_mm[k];
    const Linearization L = linearize(p, s.u, s.z, v);
    const Eigen::Index o = k - path.prelude;
    if (F) F[o] = force(p, L.w, x, v);
    // F = c1·(v − w) + k1·x + f0: its partials at fixed state, chained.
    double fp[kParams];
    for (int i = 0; i < kParams; ++i) fp[i] = -p[kC1] * L.w_p[i];
    fp[kC1] += v - L.w;
    fp[kK1] += x;
    fp[kF0] += 1.0;
    double fq[kMaxColumns];
    vt.chain(at_k, fp, fq);
    for (int i = lo; i < hi; ++i) J[i * n + o] = fq[i] - p[kC1] * (L.w_u * s.du[i] + L.w_z * s.dz[i]);
  }
  if (stream && source == StageSource::kSolveAndSend) stream->flush();
}

// The Jacobian on two threads: one solves the states and hands them to the
// other, which carries every column. The solve is over half of a pass (36 000
// samples, 17 columns: 13.5 of 24 ms), so splitting the columns instead, with
// each thread solving the states itself, gained nothing on two cores. The
// same states, so the same numbers as on one thread.
void run_varying_sensitivities_pipelined(const VaryingTheta& vt, const LaggedCurrent& coil, const SamplePath& path,
                                         const StepRule& rule, double* F, double* J) {
  StageStream stream;
  parallel_for(2, 2, [&](std::size_t side) {
    try {
      if (side == 0) run_varying_sensitivities(vt, coil, path, rule, nullptr, nullptr, 0, 0,
                                               StageSource::kSolveAndSend, &stream);
      else run_varying_sensitivities(vt, coil, path, rule, F, J, 0, vt.columns(), StageSource::kReceive, &stream);
    } catch (const StageStream::Abandoned&) {
      // the other side's error is the one reported
    } catch (...) {
      stream.abandon();
      throw;
    }
  });
}

std::vector<ParameterSpec> specs() {
  const double inf = INFINITY;
  auto s = saturation_shape_specs();
  s.push_back({"alpha", "N", 0.0, inf, 3, false, true, "hysteretic force amplitude of the Bouc-Wen element"});
  s.push_back({"c0", "N·s/mm", 0.0, inf, 1, false, true, "viscous damping in parallel with the Bouc-Wen element (high speed)"});
  // c0 + c1 > 0 keeps ẏ defined; c1 is the low-speed roll-off dashpot.
  s.push_back({"c1", "N·s/mm", 1e-3, 1e4, 1, false, true, "dashpot in series (roll-off at low speed)"});
  s.push_back({"k0", "N/mm", 0.0, inf, 0, false, true, "stiffness in parallel with the Bouc-Wen element"});
  // k1 ≥ 0: an accumulator is a gas spring. Left free, k1 < 0 cancels a large
  // k0 (k0 = +106, k1 = −43 N/mm on a real sine; k0 = 33, k1 = −19 on a
  // synthetic white-noise record of k0 = 4.7, k1 = 0.5), a pair the data
  // within the window cannot tell from the truth but whose slow drift of y
  // predicts the next seconds 20–30 % off.
  s.push_back({"k1", "N/mm", 0.0, inf, 0, false, true, "accumulator stiffness"});
  s.push_back({"f0", "N", -inf, inf, 0, false, false, "force offset −k1·x0"});
  return s;
}

double peak(const double* a, Eigen::Index from, Eigen::Index to, double centre = 0.0) {
  double m = 0.0;
  for (Eigen::Index k = from; k < to; ++k) m = std::max(m, std::abs(a[k] - centre));
  return m;
}

class SpencerFamily final : public Family {
 public:
  explicit SpencerFamily(SpencerIntegration i) : integration_(i), parameters_(specs()) {}

  const std::string& name() const override { return name_; }
  const std::string& summary() const override { return summary_; }
  const std::string& gauge() const override { return gauge_; }
  const std::vector<ParameterSpec>& parameters() const override { return parameters_; }

  void simulate(const double* theta, const SamplePath& path, double* F, double* jacobian) const override {
    if (integration_.method == SpencerIntegration::Method::kCvodes)
      return simulate_spencer_cvodes(theta, path, F, jacobian, integration_.cvodes);
    const StepRule rate{integration_.substep_mm, integration_.substep_rate_hz, integration_.substep_a_travel};
    if (!jacobian) return run_sdirk<double>(fixed(theta), path, rate, [&](Eigen::Index k, double f) { F[k] = f; });
    if (integration_.explicit_sensitivities) return run_sdirk_sensitivities(theta, path, rate, F, jacobian);
    std::array<Jet, kParams> th;
    for (int i = 0; i < kParams; ++i) th[i] = Jet(theta[i], i);
    const Eigen::Index n = path.outputs();
    run_sdirk<Jet>(fixed(th.data()), path, rate, [&](Eigen::Index k, const Jet& f) {
      F[k] = f.a;
      for (int i = 0; i < kParams; ++i) jacobian[i * n + k] = f.v[i];
    });
  }

  // As StateSpaceFamily's: θ(u) per sample and interval; the Jacobian by
  // explicit sensitivities (or kParams Jet columns per pass).
  void simulate_model(const FamilyModel& model, double eta_per_s, const SamplePath& path, double* F,
                      double* jacobian) const override {
    const StepRule rate{integration_.substep_mm, integration_.substep_rate_hz, integration_.substep_a_travel};
    const LaggedCurrent c = lag_current(path.current_a, path.size, path.dt_s, eta_per_s);
    const VaryingTheta vt(model);
    if (!jacobian) {
      double th[kParams];
      return run_sdirk<double>(
          [&](Eigen::Index k, bool mid) {
            vt.values(mid ? interval_mean(c.u, k) : c.u[k], th);
            return static_cast<const double*>(th);
          },
          path, rate, [&](Eigen::Index k, double f) { F[k] = f; });
    }
    if (integration_.explicit_sensitivities && vt.columns() <= kMaxColumns) {
      // Two threads that spin while they wait: only where two cores are ours.
      if (std::min(path.threads, static_cast<int>(usable_cores())) >= 2)
        return run_varying_sensitivities_pipelined(vt, c, path, rate, F, jacobian);
      return run_varying_sensitivities(vt, c, path, rate, F, jacobian, 0, vt.columns());
    }
    Jet th[kParams];
    const Eigen::Index n = path.outputs();
    for (int q0 = 0; q0 < vt.columns(); q0 += kParams) {
      const int lanes = std::min<int>(kParams, vt.columns() - q0);
      run_sdirk<Jet>(
          [&](Eigen::Index k, bool mid) {
            if (mid) vt.jets(interval_mean(c.u, k), interval_mean(c.du_deta, k), q0, th);
            else vt.jets(c.u[k], c.du_deta[k], q0, th);
            return static_cast<const Jet*>(th);
          },
          path, rate, [&](Eigen::Index k, const Jet& f) {
            F[k] = f.a;
            for (int i = 0; i < lanes; ++i) jacobian[(q0 + i) * n + k] = f.v[i];
          });
    }
  }

  // The step state: u = x − y and z, then the last SDIRK step's rates
  // (StepRates: Newton's first guesses, carried as run_sdirk carries them).
  int step_state_size() const override { return 4; }
  const std::vector<std::string>& state_names() const override {
    static const std::vector<std::string> names{"u_mm", "z"};
    return names;
  }
  void rest_state(const double*, double* state) const override { std::fill_n(state, 4, 0.0); }
  void step_state(const double* theta, double* state, const Interval& iv) const override {
    if (integration_.method != SpencerIntegration::Method::kSdirk)
      throw std::logic_error("Spencer: stepping sample by sample is SDIRK's only");
    const StepRule rule{integration_.substep_mm, integration_.substep_rate_hz, integration_.substep_a_travel};
    StepRates rate{state[2], state[3]};
    rule.pieces(iv, theta[kA], [&](double dt, double v0, double v1, int count) {
      step_interval(theta, theta, state, rate, dt, v0, v1, count);
    });
    state[2] = rate.du_dt;
    state[3] = rate.dz_dt;
  }
  double state_force(const double* theta, const double* state, double x_mm, double v_mm_s) const override {
    return force(theta, relative_velocity(theta, state[0], state[1], v_mm_s), x_mm, v_mm_s);
  }

  std::vector<std::vector<double>> start_candidates(const SamplePath& path, const double* force,
                                                    double amplitude_mm) const override;
  std::vector<FamilyModel> model_start_candidates(const FamilyModel& layout, const SamplePath& path,
                                                  const double* force, double amplitude_mm) const override;

  // c1 → ∞ freezes y, so w = ẋ and F = α·z + c0·ẋ + (k0 + k1)·x + const: the
  // thesis model. Its fit with c1 = 100·c0 (ẏ carries 1 % of the force) is
  // the start closest to that limit the solver can move away from.
  const Family* nested() const override { return &boucwen_family(); }
  bool cheap_jacobian() const override {
    return integration_.method == SpencerIntegration::Method::kSdirk && integration_.explicit_sensitivities;
  }
  std::vector<double> embed(const std::vector<double>& bw) const override {
    // boucwen: A, r, c0, k0, alpha, f0
    return {bw[0], bw[1], bw[4], bw[2], 100.0 * std::max(bw[2], 0.01), std::max(bw[3], 0.0),
            std::min(bw[3], 0.0), bw[5]};
  }

 private:
  SpencerIntegration integration_;
  std::vector<ParameterSpec> parameters_;
  std::string name_ = "spencer";
  std::string summary_ =
      "F = c1·ẏ + k1·x + f0, ẏ = (α·z + c0·ẋ + k0·(x − y))/(c0 + c1), z Bouc-Wen in ẋ − ẏ "
      "(n = 2, Spencer et al. 1997)";
  std::string gauge_ =
      "z saturation fixed to 1 (A = β + γ, r = (γ − β)/A): α is the hysteretic force amplitude "
      "in N; x0 enters only as f0 = −k1·x0, so the offset is fitted, not x0. k0 and k1 act on "
      "x − y and x, which differ only by the slow drift of y: on a single sine they may be "
      "weakly identified (strongly correlated), as may the c0/c1 split when the stroke never "
      "reaches the low-speed roll-off";
};

// Start values by equation error: for a trial c1 the measured force gives
// ẏ = (F − f0)/c1 (k1·x neglected), so w = ẋ − ẏ and u = ∫w are known without
// integrating the stiff system; z then follows u exactly (the thesis model's
// Riccati step in u instead of x), and F = α·z + c0·w + k0·u + k1·x + f0 is
// linear in the remaining five. The grid is (A, r) × c1 around the
// force-to-speed ratio; the best by equation error are ranked by simulation.
// w = ẋ − ẏ with ẏ = (F − mean F)/c1 and u = ∫w, which depend on c1 alone,
// and z following u (the thesis model's Riccati step), which depends on the
// shape too: the equation error's regressors.
struct RelativeMotion {
  Eigen::VectorXd w, u;
};

RelativeMotion relative_motion(const SamplePath& path, const double* force, double c1) {
  const Eigen::Index n = path.outputs(), o = path.prelude;
  const double mean = Eigen::Map<const Eigen::VectorXd>(force, n).mean();
  RelativeMotion m{Eigen::VectorXd(n), Eigen::VectorXd(n)};
  for (Eigen::Index k = 0; k < n; ++k) m.w[k] = path.v_mm_s[o + k] - (force[k] - mean) / c1;
  m.u[0] = 0.0;
  for (Eigen::Index k = 1; k < n; ++k) m.u[k] = m.u[k - 1] + 0.5 * path.dt_s * (m.w[k - 1] + m.w[k]);
  return m;
}

// The second pass starts from the first's end state. Where it meets the
// first pass's z exactly, the rest of it would repeat the first pass step
// for step, so it stops there: the memory of z's start fades within a few
// reversals, and a start search runs this ~800 times over 9 000 samples.
Eigen::VectorXd z_along(const Eigen::VectorXd& u, double A, double r) {
  Eigen::VectorXd z(u.size());
  double zk = 0.0;
  for (int pass = 0; pass < 2; ++pass)
    for (Eigen::Index k = 0; k < u.size(); ++k) {
      if (k > 0) boucwen_z_step(A, r, zk, u[k] - u[k - 1]);
      if (pass == 1 && zk == z[k]) return z;
      z[k] = zk;
    }
  return z;
}

struct Trial {
  double ssr;
  std::vector<double> theta;
};

// v·Iᵐ for m = 0 … count − 1 over the span (the current is read only where
// count > 1: a constant-current path has none).
Eigen::MatrixXd times_powers(const Eigen::VectorXd& v, const SamplePath& path, int count) {
  Eigen::MatrixXd out(v.size(), count);
  Eigen::ArrayXd power = Eigen::ArrayXd::Ones(v.size());
  for (int m = 0; m < count; ++m) {
    if (m > 0) power *= Eigen::Map<const Eigen::ArrayXd>(path.current_a + path.prelude, v.size());
    out.col(m) = v.array() * power;
  }
  return out;
}

// The equation error's columns that do not depend on the shape (A, r):
// c0's w·Iᵐ (`dc` of them; one, w, at a constant current), ∫w, x and 1.
Eigen::MatrixXd shared_columns(const SamplePath& path, const RelativeMotion& motion, int dc) {
  const Eigen::Index n = path.outputs();
  Eigen::MatrixXd B(n, dc + 3);
  B << times_powers(motion.w, path, dc), motion.u, Eigen::Map<const Eigen::VectorXd>(path.x_mm + path.prelude, n),
      Eigen::VectorXd::Ones(n);
  return B;
}

Trial equation_error(const RelativeMotion& motion, const SharedColumnsLeastSquares& shared, double A, double r,
                     double c1) {
  Eigen::VectorXd c;
  const double ssr = shared.solve(z_along(motion.u, A, r), c);
  // f0 absorbs k0·u(0), unknown at the span's start.
  return {ssr, {A, r, std::max(c[0], 0.0), std::max(c[1], 0.0), c1, std::max(c[2], 0.0), c[3], c[4]}};
}

std::vector<std::vector<double>> SpencerFamily::start_candidates(const SamplePath& path,
                                                                 const double* force,
                                                                 double amplitude_mm) const {
  const Eigen::Index n = path.outputs();
  if (n < 8) return {};
  const Eigen::Map<const Eigen::VectorXd> F(force, n);
  const double scale = std::max(peak(force, 0, n, F.mean()), 1e-6) /
                       std::max(peak(path.v_mm_s, path.prelude, path.size), 1e-6);
  const std::vector<std::vector<double>> shapes = saturation_shape_grid(amplitude_mm, 2);
  const std::vector<double> multipliers = {0.3, 0.5, 0.7, 1.0, 1.5, 2.5, 4.0, 8.0, 32.0};
  std::vector<Trial> trials(shapes.size() * multipliers.size());
  for (std::size_t j = 0; j < multipliers.size(); ++j) {
    const double c1 = multipliers[j] * scale;
    const RelativeMotion motion = relative_motion(path, force, c1);
    const SharedColumnsLeastSquares shared(shared_columns(path, motion, 1), F);
    for (std::size_t i = 0; i < shapes.size(); ++i)
      trials[i * multipliers.size() + j] = equation_error(motion, shared, shapes[i][0], shapes[i][1], c1);
  }
  std::sort(trials.begin(), trials.end(), [](const Trial& a, const Trial& b) { return a.ssr < b.ssr; });
  // Equation error favours some shapes the simulation does not: rank the best
  // few again by the simulated force, with k1 and f0 re-solved exactly.
  std::vector<std::vector<double>> grid;
  for (std::size_t i = 0; i < trials.size() && i < 8; ++i) grid.push_back(trials[i].theta);
  return linear_grid_starts(*this, path, force, {kK1, kF0}, grid, 4);
}

// The equation error with a varying current: α(u) and c0(u) are linear in
// their coefficients, so F = Σ α_m·z·uᵐ + Σ c0_m·w·uᵐ + k0·∫w + k1·x + f0 is
// still linear once (A, r, c1) are tried; c1 is taken constant for the trial.
struct ModelTrial {
  double ssr;
  FamilyModel model;
};

ModelTrial varying_equation_error(const FamilyModel& layout, const SamplePath& path,
                                  const RelativeMotion& motion, const SharedColumnsLeastSquares& shared,
                                  double A, double r, double c1) {
  const int da = static_cast<int>(layout.coefficients[kAlpha].size()), dc = static_cast<int>(layout.coefficients[kC0].size());
  Eigen::VectorXd c;
  const double ssr = shared.solve(times_powers(z_along(motion.u, A, r), path, da), c);
  FamilyModel m = layout;
  for (auto& coefficients : m.coefficients) std::fill(coefficients.begin(), coefficients.end(), 0.0);
  m.coefficients[kA][0] = std::log(A);
  m.coefficients[kR][0] = r;
  for (int i = 0; i < da; ++i) m.coefficients[kAlpha][static_cast<std::size_t>(i)] = c[i];
  for (int i = 0; i < dc; ++i) m.coefficients[kC0][static_cast<std::size_t>(i)] = c[da + i];
  m.coefficients[kC0][0] = std::max(m.coefficients[kC0][0], 0.0);
  m.coefficients[kC1][0] = c1;
  m.coefficients[kK0][0] = std::max(c[da + dc], 0.0);
  m.coefficients[kK1][0] = c[da + dc + 1];
  m.coefficients[kF0][0] = c[da + dc + 2];  // absorbs k0·u(0), unknown at the start
  return {ssr, std::move(m)};
}

// Half the mean travel between velocity reversals: a sine's amplitude, and
// for random motion the scale z's transition is seen at (far below its RMS).
double reversal_amplitude(const SamplePath& p) {
  double travel = 0.0, from = p.x_mm[p.prelude];
  int reversals = 0;
  for (Eigen::Index k = p.prelude + 1; k < p.size; ++k)
    if ((p.v_mm_s[k] >= 0) != (p.v_mm_s[k - 1] >= 0)) {
      travel += std::abs(p.x_mm[k] - from);
      from = p.x_mm[k];
      ++reversals;
    }
  return reversals > 0 ? 0.5 * travel / reversals : 0.0;
}

std::vector<FamilyModel> SpencerFamily::model_start_candidates(const FamilyModel& layout, const SamplePath& path,
                                                               const double* force, double amplitude_mm) const {
  const Eigen::Index n = path.outputs();
  if (n < 8 || !path.current_a) return {};
  const Eigen::Map<const Eigen::VectorXd> F(force, n);
  const double scale = std::max(peak(force, 0, n, F.mean()), 1e-6) /
                       std::max(peak(path.v_mm_s, path.prelude, path.size), 1e-6);
  const double travel = reversal_amplitude(path);
  // The equation error explains F partly by itself (w holds F/c1), so it
  // favours a small c1: the best shape for each trial c1 is kept, and the
  // simulation (the caller's) chooses among them.
  // A·X from 0.25 to 1024 (the thesis grid's 64 stops short of
  // Spencer et al.'s published z transition: A = 47 /mm at X ≈ 4 mm).
  const double X = travel > 0 ? travel : amplitude_mm;
  std::vector<std::vector<double>> shapes = saturation_shape_grid(X, 2);
  for (const auto& extra : saturation_shape_grid(X / 16.0, 2))
    if (extra[0] * X > 64.0) shapes.push_back(extra);
  // Each trial c1 on a thread of its own: on a 37 000-sample record the
  // search was a quarter of a Spencer fit.
  const std::vector<double> multipliers = {0.3, 0.5, 0.7, 1.0, 1.5, 2.5, 4.0, 8.0, 16.0, 32.0};
  std::vector<FamilyModel> out(multipliers.size());
  parallel_for(multipliers.size(), thread_count(path.threads, multipliers.size()), [&](std::size_t i) {
    const double c1 = multipliers[i] * scale;
    const RelativeMotion motion = relative_motion(path, force, c1);
    const int dc = static_cast<int>(layout.coefficients[kC0].size());
    const SharedColumnsLeastSquares shared(shared_columns(path, motion, dc), F);
    std::optional<ModelTrial> best;
    for (const auto& shape : shapes) {
      ModelTrial t = varying_equation_error(layout, path, motion, shared, shape[0], shape[1], c1);
      if (!best || t.ssr < best->ssr) best = std::move(t);
    }
    out[i] = std::move(best->model);
  });
  return out;
}

}  // namespace

const Family& spencer_family() {
  static const SpencerFamily family{SpencerIntegration{}};
  return family;
}

std::unique_ptr<Family> make_spencer_family(const SpencerIntegration& integration) {
  return std::make_unique<SpencerFamily>(integration);
}

}  // namespace mrid
