// The controller-side half of mrid's lookup tables: a TableSet loaded from a
// tables.json that `mrid tables` wrote, and the two lookups a semi-active
// controller needs every sample — the force at a velocity and current, and the
// current that gives a demanded force.
//
// Header-only on purpose: it needs nothing but the standard library and
// nlohmann-json, so a controller project can embed it (CMake target
// mrid::lookup) without linking the identification stages.
//
// Units: mm/s, A, N. Branches: "accelerating" is ẍ > 0, "decelerating" ẍ ≤ 0
// (the bench's sign convention; hysteresis gives two forces per velocity).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace mrid {

// Flags of a forward cell (bit set).
enum ForwardFlag : std::uint8_t {
  kForwardExact = 0,
  kBeyondPeakVelocity = 1,  // |v| above the stroke's peak: holds the value at peak velocity
  kOutsideRunCurrents = 2,  // current outside the measured/fitted runs' range
};

// Saturation code of an inverse cell.
enum InverseSaturation : std::uint8_t {
  kAchieved = 0,        // some current in [i_min, i_max] gives the demanded force exactly
  kBelowAchievable = 1, // demand below every achievable force: current of the lowest one
  kAboveAchievable = 2, // demand above every achievable force: current of the highest one
};

// A dense row-major grid.
struct Grid {
  std::size_t rows = 0, cols = 0;
  std::vector<double> values;  // values[r * cols + c]
  double operator()(std::size_t r, std::size_t c) const { return values[r * cols + c]; }
};

template <typename T>
struct FlagGrid {
  std::size_t rows = 0, cols = 0;
  std::vector<T> values;
  T operator()(std::size_t r, std::size_t c) const { return values[r * cols + c]; }
};

struct TableSet {
  // Axes, ascending.
  std::vector<double> velocity_mm_s;  // forward columns, inverse rows
  std::vector<double> current_a;      // forward rows
  std::vector<double> force_n;        // inverse columns

  // Forward grids F(I, v): rows = current, columns = velocity (the seed's
  // meshgrid layout of Fqa / Fqd), with ForwardFlag bits per cell.
  Grid force_accel_n, force_decel_n;
  FlagGrid<std::uint8_t> force_accel_flags, force_decel_flags;

  // Inverse grids I(v, F): rows = velocity, columns = force (the seed's Ia / Id),
  // with an InverseSaturation code per cell. Never NaN.
  Grid current_accel_a, current_decel_a;
  FlagGrid<std::uint8_t> current_accel_saturation, current_decel_saturation;

  double peak_velocity_mm_s = 0.0;     // the stroke's, where the forward grids stop varying
  std::string source;                  // "model" or "data"
  std::vector<std::string> warnings;   // e.g. current range beyond the fitted runs

  // Bilinear interpolation; v and I are clamped to the grid's edges.
  double force(double v_mm_s, double current_a, bool accelerating) const;
  // The current for a demanded force; v is clamped to the grid's edges.
  // Inside the achievable region (all four surrounding inverse cells achieved)
  // this is bilinear interpolation in the inverse grid, as MATLAB's
  // interp2(Fia, via, Ia, f, v). In cells that touch saturation, bilinear
  // mixing of saturated and achieved currents would be wrong, so there it
  // inverts force(v, ·) exactly with the grids' rules: the smallest current
  // that gives F, else the current of the closest achievable force (0 A for a
  // demand weaker than the 0 A force or of the wrong sign, the highest current
  // for one stronger than its force).
  double current(double force_n, double v_mm_s, bool accelerating) const;
};

// Reads DIR/tables.json (or the file itself when given a file). Throws
// std::runtime_error naming the file and the missing or malformed key.
TableSet load_table_set(const std::filesystem::path& dir_or_file);
// Its two steps: tables.json parsed (errors name the file), and the set
// read from it (`file` names it in errors), for callers that also read other keys.
nlohmann::json read_tables_json(const std::filesystem::path& file);
TableSet table_set_from_json(const nlohmann::json& j, const std::string& file);

// ---------------------------------------------------------------------------
// Implementation (inline so the header stands alone).

namespace lookup_detail {

// Index i of the cell [axis[i], axis[i+1]] holding x (x already clamped) and
// the fraction of the way across it.
inline std::pair<std::size_t, double> locate(const std::vector<double>& axis, double x) {
  if (axis.size() < 2) return {0, 0.0};
  const auto it = std::upper_bound(axis.begin(), axis.end(), x);
  std::size_t i = static_cast<std::size_t>(it - axis.begin());
  i = std::clamp<std::size_t>(i, 1, axis.size() - 1) - 1;
  const double w = (x - axis[i]) / (axis[i + 1] - axis[i]);
  return {i, std::clamp(w, 0.0, 1.0)};
}

// Bilinear value of `g` (rows along row_axis, columns along col_axis).
inline double bilinear(const Grid& g, const std::vector<double>& row_axis,
                       const std::vector<double>& col_axis, double r, double c) {
  r = std::clamp(r, row_axis.front(), row_axis.back());
  c = std::clamp(c, col_axis.front(), col_axis.back());
  const auto [i, u] = locate(row_axis, r);
  const auto [j, w] = locate(col_axis, c);
  const std::size_t i1 = std::min(i + 1, g.rows - 1), j1 = std::min(j + 1, g.cols - 1);
  return (1 - u) * ((1 - w) * g(i, j) + w * g(i, j1)) + u * ((1 - w) * g(i1, j) + w * g(i1, j1));
}

struct JsonReader {
  std::string file;

