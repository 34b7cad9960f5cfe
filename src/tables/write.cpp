// Every output format of `mrid tables`, staged and then renamed into place.
#include <exception>
#include <functional>
#include <latch>
#include <random>
#include <system_error>
#include <unistd.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/parallel.h"
#include "core/text_sink.h"
#include "io/mat.h"
#include "tables/controller_files.h"
#include "tables/table_text.h"
#include "tables/tables.h"

namespace mrid {

using nlohmann::json;

namespace {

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

Eigen::MatrixXd to_matrix(const Grid& g) {
  Eigen::MatrixXd m(g.rows, g.cols);
  for (std::size_t r = 0; r < g.rows; ++r)
    for (std::size_t c = 0; c < g.cols; ++c) m(r, c) = g(r, c);
  return m;
}

Eigen::MatrixXd to_matrix(const FlagGrid<std::uint8_t>& g) {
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
  // The flags under names no controller of the seed loads into its workspace.
  return {{"vq", vq}, {"iq", iq}, {"Fqa", to_matrix(t.force_accel_n)},
          {"Fqd", to_matrix(t.force_decel_n)}, {"Fqa_flags", to_matrix(t.force_accel_flags)},
          {"Fqd_flags", to_matrix(t.force_decel_flags)}};
}

// The seed's CurrentLookup.mat, so that interp2(Fia, via, Ia, f, v) works.
std::vector<MatVariable> current_lookup(const TableSet& t) {
  const Eigen::MatrixXd F = row(t.force_n);
  const Eigen::MatrixXd v = row(t.velocity_mm_s).transpose();
  // The saturation masks too (mrid_lookup.m reads them), under names no
  // controller of the seed loads into its workspace.
  return {{"Fia", F}, {"Fid", F}, {"via", v}, {"vid", v},
          {"Ia", to_matrix(t.current_accel_a)}, {"Id", to_matrix(t.current_decel_a)},
          {"Ia_saturation", to_matrix(t.current_accel_saturation)},
          {"Id_saturation", to_matrix(t.current_decel_saturation)}};
}

// Hidden names in `dir` that the new files are written under until all are
// complete; any left over are removed on scope exit. Not a staging folder:
// its mkdir and rmdir cost `mrid tables` 1-4 ms (ext4 rmdir waits on the
// journal), a sixth of the command.
class StagedNames {
 public:
  explicit StagedNames(std::filesystem::path dir) : dir_(std::move(dir)) {
    std::random_device rd;
    prefix_ = kStagedTablePrefix + std::to_string(::getpid()) + "-" + std::to_string(rd()) + "-";
  }
  ~StagedNames() {
    if (all_moved_) return;
    std::error_code ec;
    for (const std::string& name : table_file_names()) std::filesystem::remove(staged(name), ec);
  }
  StagedNames(const StagedNames&) = delete;
  StagedNames& operator=(const StagedNames&) = delete;
  std::filesystem::path staged(const std::string& name) const { return dir_ / (prefix_ + name); }
  void all_moved() { all_moved_ = true; }

 private:
  std::filesystem::path dir_;
  std::string prefix_;
  bool all_moved_ = false;
};

// The forward grids' digits, which three files share: converted by the first
// two jobs of the step that writes the files, which every text file waits
// for (a parallel step of their own cost a thread's start and end: 0.1-1.5
// ms of `mrid tables`' ~20 here). The inverse CSVs, which use the axes
// only, wait too; they come last. parallel_for hands out its jobs in order,
// so both conversions have started before any file waits.
class SharedDigits {
 public:
  explicit SharedDigits(const TableSet& t) : t_(t), digits_(table_text::axis_digits(t)) {}
  static constexpr std::size_t kJobs = 2;
  // Job 0 or 1; never throws, so that the files waiting are always released.
  void convert(std::size_t job) noexcept {
    const bool acc = job == 0;
    try {
      (acc ? digits_.force_accel : digits_.force_decel) = table_text::grid_digits(acc ? t_.force_accel_n : t_.force_decel_n);
    } catch (...) {
      error_[job] = std::current_exception();
    }
    ready_.count_down();
  }
  const table_text::TableDigits& get() {
    ready_.wait();
    for (const std::exception_ptr& e : error_)
      if (e) std::rethrow_exception(e);
    return digits_;
  }

