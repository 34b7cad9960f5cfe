// Every output format of `mrid tables`, staged and then renamed into place.
#include <cstdio>
#include <fstream>
#include <random>
#include <system_error>
#include <unistd.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "io/mat.h"
#include "tables/tables.h"

namespace mrid {

using nlohmann::json;

namespace {

json rows_json(const Grid& g) {
  json rows = json::array();
  for (std::size_t r = 0; r < g.rows; ++r)
    rows.push_back(std::vector<double>(g.values.begin() + r * g.cols,
                                       g.values.begin() + (r + 1) * g.cols));
  return rows;
}

json rows_json(const FlagGrid<std::uint8_t>& g) {
  json rows = json::array();
  for (std::size_t r = 0; r < g.rows; ++r)
    rows.push_back(std::vector<int>(g.values.begin() + r * g.cols,
                                    g.values.begin() + (r + 1) * g.cols));
  return rows;
}

json axis_json(const AxisRange& a) { return {{"min", a.min}, {"max", a.max}, {"step", a.step}}; }

json model_json(const CurrentModel& m) {
  return {{"n", m.shape.n},         {"A", m.shape.A},   {"beta", m.shape.beta},
          {"gamma", m.shape.gamma}, {"c0", m.c0},       {"f0", m.f0},
          {"alpha_poly", m.alpha.coefficients}, {"k0_poly", m.k0.coefficients},
          {"log_A_poly", m.log_A.coefficients}, {"c0_poly", m.c0_poly.coefficients}};
}

json notes_json(const TableSet& t) {
  return json::array(
      {"Forward cells: F(I, v) on the stroke's steady-state loop (source 'model') or from the "
       "measured runs (source 'data'); branch 'accelerating' is a > 0, 'decelerating' a <= 0.",
       "Forward flags (bits): 1 = |v| beyond the stroke's peak velocity (" +
           std::to_string(t.peak_velocity_mm_s) +
           " mm/s): the cell holds the value at peak velocity, not an extrapolation; "
           "2 = current outside the fitted or measured runs' range.",
       "Inverse cells: the smallest current in the current axis range whose force equals the "
       "demand; when no current reaches it, the current whose force is closest. Never NaN.",
       "Inverse saturation codes: 0 = achieved; 1 = demand below every achievable force "
       "(weaker than the 0 A force or of the wrong sign: normally 0 A); 2 = demand above every "
       "achievable force (normally the highest current)."});
}

std::string csv_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

void write_forward_csv(std::ostream& os, const TableSet& t, bool acc) {
  const Grid& g = acc ? t.force_accel_n : t.force_decel_n;
  const auto& f = acc ? t.force_accel_flags : t.force_decel_flags;
  os << "# mrid forward table, " << (acc ? "accelerating (a > 0)" : "decelerating (a <= 0)")
     << " branch. Long format: one row per cell, current-major then velocity.\n"
     << "# flags: bit 1 = |v| beyond the stroke's peak velocity (value at peak held), "
        "bit 2 = current outside the runs' range.\n"
     << "current_A,velocity_mm_s,force_N,flags\n";
  for (std::size_t i = 0; i < g.rows; ++i)
    for (std::size_t j = 0; j < g.cols; ++j)
      os << csv_number(t.current_a[i]) << ',' << csv_number(t.velocity_mm_s[j]) << ','
         << csv_number(g(i, j)) << ',' << int(f(i, j)) << '\n';
}

void write_inverse_csv(std::ostream& os, const TableSet& t, bool acc) {
  const Grid& g = acc ? t.current_accel_a : t.current_decel_a;
  const auto& s = acc ? t.current_accel_saturation : t.current_decel_saturation;
  os << "# mrid inverse table, " << (acc ? "accelerating (a > 0)" : "decelerating (a <= 0)")
     << " branch. Long format: one row per cell, velocity-major then force demand.\n"
     << "# saturation: 0 = achieved, 1 = demand below every achievable force, "
        "2 = demand above every achievable force (closest achievable used).\n"
     << "velocity_mm_s,force_N,current_A,saturation\n";
  for (std::size_t j = 0; j < g.rows; ++j)
    for (std::size_t k = 0; k < g.cols; ++k)
      os << csv_number(t.velocity_mm_s[j]) << ',' << csv_number(t.force_n[k]) << ','
         << csv_number(g(j, k)) << ',' << int(s(j, k)) << '\n';
}

// A float literal valid in C99 and C++ ("%#" keeps the decimal point).
std::string c_float(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%#.9gf", v);
  return buf;
}

template <typename Values, typename Format>
void c_array(std::ostream& os, const std::string& decl, const Values& values, Format fmt) {
  os << decl << " = {";
  std::size_t k = 0;
  for (const auto& v : values) os << (k++ % 8 == 0 ? "\n  " : " ") << fmt(v) << ',';
  os << "\n};\n\n";
}

void write_c_axis_macros(std::ostream& os, const std::string& name, const std::vector<double>& a) {
  os << "#define MRID_TABLES_N_" << name << ' ' << a.size() << '\n'
     << "#define MRID_TABLES_" << name << "_MIN " << c_float(a.front()) << '\n'
     << "#define MRID_TABLES_" << name << "_MAX " << c_float(a.back()) << '\n'
     << "#define MRID_TABLES_" << name << "_STEP "
     << c_float((a.back() - a.front()) / static_cast<double>(a.size() - 1)) << "\n\n";
}

void write_c_header(std::ostream& os, const TableSet& t) {
  os << "/* mrid lookup tables, generated by `mrid tables` (source: " << t.source << ").\n"
     << " * Units: velocity mm/s, current A, force N. Branch ACCEL: a > 0, DECEL: a <= 0.\n"
     << " * Forward FORCE_*[current][velocity]; inverse CURRENT_*[velocity][force].\n"
     << " * Saturation codes: 0 achieved, 1 demand below, 2 demand above the achievable force.\n"
     << " * Valid C99 and C++. */\n"
     << "#ifndef MRID_TABLES_H\n#define MRID_TABLES_H\n\n"
     << "#if defined(__GNUC__)\n#define MRID_TABLES_UNUSED __attribute__((unused))\n#else\n"
     << "#define MRID_TABLES_UNUSED\n#endif\n\n";
  write_c_axis_macros(os, "VELOCITY", t.velocity_mm_s);
  write_c_axis_macros(os, "CURRENT", t.current_a);
  write_c_axis_macros(os, "FORCE", t.force_n);
  os << "#define MRID_TABLES_PEAK_VELOCITY " << c_float(t.peak_velocity_mm_s) << "\n\n";
  const std::string f = "static const float MRID_TABLES_UNUSED ";
  const std::string u = "static const unsigned char MRID_TABLES_UNUSED ";
  const auto flt = [](double v) { return c_float(v); };
  const auto byte = [](std::uint8_t v) { return std::to_string(int(v)); };
  c_array(os, f + "mrid_velocity_mm_s[MRID_TABLES_N_VELOCITY]", t.velocity_mm_s, flt);
  c_array(os, f + "mrid_current_a[MRID_TABLES_N_CURRENT]", t.current_a, flt);
  c_array(os, f + "mrid_force_n[MRID_TABLES_N_FORCE]", t.force_n, flt);
  const std::string fwd = "[MRID_TABLES_N_CURRENT * MRID_TABLES_N_VELOCITY]";
  const std::string inv = "[MRID_TABLES_N_VELOCITY * MRID_TABLES_N_FORCE]";
  os << "/* Row-major flat arrays: FORCE_x[i * N_VELOCITY + j], CURRENT_x[j * N_FORCE + k]. */\n";
  c_array(os, f + "mrid_force_accel_n" + fwd, t.force_accel_n.values, flt);
  c_array(os, f + "mrid_force_decel_n" + fwd, t.force_decel_n.values, flt);
  c_array(os, f + "mrid_current_accel_a" + inv, t.current_accel_a.values, flt);
  c_array(os, f + "mrid_current_decel_a" + inv, t.current_decel_a.values, flt);
  c_array(os, u + "mrid_current_accel_saturation" + inv, t.current_accel_saturation.values, byte);
  c_array(os, u + "mrid_current_decel_saturation" + inv, t.current_decel_saturation.values, byte);
  os << "#endif /* MRID_TABLES_H */\n";
}

Eigen::MatrixXd to_matrix(const Grid& g) {
  Eigen::MatrixXd m(g.rows, g.cols);
  for (std::size_t r = 0; r < g.rows; ++r)
    for (std::size_t c = 0; c < g.cols; ++c) m(r, c) = g(r, c);
  return m;
}

Eigen::RowVectorXd row(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::RowVectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

// The seed's DataLookup.mat: meshgrid(v, I) layout, current down the rows.
std::vector<MatVariable> data_lookup(const TableSet& t) {
  const auto ni = static_cast<Eigen::Index>(t.current_a.size());
  const auto nv = static_cast<Eigen::Index>(t.velocity_mm_s.size());
  const Eigen::MatrixXd vq = row(t.velocity_mm_s).replicate(ni, 1);
  const Eigen::MatrixXd iq = row(t.current_a).transpose().replicate(1, nv);
  return {{"vq", vq}, {"iq", iq}, {"Fqa", to_matrix(t.force_accel_n)},
          {"Fqd", to_matrix(t.force_decel_n)}};
}

// The seed's CurrentLookup.mat, so that interp2(Fia, via, Ia, f, v) works.
std::vector<MatVariable> current_lookup(const TableSet& t) {
  const Eigen::MatrixXd F = row(t.force_n);
  const Eigen::MatrixXd v = row(t.velocity_mm_s).transpose();
  return {{"Fia", F}, {"Fid", F}, {"via", v}, {"vid", v},
          {"Ia", to_matrix(t.current_accel_a)}, {"Id", to_matrix(t.current_decel_a)}};
}

// A staging folder inside `dir`, removed (with anything left in it) on scope exit.
class StagingDir {
 public:
  explicit StagingDir(const std::filesystem::path& dir) {
    std::random_device rd;
    path_ = dir / (".mrid-tables-staging-" + std::to_string(::getpid()) + "-" +
                   std::to_string(rd()));
    std::error_code ec;
    if (!std::filesystem::create_directory(path_, ec))
      throw Error(path_.string() + ": cannot create the staging folder: " + ec.message());
  }
  ~StagingDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  StagingDir(const StagingDir&) = delete;
  StagingDir& operator=(const StagingDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

void write_text(const std::filesystem::path& file, const std::function<void(std::ostream&)>& w) {
  write_text_atomically(file, w);
}

}  // namespace

std::vector<std::string> table_file_names() {
  return {"DataLookup.mat",    "CurrentLookup.mat", "tables.json",       "force_accel.csv",
          "force_decel.csv",   "current_accel.csv", "current_decel.csv", "mrid_tables.h"};
}

json tables_json(const TableSet& t, const TableProvenance& p) {
  json j;
  j["format"] = "mrid-tables";
  j["format_version"] = 1;
  j["source"] = t.source;
  j["units"] = {{"velocity", "mm/s"}, {"current", "A"}, {"force", "N"}};
  j["axes"] = {{"velocity_mm_s", t.velocity_mm_s}, {"current_a", t.current_a},
               {"force_n", t.force_n}};
  j["layout"] = {{"forward", "rows = current_a, columns = velocity_mm_s"},
                 {"inverse", "rows = velocity_mm_s, columns = force_n"}};
  j["peak_velocity_mm_s"] = t.peak_velocity_mm_s;
  j["forward"] = {
      {"accelerating", {{"force_n", rows_json(t.force_accel_n)}, {"flags", rows_json(t.force_accel_flags)}}},
      {"decelerating", {{"force_n", rows_json(t.force_decel_n)}, {"flags", rows_json(t.force_decel_flags)}}}};
  j["inverse"] = {
      {"accelerating", {{"current_a", rows_json(t.current_accel_a)},
                        {"saturation", rows_json(t.current_accel_saturation)}}},
      {"decelerating", {{"current_a", rows_json(t.current_decel_a)},
                        {"saturation", rows_json(t.current_decel_saturation)}}}};
  j["notes"] = notes_json(t);
  j["warnings"] = t.warnings;
  j["provenance"] = {
      {"fit_json", p.fit_json.string()},
      {"model", p.model},
      {"stroke", {{"frequency_hz", p.stroke.frequency_hz}, {"amplitude_mm", p.stroke.amplitude_mm}}},
      {"options",
       {{"velocity_mm_s", axis_json(p.options.velocity_mm_s)},
        {"current_a", axis_json(p.options.current_a)},
        {"force_n", axis_json(p.options.force_n)},
        {"from_data", p.options.from_data},
        {"steps_per_cycle", p.options.steps_per_cycle}}}};
  return j;
}

nlohmann::json table_model_json(const CurrentModel& model) { return model_json(model); }

void write_tables(const std::filesystem::path& dir, const TableSet& t, const TableProvenance& p) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error(dir.string() + ": cannot create the output folder: " + ec.message());
  const json j = tables_json(t, p);
  const StagingDir staging(dir);
  const auto& s = staging.path();
  write_mat(s / "DataLookup.mat", data_lookup(t));
  write_mat(s / "CurrentLookup.mat", current_lookup(t));
  write_text(s / "tables.json", [&](std::ostream& os) { os << j.dump(1) << '\n'; });
  write_text(s / "force_accel.csv", [&](std::ostream& os) { write_forward_csv(os, t, true); });
  write_text(s / "force_decel.csv", [&](std::ostream& os) { write_forward_csv(os, t, false); });
  write_text(s / "current_accel.csv", [&](std::ostream& os) { write_inverse_csv(os, t, true); });
  write_text(s / "current_decel.csv", [&](std::ostream& os) { write_inverse_csv(os, t, false); });
  write_text(s / "mrid_tables.h", [&](std::ostream& os) { write_c_header(os, t); });
  // Everything is complete: each rename is atomic, so every file is either the
  // previous version or the new one, never partial.
  for (const std::string& name : table_file_names()) {
    std::filesystem::rename(s / name, dir / name, ec);
    if (ec) throw Error((dir / name).string() + ": cannot move the new table into place: " + ec.message());
  }
}

}  // namespace mrid
