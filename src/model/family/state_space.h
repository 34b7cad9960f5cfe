// The Family implementation shared by every family whose model is a state
// equation stepped from sample to sample. A family supplies a model type M:
//
//   static constexpr int kParams, kStates;
//   template <class T> static void rest(const T* theta, T* state);   // state at sample 0
//   template <class T> static void step(const T* theta, T* state, const Interval&);
//   template <class T> static T force(const T* theta, const T* state, double x, double v);
//
// written once for T = double and T = ceres::Jet (automatic differentiation
// gives the exact Jacobian of the discrete simulation, which is what the
// least-squares fit needs); and, when its steady loop under a sine stroke is
// known in closed form,
//
//   static void steady_branches(thetas, stroke, velocities, accel, decel);
//
// (Family::exact_steady_branches). A family without a state needs none: its
// loop is its force along the stroke.
#pragma once
#include <ceres/jet.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

#include "model/family/family.h"
#include "model/family/interval.h"
#include "model/family/varying.h"

namespace mrid {


template <typename M>
class StateSpaceFamily final : public Family {
  static_assert(std::max(1, M::kStates) <= kMaxStepState, "raise Family::kMaxStepState");

 public:
  using StartFunction = std::function<std::vector<std::vector<double>>(
      const Family&, const SamplePath&, const double*, double)>;
  // A simpler family this one contains as a limit, and the map of its
  // parameters into this family's (Family::nested, Family::embed).
  struct Extends {
    const Family* family = nullptr;
    std::function<std::vector<double>(const std::vector<double>&)> embed;
  };

  StateSpaceFamily(std::string name, std::string summary, std::string gauge,
                   std::vector<ParameterSpec> parameters, StartFunction starts, Extends extends = {})
      : name_(std::move(name)),
        summary_(std::move(summary)),
        gauge_(std::move(gauge)),
        parameters_(std::move(parameters)),
        starts_(std::move(starts)),
        extends_(std::move(extends)) {}

  const std::string& name() const override { return name_; }
  const std::string& summary() const override { return summary_; }
  const std::string& gauge() const override { return gauge_; }
  const std::vector<ParameterSpec>& parameters() const override { return parameters_; }
  const Family* nested() const override { return extends_.family; }
  std::vector<double> embed(const std::vector<double>& inner) const override {
    return extends_.embed ? extends_.embed(inner) : std::vector<double>{};
  }

  void simulate(const double* theta, const SamplePath& path, double* force,
                double* jacobian) const override {
    const auto fixed = [](const auto* th) { return [th](Eigen::Index, bool) { return th; }; };
    if (!jacobian)
      return run<double>(fixed(theta), path, [&](Eigen::Index k, const double& f) { force[k] = f; });
    using J = ceres::Jet<double, M::kParams>;
    const Eigen::Index n = path.outputs();
    const auto sink = [&](Eigen::Index k, const J& f) {
      force[k] = f.a;
      for (int i = 0; i < M::kParams; ++i) jacobian[i * n + k] = f.v[i];
    };
    if constexpr (requires { M::kStateParams; }) {
      run_narrow_state(theta, path, sink);
    } else {
      std::array<J, M::kParams> th;
      for (int i = 0; i < M::kParams; ++i) th[i] = J(theta[i], i);
      run<J>(fixed(th.data()), path, sink);
    }
  }

  // θ(u) per sample (and at each interval's midpoint for the step).
  void simulate_model(const FamilyModel& model, double eta_per_s, const SamplePath& path, double* force,
                      double* jacobian) const override {
    const LaggedCurrent c = lag_current(path.current_a, path.size, path.dt_s, eta_per_s);
    const VaryingTheta vt(model);
    if (!jacobian) {
      std::array<double, M::kParams> th;
      return run<double>(
          [&](Eigen::Index k, bool mid) {
            vt.values(mid ? interval_mean(c.u, k) : c.u[k], th.data());
            return th.data();
          },
          path, [&](Eigen::Index k, const double& f) { force[k] = f; });
    }
    varying_sensitivities(vt, c, path, force, jacobian);
  }
  // The explicit sensitivities cost under twice the force alone (thesis
  // model, 36 000 samples: 7 against 4 ms), less than the force again once
  // the solver accepts the point.
  bool cheap_model_jacobian() const override { return true; }

  std::vector<std::vector<double>> start_candidates(const SamplePath& path, const double* force,
                                                    double amplitude_mm) const override {
    return starts_(*this, path, force, amplitude_mm);
  }

