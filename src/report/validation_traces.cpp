#include "report/validation_traces.h"

#include <cctype>
#include <string>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/format.h"
#include "core/number_text.h"

namespace mrid {

namespace fs = std::filesystem;

std::string trace_file_name(const ValidationSummary& summary, std::size_t index) {
  const RunValidation& run = summary.runs.at(index);
  std::string name = fmt::format("{:02}_{}", index + 1, fs::path(run.file).stem().string());
  if (run.segment) name += "_seg" + std::to_string(*run.segment);
  return name + ".csv";
}

namespace {

void append_row(std::string& line, const ConditionedRun& c, const RunValidation& v, Eigen::Index k) {
  const auto number = [&line](double x) {
    append_json_number(line, x);
    line += ',';
  };
  number(static_cast<double>(k) / c.sample_rate_hz);
  number(c.x_mm[k]);
  number(c.v_mm_s[k]);
  number(c.current_series_a.size() ? c.current_series_a[k] : c.current_a);
  number(c.force_raw_n[k]);
  number(v.predicted_n[k]);
  line += (k >= v.window.first && k < v.window.first + v.window.count) ? "1\n" : "0\n";
}

// Only files named as trace_file_name names them.
bool holds_only_traces(const fs::path& folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) return false;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    const std::string name = entry.path().filename().string();
    const bool trace = name.size() > 7 && std::isdigit(static_cast<unsigned char>(name[0])) &&
                       std::isdigit(static_cast<unsigned char>(name[1])) && name[2] == '_' &&
                       entry.path().extension() == ".csv";
    if (!trace) return false;
  }
  return !ec;
}

}  // namespace

void check_traces_folder(const fs::path& folder) {
  std::error_code ec;
  if (fs::exists(folder, ec) && !holds_only_traces(folder))
    throw Error(folder.string() + ": exists and holds other files than traces; not replacing it");
}

void remove_traces(const fs::path& folder) {
  if (!holds_only_traces(folder)) return;
  std::error_code ec;
  fs::remove_all(folder, ec);
}

std::vector<fs::path> write_validation_traces(const ValidationSummary& summary, const fs::path& folder) {
  if (summary.conditioned.size() != summary.runs.size())
    throw Error("validation traces: " + std::to_string(summary.runs.size()) + " runs scored but " +
                std::to_string(summary.conditioned.size()) + " conditioned");
  check_traces_folder(folder);
  std::error_code ec;
  // The whole set is written beside the folder and swapped in: the folder
  // never mixes traces of two validations, nor holds a partial set.
  const fs::path fresh = temporary_path_for(folder);
  fs::create_directories(fresh, ec);
  if (ec) throw Error(fresh.string() + ": cannot create the traces folder: " + ec.message());
  std::vector<fs::path> written;
  try {
    for (std::size_t i = 0; i < summary.runs.size(); ++i) {
      const ConditionedRun& c = summary.conditioned[i];
      const RunValidation& v = summary.runs[i];
      if (v.predicted_n.size() != c.x_mm.size())
        throw Error(c.file + ": the prediction has " + std::to_string(v.predicted_n.size()) +
                    " samples, the record " + std::to_string(c.x_mm.size()));
      const std::string name = trace_file_name(summary, i);
      write_text_atomically(fresh / name, [&](std::ostream& out) {
        out << "t_s,x_mm,v_mm_s,current_a,force_measured_n,force_predicted_n,scored\n";
        std::string line;
        for (Eigen::Index k = 0; k < c.x_mm.size(); ++k) {
          line.clear();
          append_row(line, c, v, k);
          out << line;
        }
      });
      written.push_back(folder / name);
    }
    const fs::path old = temporary_path_for(folder);
    const bool had = fs::exists(folder, ec);
    if (had) fs::rename(folder, old);
    fs::rename(fresh, folder);
    if (had) fs::remove_all(old, ec);
  } catch (const fs::filesystem_error& e) {
    fs::remove_all(fresh, ec);
    throw Error(folder.string() + ": cannot put the traces in place: " + e.what());
  } catch (...) {
    fs::remove_all(fresh, ec);
    throw;
  }
  return written;
}

}  // namespace mrid