  const nlohmann::json& at(const nlohmann::json& j, const std::string& path,
                           const std::string& key) const {
    if (!j.is_object() || !j.contains(key))
      throw std::runtime_error(file + ": missing key '" + path + key + "'");
    return j.at(key);
  }
  std::vector<double> vector(const nlohmann::json& j, const std::string& path) const {
    if (!j.is_array()) throw std::runtime_error(file + ": key '" + path + "' is not an array");
    std::vector<double> out;
    out.reserve(j.size());
    for (const auto& e : j) {
      if (!e.is_number())
        throw std::runtime_error(file + ": key '" + path + "' holds a non-number");
      out.push_back(e.get<double>());
    }
    return out;
  }
  std::vector<double> axis(const nlohmann::json& axes, const std::string& key) const {
    std::vector<double> a = vector(at(axes, "axes.", key), "axes." + key);
    if (a.size() < 2 || !std::is_sorted(a.begin(), a.end()) ||
        std::adjacent_find(a.begin(), a.end()) != a.end())
      throw std::runtime_error(file + ": key 'axes." + key +
                               "' must hold at least 2 strictly ascending values");
    return a;
  }
  // A rows×cols array of arrays.
  Grid grid(const nlohmann::json& j, const std::string& path, std::size_t rows,
            std::size_t cols) const {
    if (!j.is_array() || j.size() != rows)
      throw std::runtime_error(file + ": key '" + path + "' must have " + std::to_string(rows) +
                               " rows");
    Grid g{rows, cols, {}};
    g.values.reserve(rows * cols);
    for (std::size_t r = 0; r < rows; ++r) {
      const std::string where = path + "[" + std::to_string(r) + "]";
      std::vector<double> row = vector(j[r], where);
      if (row.size() != cols)
        throw std::runtime_error(file + ": key '" + where + "' must have " +
                                 std::to_string(cols) + " values");
      g.values.insert(g.values.end(), row.begin(), row.end());
    }
    return g;
  }
  FlagGrid<std::uint8_t> flags(const nlohmann::json& j, const std::string& path, std::size_t rows,
                               std::size_t cols) const {
    const Grid g = grid(j, path, rows, cols);
    FlagGrid<std::uint8_t> f{rows, cols, {}};
    for (double v : g.values) f.values.push_back(static_cast<std::uint8_t>(v));
    return f;
  }
};

// Smallest I on the piecewise-linear curve (nodes I[i], values F[i]) with
// F(I) = target, else the node whose value is closest (ties: smaller I).
inline std::pair<double, InverseSaturation> invert_piecewise_linear(
    const std::vector<double>& I, const std::vector<double>& F, double target) {
  for (std::size_t i = 0; i + 1 < I.size(); ++i) {
    const double ga = F[i] - target, gb = F[i + 1] - target;
    if (ga == 0.0) return {I[i], kAchieved};
    if ((ga < 0.0) != (gb < 0.0) || gb == 0.0)
      return {I[i] + (I[i + 1] - I[i]) * ga / (ga - gb), kAchieved};
  }
  std::size_t best = 0;
  for (std::size_t i = 1; i < I.size(); ++i)
    if (std::abs(F[i] - target) < std::abs(F[best] - target)) best = i;
  return {I[best], F[best] > target ? kBelowAchievable : kAboveAchievable};
}

// The same for F strictly monotone in I (the usual column: the force grows
// with current on one sign of velocity and falls on the other), by binary
// search instead of a scan; returns exactly what invert_piecewise_linear does.
inline std::pair<double, InverseSaturation> invert_strictly_monotone(
    const std::vector<double>& I, const std::vector<double>& F, double target, bool increasing) {
  const std::size_t n = I.size();
  if (F[0] == target) return {I[0], kAchieved};
  const bool before = increasing ? target < F[0] : target > F[0];
  const bool beyond = increasing ? target > F[n - 1] : target < F[n - 1];
  if (before || n < 2) return {I[0], F[0] > target ? kBelowAchievable : kAboveAchievable};
  if (beyond) return {I[n - 1], F[n - 1] > target ? kBelowAchievable : kAboveAchievable};
  const auto k = static_cast<std::size_t>(
      (increasing ? std::lower_bound(F.begin() + 1, F.end(), target)
                  : std::lower_bound(F.begin() + 1, F.end(), target, std::greater<double>())) -
      F.begin());
  const double ga = F[k - 1] - target, gb = F[k] - target;
  return {I[k - 1] + (I[k] - I[k - 1]) * ga / (ga - gb), kAchieved};
}

// +1 strictly increasing, −1 strictly decreasing, 0 otherwise (or NaN).
inline int strict_monotonicity(const std::vector<double>& F) {
  bool up = true, down = true;
  for (std::size_t i = 0; i + 1 < F.size(); ++i) {
    up = up && F[i] < F[i + 1];
    down = down && F[i] > F[i + 1];
  }
  return F.size() < 2 ? 0 : up ? 1 : down ? -1 : 0;
}

inline const Grid& pick(bool accelerating, const Grid& a, const Grid& d) {
  return accelerating ? a : d;
}

}  // namespace lookup_detail

