#include "loop/controllers.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <sstream>

#include "core/error.h"
#include "loop/spec_text.h"
#include "tables/lookup.h"

namespace mrid {

namespace {

double clip(double v, double a, double b) { return std::clamp(v, std::min(a, b), std::max(a, b)); }

// What every controller shares: the tables, the current range, and the
// forces the tables give at the range's ends.
struct TableController : Controller {
  TableController(const TableSet& t, const CurrentRange& r) : tables(t), range(r) {}
  const TableSet& tables;
  CurrentRange range;

  double force(double v_mm_s, double current_a, bool accelerating) const {
    return tables.force(v_mm_s, current_a, accelerating);
  }
  Command at_current(const Sensors& s, double current_a) const {
    const double i = std::clamp(current_a, range.min_a, range.max_a);
    return {i, force(s.sd_mm_s, i, s.sdd_mm_s2 > 0.0)};
  }
  // The demand clipped to what the damper can give at ṡ (the forward
  // table at the range's ends), turned into a current by the inverse table.
  // A demand clipped to an end is that end's current (no inverse lookup
  // needed: the lookup would return it, or a lower current giving the same
  // force where F(I) has flattened).
  Command for_force(const Sensors& s, double wanted_n) const {
    const bool acc = s.sdd_mm_s2 > 0.0;
    const double f_lo = force(s.sd_mm_s, range.min_a, acc), f_hi = force(s.sd_mm_s, range.max_a, acc);
    const double f = clip(wanted_n, f_lo, f_hi);
    if (f == f_lo) return {range.min_a, f};
    if (f == f_hi) return {range.max_a, f};
    return {std::clamp(tables.current(f, s.sd_mm_s, acc), range.min_a, range.max_a), f};
  }
};

struct Constant final : TableController {
  Constant(const TableSet& t, const CurrentRange& r, double i) : TableController(t, r), current(i) {}
  double current;
  Command decide(const Sensors& s) override { return at_current(s, current); }
};

// Two-state skyhook: the highest current when the damper's force can
// oppose the seat's velocity (ẋ·ṡ > 0), else the lowest.
struct SkyhookOnOff final : TableController {
  using TableController::TableController;
  Command decide(const Sensors& s) override {
    return at_current(s, s.v_mm_s * s.sd_mm_s > 0.0 ? range.max_a : range.min_a);
  }
};

// The seed's eq. 5.1.
struct Skyhook final : TableController {
  Skyhook(const TableSet& t, const CurrentRange& r, double a) : TableController(t, r), alpha(a) {}
  double alpha;
  Command decide(const Sensors& s) override {
    if (!(s.v_mm_s * s.sd_mm_s > 0.0)) return at_current(s, range.min_a);
    const bool acc = s.sdd_mm_s2 > 0.0;
    const double f_max_sd = force(s.sd_mm_s, range.max_a, acc);
    const double f_max_v = force(s.v_mm_s, range.max_a, s.a_mm_s2 > 0.0);
    return for_force(s, alpha * f_max_sd + (1.0 - alpha) * f_max_v);
  }
};

// Two-state groundhook with the base as the "unsprung" mass: the highest
// current when the damper's force on the base (+F) opposes the base's
// velocity (ẏ·ṡ < 0), else the lowest.
struct Groundhook final : TableController {
  using TableController::TableController;
  Command decide(const Sensors& s) override {
    return at_current(s, s.yd_mm_s * s.sd_mm_s < 0.0 ? range.max_a : range.min_a);
  }
};

// LQR force on the seat f = −K·X, X = (x − x0, ẋ) in m and m/s about the
// seat's starting position; the damper is asked for F = −f.
struct ClippedOptimal final : TableController {
  ClippedOptimal(const TableSet& t, const CurrentRange& r, const Eigen::RowVector2d& k, double x0)
      : TableController(t, r), K(k), x0_mm(x0) {}
  Eigen::RowVector2d K;
  double x0_mm;
  Command decide(const Sensors& s) override {
    const Eigen::Vector2d X(1e-3 * (s.x_mm - x0_mm), 1e-3 * s.v_mm_s);
    return for_force(s, K.dot(X));
  }
};

struct Fuzzy final : TableController {
  Fuzzy(const TableSet& t, const CurrentRange& r, double scale, double max_i)
      : TableController(t, r), scale_mm_s(scale), max_current_a(max_i) {}
  double scale_mm_s, max_current_a;
  Command decide(const Sensors& s) override {
    return at_current(s, range.min_a + fuzzy_skyhook_current(s.sd_mm_s, s.v_mm_s, scale_mm_s, max_current_a));
  }
};

// Memberships of |v| in Small, Medium, Large (one sign's half of the six
// sets): triangles peaking at 0, V/2 and V, Large held at 1 beyond V. They
// sum to 1 at every |v|.
std::array<double, 3> magnitude_memberships(double v, double V) {
  const double u = std::min(std::abs(v) / V, 1.0);
  if (u <= 0.5) return {1.0 - 2.0 * u, 2.0 * u, 0.0};
  return {0.0, 2.0 - 2.0 * u, 2.0 * u - 1.0};
}

}  // namespace

double fuzzy_skyhook_current(double sd, double v, double V, double max_current_a) {
  if (!(V > 0.0)) throw Error("fuzzy controller: the velocity scale must be positive");
  // Table 5.1 for equal signs, by the magnitude classes of ṡ (rows) and ẋ
  // (columns): the output follows ẋ's class alone. 0 Zero, 1 Small, 2 Medium, 3 Large.
  static constexpr int kRules[3][3] = {{1, 2, 3}, {1, 2, 3}, {1, 2, 3}};
  const std::array<double, 3> ms = magnitude_memberships(sd, V), mx = magnitude_memberships(v, V);
  // Each sign's sets: at exactly 0 a velocity is both Positive and Negative Small.
  const bool sd_pos = sd >= 0.0, sd_neg = sd <= 0.0, v_pos = v >= 0.0, v_neg = v <= 0.0;
  double weight = 0.0, sum = 0.0;
  for (int sign_sd = 0; sign_sd < 2; ++sign_sd)
    for (int sign_v = 0; sign_v < 2; ++sign_v) {
      if (!(sign_sd ? sd_neg : sd_pos) || !(sign_v ? v_neg : v_pos)) continue;
      const bool same = sign_sd == sign_v;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
          const double w = std::min(ms[static_cast<std::size_t>(i)], mx[static_cast<std::size_t>(j)]);  // AND: min
          const int out = same ? kRules[i][j] : 0;  // rules 1–18: opposite signs give Zero
          weight += w;
          sum += w * max_current_a * out / 3.0;
        }
    }
  return sum / weight;
}