  int step_state_size() const override { return std::max(1, M::kStates); }
  const std::vector<std::string>& state_names() const override {
    static const std::vector<std::string> names = [] {
      if constexpr (requires { M::state_names(); }) return M::state_names();
      else return std::vector<std::string>{};
    }();
    return names;
  }
  void rest_state(const double* theta, double* state) const override { M::rest(theta, state); }
  void step_state(const double* theta, double* state, const Interval& interval) const override {
    M::step(theta, state, interval);
  }
  double state_force(const double* theta, const double* state, double x_mm, double v_mm_s) const override {
    return M::force(theta, state, x_mm, v_mm_s);
  }

  bool exact_steady_branches(const std::vector<std::vector<double>>& thetas, const Stroke& stroke,
                             const std::vector<double>& velocities, std::vector<double>& accel,
                             std::vector<double>& decel) const override {
    if constexpr (M::kStates == 0) {
      stateless_branches(thetas, stroke, velocities, accel, decel);
      return true;
    } else if constexpr (requires { &M::steady_branches; }) {
      static_assert(requires { M::steady_branches(thetas, stroke, velocities, accel, decel); },
                    "M::steady_branches(thetas, stroke, velocities, accel, decel) has the wrong signature");
      M::steady_branches(thetas, stroke, velocities, accel, decel);
      return true;
    } else {
      return false;
    }
  }

 private:
  // x = ∓X·√(1 − (v/peak)²) on the two branches. At the peak velocity x is 0,
  // where a sgn(x) in the force (Kwok's) would give neither branch's value:
  // there x is the branch's own side of 0 by the least double, the limit of
  // each branch's loop (X·sin φ's rounding residue had picked a side at
  // random, the same for both branches).
  static void stateless_branches(const std::vector<std::vector<double>>& thetas, const Stroke& stroke,
                                 const std::vector<double>& velocities, std::vector<double>& accel,
                                 std::vector<double>& decel) {
    const double peak = stroke.peak_velocity_mm_s();
    const std::size_t nv = velocities.size();
    accel.resize(thetas.size() * nv);
    decel.resize(thetas.size() * nv);
    for (std::size_t j = 0; j < nv; ++j) {
      const double v = std::clamp(velocities[j], -peak, peak), u = v / peak;
      const double x = std::max(stroke.amplitude_mm * std::sqrt(std::max(0.0, 1.0 - u * u)),
                                std::numeric_limits<double>::denorm_min());
      for (std::size_t i = 0; i < thetas.size(); ++i) {
        accel[i * nv + j] = M::template force<double>(thetas[i].data(), nullptr, -x, v);
        decel[i * nv + j] = M::template force<double>(thetas[i].data(), nullptr, x, v);
      }
    }
  }

  // theta(k, mid): the parameters at sample k, or over the interval into it.
  template <typename T, typename Theta, typename Sink>
  static void run(Theta&& theta, const SamplePath& p, Sink&& sink) {
    std::array<T, std::max(1, M::kStates)> s;
    M::rest(theta(0, false), s.data());
    for (Eigen::Index k = 0; k < p.size; ++k) {
      if (k > 0)
        M::step(theta(k, true), s.data(),
                Interval{p.step_s(k), p.x_mm[k - 1], p.x_mm[k], p.v_mm_s[k - 1], p.v_mm_s[k]});
      if (k >= p.prelude) sink(k - p.prelude, M::force(theta(k, false), s.data(), p.x_mm[k], p.v_mm_s[k]));
    }
  }

  // A state that depends on the first M::kStateParams parameters only (the
  // Bouc-Wen z on A and r) is stepped in Jets of that width, and widened for
  // the force: the same derivatives as full-width Jets (the other
  // components are zeros), for a quarter of the step's work in a 9-parameter
  // family. M::rest and M::step then read only those parameters.
  template <typename Sink>
  static void run_narrow_state(const double* theta, const SamplePath& p, Sink&& sink) {
    constexpr int S = M::kStateParams, P = M::kParams, kStateRows = std::max(1, M::kStates);
    static_assert(S <= P);
    using JS = ceres::Jet<double, S>;
    using J = ceres::Jet<double, P>;
    std::array<JS, S> narrow;
    for (int i = 0; i < S; ++i) narrow[i] = JS(theta[i], i);
    std::array<J, P> th;
    for (int i = 0; i < P; ++i) th[i] = J(theta[i], i);
    std::array<JS, kStateRows> s;
    std::array<J, kStateRows> wide;
    M::rest(narrow.data(), s.data());
    for (Eigen::Index k = 0; k < p.size; ++k) {
      if (k > 0)
        M::step(narrow.data(), s.data(),
                Interval{p.step_s(k), p.x_mm[k - 1], p.x_mm[k], p.v_mm_s[k - 1], p.v_mm_s[k]});
      if (k < p.prelude) continue;
      for (int r = 0; r < M::kStates; ++r) {
        wide[r] = J(s[r].a);
        for (int i = 0; i < S; ++i) wide[r].v[i] = s[r].v[i];
      }
      sink(k - p.prelude, M::force(th.data(), wide.data(), p.x_mm[k], p.v_mm_s[k]));
    }
  }