inline double TableSet::force(double v, double current, bool accelerating) const {
  return lookup_detail::bilinear(lookup_detail::pick(accelerating, force_accel_n, force_decel_n),
                                 current_a, velocity_mm_s, current, v);
}

inline double TableSet::current(double force, double v, bool accelerating) const {
  v = std::clamp(v, velocity_mm_s.front(), velocity_mm_s.back());
  const auto& sat = accelerating ? current_accel_saturation : current_decel_saturation;
  if (force >= force_n.front() && force <= force_n.back()) {
    const auto [j, u] = lookup_detail::locate(velocity_mm_s, v);
    const auto [k, w] = lookup_detail::locate(force_n, force);
    const std::size_t j1 = std::min(j + 1, sat.rows - 1), k1 = std::min(k + 1, sat.cols - 1);
    if (sat(j, k) == kAchieved && sat(j, k1) == kAchieved && sat(j1, k) == kAchieved &&
        sat(j1, k1) == kAchieved)
      return lookup_detail::bilinear(
          lookup_detail::pick(accelerating, current_accel_a, current_decel_a), velocity_mm_s,
          force_n, v, force);
  }
  std::vector<double> column(current_a.size());
  for (std::size_t i = 0; i < current_a.size(); ++i)
    column[i] = this->force(v, current_a[i], accelerating);
  return lookup_detail::invert_piecewise_linear(current_a, column, force).first;
}

inline nlohmann::json read_tables_json(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot open the tables file");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::runtime_error(file.string() + ": not valid JSON: " + e.what());
  }
}

inline TableSet load_table_set(const std::filesystem::path& dir_or_file) {
  const std::filesystem::path file = std::filesystem::is_directory(dir_or_file)
                                         ? dir_or_file / "tables.json"
                                         : dir_or_file;
  return table_set_from_json(read_tables_json(file), file.string());
}

inline TableSet table_set_from_json(const nlohmann::json& j, const std::string& file) {
  const lookup_detail::JsonReader rd{file};
  TableSet t;
  const auto& axes = rd.at(j, "", "axes");
  t.velocity_mm_s = rd.axis(axes, "velocity_mm_s");
  t.current_a = rd.axis(axes, "current_a");
  t.force_n = rd.axis(axes, "force_n");
  const std::size_t nv = t.velocity_mm_s.size(), ni = t.current_a.size(), nf = t.force_n.size();
  const auto& fwd = rd.at(j, "", "forward");
  const auto& inv = rd.at(j, "", "inverse");
  for (const bool acc : {true, false}) {
    const std::string b = acc ? "accelerating" : "decelerating";
    const auto& f = rd.at(fwd, "forward.", b);
    const auto& i = rd.at(inv, "inverse.", b);
    const std::string fp = "forward." + b + ".", ip = "inverse." + b + ".";
    (acc ? t.force_accel_n : t.force_decel_n) =
        rd.grid(rd.at(f, fp, "force_n"), fp + "force_n", ni, nv);
    (acc ? t.force_accel_flags : t.force_decel_flags) =
        rd.flags(rd.at(f, fp, "flags"), fp + "flags", ni, nv);
    (acc ? t.current_accel_a : t.current_decel_a) =
        rd.grid(rd.at(i, ip, "current_a"), ip + "current_a", nv, nf);
    (acc ? t.current_accel_saturation : t.current_decel_saturation) =
        rd.flags(rd.at(i, ip, "saturation"), ip + "saturation", nv, nf);
  }
  const auto& peak = rd.at(j, "", "peak_velocity_mm_s");
  if (!peak.is_number()) throw std::runtime_error(file + ": key 'peak_velocity_mm_s' is not a number");
  t.peak_velocity_mm_s = peak.get<double>();
  if (j.contains("source") && j["source"].is_string()) t.source = j["source"].get<std::string>();
  if (j.contains("warnings") && j["warnings"].is_array())
    for (const auto& w : j["warnings"])
      if (w.is_string()) t.warnings.push_back(w.get<std::string>());
  return t;
}

}  // namespace mrid