Eigen::Matrix2d seat_lqr_a(const Seat& seat) {
  const double k_n_m = 1000.0 * seat.stiffness_n_mm;
  return (Eigen::Matrix2d() << 0.0, 1.0, -k_n_m / seat.mass_kg, 0.0).finished();
}

Eigen::Vector2d seat_lqr_b(const Seat& seat) { return Eigen::Vector2d(0.0, 1.0 / seat.mass_kg); }

namespace {

// One Newton step on the Riccati equation: with K = R⁻¹BᵀP, the P solving
// the Lyapunov equation (A − BK)ᵀP + P(A − BK) + Q + KᵀRK = 0 (as a 4×4
// linear system in vec P).
Eigen::Matrix2d kleinman_step(const Eigen::Matrix2d& A, const Eigen::Vector2d& B, const Eigen::Matrix2d& Q, double R,
                              const Eigen::Matrix2d& P) {
  const Eigen::RowVector2d K = (B.transpose() * P) / R;
  const Eigen::Matrix2d Ac = A - B * K;
  const Eigen::Matrix2d rhs = -(Q + K.transpose() * R * K);
  const Eigen::Matrix2d I = Eigen::Matrix2d::Identity();
  // vec(AcᵀP + PAc) = (I ⊗ Acᵀ + Acᵀ ⊗ I) vec P (column-major vec).
  Eigen::Matrix4d L;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) L.block<2, 2>(2 * i, 2 * j) = I(i, j) * Ac.transpose() + Ac(j, i) * I;
  const Eigen::Vector4d p = L.fullPivLu().solve(Eigen::Map<const Eigen::Vector4d>(rhs.data()));
  Eigen::Matrix2d next = Eigen::Map<const Eigen::Matrix2d>(p.data());
  return 0.5 * (next + next.transpose());
}

}  // namespace

Eigen::RowVector2d lqr_gain(const Eigen::Matrix2d& A, const Eigen::Vector2d& B, const Eigen::Matrix2d& Q, double R,
                            Eigen::Matrix2d* P_out) {
  if (!(R > 0.0)) throw Error("LQR: R must be positive");
  Eigen::Matrix4d H;
  H << A, -(B * B.transpose()) / R, -Q, -A.transpose();
  const Eigen::EigenSolver<Eigen::Matrix4d> es(H);
  if (es.info() != Eigen::Success) throw Error("LQR: the Hamiltonian's eigenvalues did not converge");
  Eigen::Matrix<std::complex<double>, 4, 2> stable;
  int found = 0;
  for (int k = 0; k < 4; ++k)
    if (es.eigenvalues()[k].real() < 0.0 && found < 2) stable.col(found++) = es.eigenvectors().col(k);
  if (found != 2) throw Error("LQR: no stabilising solution (the Hamiltonian has eigenvalues on the imaginary axis)");
  const Eigen::Matrix2cd X1 = stable.topRows<2>(), X2 = stable.bottomRows<2>();
  if (std::abs(X1.determinant()) < 1e-14 * X1.norm() * X1.norm())
    throw Error("LQR: no stabilising solution (the pair (A, B) is not stabilisable)");
  Eigen::Matrix2d P = (X2 * X1.inverse()).real();
  P = 0.5 * (P + P.transpose());
  // The eigenvectors carry the Hamiltonian's conditioning (its entries span
  // k/m ≈ 160 to 1/(m²R) ≈ 2e-3 for the seed's seat); Kleinman's Newton
  // steps from this stabilising start take P to working precision.
  for (int k = 0; k < 3; ++k) P = kleinman_step(A, B, Q, R, P);
  if (P_out) *P_out = P;
  return (B.transpose() * P) / R;
}