 private:
  const TableSet& t_;
  table_text::TableDigits digits_;
  std::latch ready_{kJobs};
  std::exception_ptr error_[kJobs];
};

// A new file put in place, and whether its previous version waits at the
// staged name.
struct Placed {
  std::filesystem::path staged, target;
  bool previous_at_staged;
};

// Undoes `placed`, last first, with the step that placed them: each
// previous version swapped back under its name, each new file without one
// moved back to its staged name (which StagedNames then removes). Best
// effort: it runs on the way to reporting another error.
void put_back(const std::vector<Placed>& placed) {
  for (auto it = placed.rbegin(); it != placed.rend(); ++it) {
    bool swapped = false;
    if (it->previous_at_staged)
      put_in_place(it->staged, it->target, swapped);
    else
      put_in_place(it->target, it->staged, swapped);
  }
}

// The tables are in place: failing to delete a previous version (or to
// start a thread for it) leaves a hidden leftover, not a wrong output.
void delete_previous(const std::vector<Placed>& placed) noexcept {
  std::vector<const Placed*> previous;
  for (const Placed& p : placed)
    if (p.previous_at_staged) previous.push_back(&p);
  const auto remove = [&](std::size_t k) { ::unlink(previous[k]->staged.c_str()); };
  try {
    parallel_for(previous.size(), thread_count(0, previous.size()), remove);
  } catch (...) {
    for (std::size_t k = 0; k < previous.size(); ++k) remove(k);
  }
}

}  // namespace

std::vector<std::string> table_file_names() {
  return {"DataLookup.mat",    "CurrentLookup.mat", "tables.json",       "force_accel.csv",
          "force_decel.csv",   "current_accel.csv", "current_decel.csv", "mrid_tables.h",
          "mrid_lookup.h",     "mrid_lookup.m"};
}

// tables.json but for its axes and grids (table_text writes those).
static json tables_json_meta(const TableSet& t, const TableProvenance& p) {
  json j;
  j["format"] = "mrid-tables";
  j["format_version"] = 1;
  j["source"] = t.source;
  j["units"] = {{"velocity", "mm/s"}, {"current", "A"}, {"force", "N"}};
  j["layout"] = {{"forward", "rows = current_a, columns = velocity_mm_s"},
                 {"inverse", "rows = velocity_mm_s, columns = force_n"}};
  j["peak_velocity_mm_s"] = t.peak_velocity_mm_s;
  j["notes"] = notes_json(t);
  j["warnings"] = t.warnings;
  j["saturated_fraction"] = {{"accelerating", saturated_fraction(t.current_accel_saturation)},
                             {"decelerating", saturated_fraction(t.current_decel_saturation)},
                             {"both", saturated_fraction(t)}};
  j["provenance"] = {
      {"fit_json", p.fit_json.string()},
      {"model", p.model},
      {"stroke", {{"frequency_hz", p.stroke.frequency_hz}, {"amplitude_mm", p.stroke.amplitude_mm}}},
      {"options",
       {{"velocity_mm_s", axis_json(p.options.velocity_mm_s)},
        {"current_a", axis_json(p.options.current_a)},
        {"force_n", axis_json(p.options.force_n)},
        {"axes_from", p.axes_from},
        {"from_data", p.options.from_data},
        {"steps_per_cycle", p.options.steps_per_cycle}}}};
  return j;
}

nlohmann::json table_model_json(const CurrentModel& model) { return model_json(model); }

nlohmann::json table_model_json(const FitRecord& record) {
  if (!record.family) return model_json(record.summary.joint.model);
  json j = to_json(record.family->joint);
  for (const char* fit_only : {"converged", "termination", "iterations", "rmse_n", "seconds"}) j.erase(fit_only);
  return j;
}

void write_tables(const std::filesystem::path& dir, const TableSet& t, const TableProvenance& p) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error(dir.string() + ": cannot create the output folder: " + ec.message());
  StagedNames staging(dir);
  SharedDigits digits(t);
  const auto text = [&](std::function<void(TextSink&, const table_text::TableDigits&)> compose) {
    return [&digits, compose = std::move(compose)](const std::filesystem::path& file) {
      write_streamed_atomically(file, [&](TextSink& o) { compose(o, digits.get()); });
    };
  };
  // The longest first, so that the short ones fill in around them.
  const std::vector<std::pair<std::string, std::function<void(const std::filesystem::path&)>>> files = {
      {"mrid_tables.h", text([&](TextSink& o, const auto& d) { table_text::c_header(o, t, d); })},
      {"tables.json", text([&](TextSink& o, const auto& d) { table_text::tables_json(o, t, d, tables_json_meta(t, p)); })},
      {"DataLookup.mat", [&](const std::filesystem::path& file) { write_mat(file, data_lookup(t)); }},
      {"force_accel.csv", text([&](TextSink& o, const auto& d) { table_text::forward_csv(o, t, d, true); })},
      {"force_decel.csv", text([&](TextSink& o, const auto& d) { table_text::forward_csv(o, t, d, false); })},
      {"CurrentLookup.mat", [&](const std::filesystem::path& file) { write_mat(file, current_lookup(t)); }},
      {"current_accel.csv", text([&](TextSink& o, const auto& d) { table_text::inverse_csv(o, t, d, true); })},
      {"current_decel.csv", text([&](TextSink& o, const auto& d) { table_text::inverse_csv(o, t, d, false); })},
      {"mrid_lookup.h", [](const std::filesystem::path& file) {
         write_text_atomically(file, [](std::ostream& o) { o << kLookupHeaderC; });
       }},
      {"mrid_lookup.m", [](const std::filesystem::path& file) {
         write_text_atomically(file, [](std::ostream& o) { o << kLookupMatlab; });
       }}};
  const std::size_t jobs = SharedDigits::kJobs + files.size();
  parallel_for(jobs, thread_count(0, jobs), [&](std::size_t k) {
    if (k < SharedDigits::kJobs) return digits.convert(k);
    const auto& [name, write] = files[k - SharedDigits::kJobs];
    write(staging.staged(name));
  });
  // Everything is complete: each step is atomic, so every file is either the
  // previous version or the new one, never partial; and where one cannot be
  // put in place, those before it are put back, so that the folder holds the
  // previous set. The previous versions are deleted once all are in place,
  // in parallel.
  std::vector<Placed> placed;
  for (const auto& file : files) {
    const std::string& name = file.first;
    Placed now{staging.staged(name), dir / name, false};
    ec = put_in_place(now.staged, now.target, now.previous_at_staged);
    if (ec) {
      put_back(placed);
      throw Error(now.target.string() + ": cannot move the new table into place: " + ec.message());
    }
    placed.push_back(std::move(now));
  }
  staging.all_moved();
  delete_previous(placed);
}

}  // namespace mrid