  // The Jacobian of a varying current's simulation by explicit sensitivities:
  // each step's (and force's) own derivatives in a small Jet over (state, θ),
  // the columns (coefficients and η, often 15–20 of them) carried forward by
  // the chain rule. Carrying the columns themselves in Jets took a pass per
  // kParams of them (the thesis model, 36 000 samples, 19 columns: 29 ms
  // in four passes on one thread, 16 on two).
  static void varying_sensitivities(const VaryingTheta& vt, const LaggedCurrent& c, const SamplePath& p,
                                    double* force, double* J) {
    constexpr int S = M::kStates, P = M::kParams, kStateRows = std::max(1, S);
    using L = ceres::Jet<double, S + P>;
    const int q = vt.columns();
    const Eigen::Index n = p.outputs();
    std::vector<double> ds(static_cast<std::size_t>(kStateRows * q), 0.0), next(ds.size()), chained(q), row(q);
    std::array<L, P> th;
    std::array<L, kStateRows> state;
    std::array<double, kStateRows> value{};
    const auto at = [&](double u, double du_deta) {
      const VaryingTheta::Point point = vt.at(u, du_deta);
      for (int j = 0; j < P; ++j) th[j] = L(point.theta[j], S + j);
      for (int i = 0; i < S; ++i) state[i] = L(value[i], i);
      return point;
    };
    // ∂(row's quantity)/∂q: through θ at `point`, and through the state.
    const auto columns = [&](const VaryingTheta::Point& point, const L& row, double* out) {
      vt.chain(point, row.v.data() + S, chained.data());
      for (int col = 0; col < q; ++col) {
        double d = chained[col];
        for (int l = 0; l < S; ++l) d += row.v[l] * ds[static_cast<std::size_t>(l * q + col)];
        out[col] = d;
      }
    };
    // The new state (rest or stepped, with θ at `point`): its values, and
    // its columns from the old state's.
    const auto take_state = [&](const VaryingTheta::Point& point) {
      for (int i = 0; i < S; ++i) {
        value[i] = state[i].a;
        columns(point, state[i], &next[static_cast<std::size_t>(i * q)]);
      }
      ds.swap(next);
    };
    {
      const VaryingTheta::Point point = at(c.u[0], c.du_deta[0]);
      M::rest(th.data(), state.data());
      take_state(point);
    }
    for (Eigen::Index k = 0; k < p.size; ++k) {
      if (k > 0) {
        const VaryingTheta::Point point = at(interval_mean(c.u, k), interval_mean(c.du_deta, k));
        M::step(th.data(), state.data(), Interval{p.step_s(k), p.x_mm[k - 1], p.x_mm[k], p.v_mm_s[k - 1], p.v_mm_s[k]});
        take_state(point);
      }
      if (k < p.prelude) continue;
      const VaryingTheta::Point point = at(c.u[k], c.du_deta[k]);
      const L f = M::force(th.data(), state.data(), p.x_mm[k], p.v_mm_s[k]);
      const Eigen::Index o = k - p.prelude;
      force[o] = f.a;
      columns(point, f, row.data());
      for (int col = 0; col < q; ++col) J[col * n + o] = row[col];
    }
  }

  std::string name_, summary_, gauge_;
  std::vector<ParameterSpec> parameters_;
  StartFunction starts_;
  Extends extends_;
};

// Start values for families whose force is linear in some parameters with a
// state that does not depend on them (c0, k0, α, f0, … of the Bouc-Wen
// forms): for each grid point of the other parameters, the linear ones by
// least squares (from the simulated Jacobian's columns); the `keep` best
// points by residual, best first. `grid` lists complete parameter vectors
// (linear entries ignored).
std::vector<std::vector<double>> linear_grid_starts(const Family& family, const SamplePath& path,
                                                    const double* force,
                                                    const std::vector<int>& linear,
                                                    const std::vector<std::vector<double>>& grid,
                                                    int keep);

}  // namespace mrid