namespace {

std::map<std::string, std::string> options_of(const std::string& text, std::size_t colon) {
  if (colon == std::string::npos) return {};
  return loop_spec::options("controller", text, text.substr(colon + 1));
}

double number(const std::string& text, const std::string& value) { return loop_spec::number("controller", text, "", value); }

}  // namespace

ControllerSpec parse_controller(const std::string& text) {
  ControllerSpec c;
  c.name = text;
  const std::size_t sep = text.find_first_of(":=");
  const std::string kind = text.substr(0, sep);
  if (kind == "min" || kind == "max") {
    if (sep != std::string::npos) throw Error("controller '" + text + "': '" + kind + "' takes no options");
    c.current_is_min = kind == "min";
    c.current_is_max = kind == "max";
    return c;
  }
  if (kind == "constant") {
    if (sep == std::string::npos || text[sep] != '=')
      throw Error("controller '" + text + "': a constant current is written constant=AMPERES");
    c.current_a = number(text, text.substr(sep + 1));
    return c;
  }
  const std::map<std::string, ControllerKind> kinds{{"skyhook-onoff", ControllerKind::skyhook_onoff},
                                                    {"skyhook", ControllerKind::skyhook},
                                                    {"groundhook", ControllerKind::groundhook},
                                                    {"clipped-optimal", ControllerKind::clipped_optimal},
                                                    {"fuzzy", ControllerKind::fuzzy}};
  const auto k = kinds.find(kind);
  if (k == kinds.end())
    throw Error("controller '" + text +
                "': unknown controller (min, max, constant=I, skyhook-onoff, skyhook, groundhook, "
                "clipped-optimal, fuzzy)");
  c.kind = k->second;
  if (sep != std::string::npos && text[sep] != ':') throw Error("controller '" + text + "': options follow a ':'");
  for (const auto& [key, value] : options_of(text, sep)) {
    if (c.kind == ControllerKind::skyhook && key == "alpha") c.skyhook_alpha = number(text, value);
    else if (c.kind == ControllerKind::clipped_optimal && key == "r") c.lqr_r = number(text, value);
    else if (c.kind == ControllerKind::clipped_optimal && key == "q") {
      const std::size_t semi = value.find(';');
      if (semi == std::string::npos) throw Error("controller '" + text + "': q is written q=Q11;Q22");
      c.lqr_q = Eigen::Vector2d(number(text, value.substr(0, semi)), number(text, value.substr(semi + 1))).asDiagonal();
    } else if (c.kind == ControllerKind::fuzzy && key == "scale") c.fuzzy_velocity_scale_mm_s = number(text, value);
    else if (c.kind == ControllerKind::fuzzy && key == "max") c.fuzzy_max_current_a = number(text, value);
    else
      throw Error("controller '" + text + "': unknown option '" + key +
                  "' (skyhook: alpha; clipped-optimal: q, r; fuzzy: scale, max)");
  }
  return c;
}

std::vector<ControllerSpec> default_controllers() {
  std::vector<ControllerSpec> all;
  for (const char* name : {"min", "max", "skyhook-onoff", "skyhook", "groundhook", "clipped-optimal", "fuzzy"})
    all.push_back(parse_controller(name));
  return all;
}

std::unique_ptr<Controller> make_controller(const ControllerSpec& spec, const TableSet& tables,
                                            const CurrentRange& range, const Seat& seat, double x0_mm) {
  switch (spec.kind) {
    case ControllerKind::constant: {
      const double i = spec.current_is_min ? range.min_a : spec.current_is_max ? range.max_a : spec.current_a;
      return std::make_unique<Constant>(tables, range, i);
    }
    case ControllerKind::skyhook_onoff: return std::make_unique<SkyhookOnOff>(tables, range);
    case ControllerKind::skyhook: return std::make_unique<Skyhook>(tables, range, spec.skyhook_alpha);
    case ControllerKind::groundhook: return std::make_unique<Groundhook>(tables, range);
    case ControllerKind::clipped_optimal:
      return std::make_unique<ClippedOptimal>(
          tables, range, lqr_gain(seat_lqr_a(seat), seat_lqr_b(seat), spec.lqr_q, spec.lqr_r), x0_mm);
    case ControllerKind::fuzzy:
      return std::make_unique<Fuzzy>(tables, range, spec.fuzzy_velocity_scale_mm_s, spec.fuzzy_max_current_a);
  }
  throw Error("controller '" + spec.name + "': unknown kind");
}

}  // namespace mrid
