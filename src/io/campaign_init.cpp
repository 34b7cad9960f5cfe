#include "io/campaign_init.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <regex>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/format.h"
#include "core/number_text.h"
#include "io/campaign.h"
#include "io/csv.h"

namespace mrid {
namespace {

namespace fs = std::filesystem;

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

bool valid_utf8(const std::string& s);
std::string comment_text(const std::string& s);

bool is_recording(const fs::path& file) {
  const std::string ext = lower(file.extension().string());
  return ext == ".csv" || ext == ".txt" || ext == ".mat";
}

bool is_mat(const fs::path& file) { return lower(file.extension().string()) == ".mat"; }

// "run_500mA.csv" → 0.5, "damper_0.75A.txt" → 0.75: the last current the name spells.
std::optional<double> current_in_name(const fs::path& file) {
  if (const auto bench = parse_bench_file_name(file.filename().string())) return bench->current_a;
  static const std::regex pattern(R"((\d+(?:\.\d+)?)\s*(mA|A)(?![a-zA-Z]))");
  const std::string stem = file.stem().string();
  std::optional<double> found;
  for (auto it = std::sregex_iterator(stem.begin(), stem.end(), pattern); it != std::sregex_iterator(); ++it) {
    const double value = std::stod((*it)[1].str());
    found = (*it)[2].str() == "mA" ? value / 1000.0 : value;
  }
  return found;
}

// Folders give their recordings sorted by the current their names state (as
// `mrid fit` orders runs), else by name; files are taken in the order given.
std::vector<fs::path> expand_inputs(const std::vector<fs::path>& inputs) {
  std::vector<fs::path> files;
  for (const fs::path& input : inputs) {
    std::error_code ec;
    if (fs::is_directory(input, ec)) {
      std::vector<fs::path> found;
      for (const auto& e : fs::directory_iterator(input))
        if (e.is_regular_file() && is_recording(e.path())) found.push_back(e.path());
      if (found.empty()) throw Error(input.string() + ": no .csv, .txt or .mat recordings in this folder");
      std::sort(found.begin(), found.end(), [](const fs::path& a, const fs::path& b) {
        const auto ia = current_in_name(a);
        const auto ib = current_in_name(b);
        if (ia && ib && *ia != *ib) return *ia < *ib;
        return a.filename() < b.filename();
      });
      files.insert(files.end(), found.begin(), found.end());
    } else if (fs::is_regular_file(input, ec)) {
      if (!is_recording(input))
        throw Error(input.string() + ": not a recording mrid reads (expected .csv, .txt or .mat)");
      files.push_back(input);
    } else {
      throw Error(input.string() + ": no such file or folder");
    }
  }
  for (const fs::path& file : files)
    if (!valid_utf8(file.filename().string()))
      throw Error(comment_text(file.string()) + ": the file name is not UTF-8 text, which a campaign.toml must hold: rename it");
  for (size_t i = 0; i < files.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (fs::weakly_canonical(files[i]) == fs::weakly_canonical(files[j]))
        throw Error(files[i].string() + ": given twice");
  return files;
}

std::string trimmed(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r\"");
  if (first == std::string_view::npos) return "";
  const auto last = s.find_last_not_of(" \t\r\"");
  return std::string(s.substr(first, last - first + 1));
}

std::vector<std::string> cells_of(const std::string& line) {
  const char separator = line.find(',') != std::string::npos   ? ','
                         : line.find(';') != std::string::npos ? ';'
                                                               : '\t';
  std::vector<std::string> cells;
  std::stringstream in(line);
  for (std::string cell; std::getline(in, cell, separator);) cells.push_back(trimmed(cell));
  return cells;
}

bool numeric(const std::string& cell) {
  if (cell.empty()) return false;
  char* end = nullptr;
  std::strtod(cell.c_str(), &end);
  return end && *end == '\0';
}

struct Header {
  std::vector<std::string> names;
  long line = 0;  // 1-based
};

// The header is the line naming both wanted channels, or, with none named,
// the line above the first row that starts with a number (a DAQ preamble's
// "Sampling Rate:  200" lines start with text).
Header find_header(const fs::path& file, const std::optional<std::string>& a,
                   const std::optional<std::string>& b) {
  std::ifstream in(file);
  if (!in) throw Error(file.string() + ": cannot be read");
  std::string line, previous;
  long number = 0;
  for (; std::getline(in, line) && number < 1000; previous = line) {
    ++number;
    const auto cells = cells_of(line);
    if (a && b) {
      if (std::count(cells.begin(), cells.end(), *a) && std::count(cells.begin(), cells.end(), *b))
        return {cells, number};
    } else if (cells.size() >= 2 && numeric(cells[0]) && number > 1) {
      return {cells_of(previous), number - 1};
    }
  }
  return {};
}

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

// A header column holding time in seconds, by its name.
std::optional<std::string> time_column(const std::vector<std::string>& names) {
  static const std::regex pattern(R"((t|time)\s*(_s|\(s\)|\[s\]|s)?)", std::regex::icase);
  for (const auto& n : names)
    if (std::regex_match(n, pattern)) return n;
  return std::nullopt;
}

std::optional<std::string> events_column(const std::vector<std::string>& names) {
  for (const auto& n : names)
    if (lower(n).find("event") != std::string::npos) return n;
  return std::nullopt;
}

std::pair<std::string, std::string> channels_for(const InitOptions& o, const fs::path& file) {
  if (const auto it = o.file_columns.find(file.filename().string()); it != o.file_columns.end())
    return it->second;
  if (is_mat(file)) return {o.displacement.value_or("C1V"), o.force.value_or("C2V")};
  if (!o.displacement || !o.force) return {};
  return {*o.displacement, *o.force};
}

struct ReadFile {
  InitFile info;
  std::optional<std::string> events, time;
};

ReadFile read_export(const InitOptions& o, const fs::path& file) {
  ReadFile r;
  r.info.path = file;
  auto [displacement, force] = channels_for(o, file);
  const bool named = !displacement.empty();
  const Header header = find_header(file, named ? std::optional(displacement) : std::nullopt,
                                    named ? std::optional(force) : std::nullopt);
  if (!named || header.names.empty()) {
    const Header any = find_header(file, std::nullopt, std::nullopt);
    throw Error(file.string() + ": no header line names " +
                (named ? "both '" + displacement + "' and '" + force + "'" : std::string("the channels")) +
                (any.names.empty() ? std::string(" (and no header was found)")
                                   : "; line " + std::to_string(any.line) + " names " + joined(any.names)) +
                ": say which is which with --displacement NAME --force NAME (or --file-columns " +
                file.filename().string() + "=DISPLACEMENT,FORCE)");
  }
  r.info.header = header.names;
  r.info.header_line = header.line;
  r.info.displacement = displacement;
  r.info.force = force;
  r.events = events_column(header.names);
  r.time = o.time ? o.time : time_column(header.names);
  for (const std::optional<std::string>& name : {std::optional(displacement), std::optional(force), r.events, r.time})
    if (name && !valid_utf8(*name))
      throw Error(file.string() + ":" + std::to_string(header.line) + ": column name '" + comment_text(*name) +
                  "' is not UTF-8 text, which a campaign.toml must hold: rename it in the export");
  CsvReadOptions read;
  read.numeric = {displacement, force};
  if (r.time) read.numeric.push_back(*r.time);
  if (o.current) read.numeric.push_back(*o.current);
  if (r.events) read.text.push_back(*r.events);
  read.header_row = header.line;
  const CsvTable table = read_csv(file, read);
  if (r.events) r.info.acquisitions = split_acquisitions(table.text_column(*r.events, file)).size();
  if (r.info.acquisitions == 0) throw Error(file.string() + ": no data rows below the header (line " + std::to_string(header.line) + ")");
  r.info.stated_rate_hz = table.stated_sample_rate_hz;
  r.info.stated_rate_line = table.stated_sample_rate_line;
  if (!r.info.stated_rate_hz && !r.time && !o.sample_rate_hz)
    throw Error(file.string() + ": states no sample rate (no 'Sampling Rate:' line above its header) and has "
                "no time column: give it with --sample-rate-hz HZ (or --time COLUMN)");
  return r;
}

ReadFile read_mat(const InitOptions& o, const fs::path& file) {
  ReadFile r;
  r.info.path = file;
  std::tie(r.info.displacement, r.info.force) = channels_for(o, file);
  r.time = o.time;
  if (!o.time && !o.sample_rate_hz && !parse_bench_file_name(file.filename().string()))
    throw Error(file.string() + ": a .mat file states no sample rate: give it with --sample-rate-hz HZ "
                "(or --time VARIABLE)");
  return r;
}

void assign_currents(const InitOptions& o, std::vector<ReadFile>& files) {
  if (o.current) return;  // read per sample from the channel
  const bool one_each = std::all_of(files.begin(), files.end(), [](const ReadFile& f) { return f.info.acquisitions == 1; });
  if (!o.currents.empty()) {
    if (one_each && o.currents.size() != 1) {
      if (o.currents.size() != files.size())
        throw Error("--currents lists " + std::to_string(o.currents.size()) + " currents for " +
                    std::to_string(files.size()) + " files of one acquisition each (" +
                    files.front().info.path.filename().string() + ", …): give one per file, in the order of the files");
      for (size_t i = 0; i < files.size(); ++i) files[i].info.currents = {o.currents[i]};
    } else {
      for (ReadFile& f : files) {
        if (f.info.acquisitions != o.currents.size())
          throw Error(f.info.path.string() + ": holds " + std::to_string(f.info.acquisitions) +
                      " acquisition" + (f.info.acquisitions == 1 ? "" : "s") + " but --currents lists " +
                      std::to_string(o.currents.size()) + " currents (one per acquisition, in order)");
        f.info.currents = o.currents;
      }
    }
    for (ReadFile& f : files) f.info.currents_from = "--currents";
    return;
  }
  for (ReadFile& f : files) {
    const auto named = current_in_name(f.info.path);
    if (f.info.acquisitions > 1 || !named)
      throw Error(f.info.path.string() + ": " +
                  (f.info.acquisitions > 1 ? "holds " + std::to_string(f.info.acquisitions) + " acquisitions"
                                           : std::string("its name states no current")) +
                  "; give the coil currents with --currents I0,I1,… (A, one per acquisition in order)");
    f.info.currents = {*named};
    f.info.currents_from = "the file name";
  }
}

// The length of the UTF-8 sequence at s[i], 0 when it is not one (TOML
// documents are UTF-8 throughout, comments included).
std::size_t utf8_length(const std::string& s, std::size_t i) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = byte(i);
  const std::size_t n = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
  if (n == 0 || i + n > s.size()) return 0;
  for (std::size_t k = 1; k < n; ++k)
    if ((byte(i + k) >> 6) != 0x2) return 0;
  return n;
}

bool valid_utf8(const std::string& s) {
  for (std::size_t i = 0; i < s.size();) {
    const std::size_t n = utf8_length(s, i);
    if (n == 0) return false;
    i += n;
  }
  return true;
}

// Text for a comment line: control characters and bytes that are not UTF-8
// become '?' (a header's cells may hold anything but a separator).
std::string comment_text(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size();) {
    const std::size_t n = utf8_length(s, i);
    const auto c = static_cast<unsigned char>(s[i]);
    if (n == 0 || (n == 1 && (c < 0x20 || c == 0x7f))) {
      out += '?';
      ++i;
    } else {
      out.append(s, i, n);
      i += n;
    }
  }
  return out;
}

// A TOML basic string: quotes, backslashes and control characters escaped.
// A name that is not UTF-8 cannot be written at all.
// (Not named quoted: std::quoted, found by argument-dependent lookup, takes a
// non-const string better and escapes only quotes.)
std::string toml_string(const std::string& s) {
  if (!valid_utf8(s))
    throw Error("'" + comment_text(s) + "' is not UTF-8 text, which a campaign.toml must hold: rename the "
                "column (or file)");
  std::string out = "\"";
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (u < 0x20 || u == 0x7f) {
      out += fmt::format("\\u{:04X}", u);
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string relative_to_manifest(const fs::path& file, const fs::path& manifest) {
  const fs::path folder = fs::absolute(manifest).parent_path();
  return fs::absolute(file).lexically_normal().lexically_relative(folder.lexically_normal()).generic_string();
}

std::string current_list(const std::vector<double>& currents) {
  std::string out = "[";
  for (size_t i = 0; i < currents.size(); ++i) out += (i ? ", " : "") + general_text(currents[i]);
  return out + "]";
}

struct Shared {
  std::string displacement, force;
  std::optional<std::string> events, time;
};

std::string run_columns(const ReadFile& f, const Shared& shared) {
  std::vector<std::string> parts;
  if (f.info.displacement != shared.displacement) parts.push_back("displacement = " + toml_string(f.info.displacement));
  if (f.info.force != shared.force) parts.push_back("force = " + toml_string(f.info.force));
  if (f.events && f.events != shared.events) parts.push_back("events = " + toml_string(*f.events));
  if (f.time && f.time != shared.time) parts.push_back("time = " + toml_string(*f.time));
  if (parts.empty()) return "";
  std::string out = "columns = { ";
  for (size_t i = 0; i < parts.size(); ++i) out += (i ? ", " : "") + parts[i];
  return out + " }\n";
}

void write_file_comment(std::ostream& out, const ReadFile& f) {
  out << "\n# " << comment_text(f.info.path.filename().string());
  if (f.info.header_line)
    out << ": header on line " << f.info.header_line << " (" << comment_text(joined(f.info.header)) << ")";
  out << "\n#   ";
  if (f.info.stated_rate_hz)
    out << general_text(*f.info.stated_rate_hz) << " Hz as its line " << f.info.stated_rate_line << " states; ";
  else if (f.time)
    out << "sample rate from its time column; ";
  out << f.info.acquisitions << (f.info.acquisitions == 1 ? " acquisition" : " acquisitions");
  if (f.info.acquisitions > 1) out << " (split at its " << comment_text(*f.events) << ")";
  if (!f.info.currents_from.empty()) out << "; currents from " << f.info.currents_from;
  out << "\n";
}

void write_runs(std::ostream& out, const ReadFile& f, const Shared& shared, const fs::path& manifest) {
  const std::string file = "file = " + toml_string(relative_to_manifest(f.info.path, manifest)) + "\n";
  const std::string columns = run_columns(f, shared);
  write_file_comment(out, f);
  if (f.info.acquisitions > 1 && !f.info.currents.empty()) {
    out << "[[file]]                 # one run per acquisition (segment 0, 1, …)\n" << file
        << "currents_a = " << current_list(f.info.currents) << "\n" << columns;
    return;
  }
  for (size_t k = 0; k < f.info.acquisitions; ++k) {
    out << "[[run]]\n" << file;
    if (!f.info.currents.empty()) out << "current_a = " << general_text(f.info.currents[k]) << "\n";
    if (f.info.acquisitions > 1) out << "segment = " << k << "                # acquisitions count from 0\n";
    out << columns;
  }
}

std::string default_name(const InitOptions& o, const std::vector<ReadFile>& files) {
  if (o.name) return *o.name;
  return fs::weakly_canonical(fs::absolute(files.front().info.path)).parent_path().filename().string();
}

std::string compose_text(const InitOptions& o, const std::vector<ReadFile>& files, std::vector<std::string>& warnings) {
  std::ostringstream out;
  Shared shared{files.front().info.displacement, files.front().info.force, std::nullopt, std::nullopt};
  for (const ReadFile& f : files) {
    if (!shared.events) shared.events = f.events;
    if (!shared.time) shared.time = f.time;
  }
  out << "# campaign.toml written by `mrid init` from " << files.size() << " recording"
      << (files.size() == 1 ? "" : "s") << ".\n"
      << "# Fit it as it is: mrid fit " << o.manifest.filename().string() << " -o fit\n"
      << "# Every key is in the campaign.toml reference; a key mrid does not know is an error.\n"
      << "name = " << toml_string(default_name(o, files)) << "\n";
  const bool bench_mat = std::any_of(files.begin(), files.end(), [](const ReadFile& f) {
    return is_mat(f.info.path) && parse_bench_file_name(f.info.path.filename().string());
  });
  if (o.sample_rate_hz)
    out << "sample_rate_hz = " << general_text(*o.sample_rate_hz) << "   # for files that state none\n";
  else if (bench_mat)
    out << "sample_rate_hz = " << general_text(kBenchSampleRateHz) << "   # the reference bench's\n";
  // The bench's file names state the stroke frequency, as `mrid fit FOLDER` reads them.
  std::optional<double> named_frequency;
  bool one_frequency = true;
  for (const ReadFile& f : files) {
    const auto bench = parse_bench_file_name(f.info.path.filename().string());
    if (!bench) continue;
    if (named_frequency && *named_frequency != bench->frequency_hz) one_frequency = false;
    named_frequency = bench->frequency_hz;
  }
  if (named_frequency && one_frequency)
    out << "\n[stroke]\nfrequency_hz = " << general_text(*named_frequency) << "   # from the file names\n";
  out << "\n[calibration]\n";
  const auto calibration = [&](const char* key, const std::optional<double>& value, double fallback,
                               const char* unit, const char* flag) {
    if (value) {
      out << key << " = " << general_text(*value) << "\n";
    } else if (bench_mat) {
      out << key << " = " << general_text(fallback) << "   # the reference bench's\n";
    } else {
      out << key << " = " << general_text(fallback) << "   # mrid's default: CHECK it (" << flag << ")\n";
      warnings.push_back(std::string(flag) + " not given: the manifest uses mrid's default " +
                         general_text(fallback) + " " + unit + "; edit [calibration] if the rig's differs");
    }
  };
  calibration("displacement_mm_per_volt", o.displacement_mm_per_volt, bench_mat ? kBenchMmPerVolt : 1.0, "mm/V",
              "--displacement-mm-per-volt");
  calibration("force_n_per_volt", o.force_n_per_volt, bench_mat ? kBenchNewtonPerVolt : 1000.0, "N/V",
              "--force-n-per-volt");
  if (o.current) out << "current_a_per_volt = " << general_text(o.current_a_per_volt.value_or(1.0)) << "\n";
  out << "\n[columns]\n"
      << "displacement = " << toml_string(shared.displacement) << "\n"
      << "force = " << toml_string(shared.force) << "\n";
  if (shared.events) out << "events = " << toml_string(*shared.events) << "   # DAQ Pause / Resume: a file's acquisitions\n";
  if (shared.time) out << "time = " << toml_string(*shared.time) << "   # seconds\n";
  if (o.current) out << "current = " << toml_string(*o.current) << "   # the coil current per sample\n";
  for (const ReadFile& f : files) write_runs(out, f, shared, o.manifest);
  return out.str();
}

}  // namespace

InitResult compose_campaign(const InitOptions& o) {
  if (o.inputs.empty()) throw Error("mrid init: no recordings given");
  for (const auto& [file, columns] : o.file_columns)
    if (columns.first.empty() || columns.second.empty() || columns.first == columns.second)
      throw Error("--file-columns " + file + ": expected FILE=DISPLACEMENT,FORCE with two different names");
  std::vector<ReadFile> files;
  for (const fs::path& file : expand_inputs(o.inputs))
    files.push_back(is_mat(file) ? read_mat(o, file) : read_export(o, file));
  for (const auto& entry : o.file_columns) {
    const std::string& name = entry.first;  // not a structured binding: lambdas capture it (clang 14)
    if (std::none_of(files.begin(), files.end(), [&](const ReadFile& f) { return f.info.path.filename() == name; }))
      throw Error("--file-columns " + name + ": no such file among the recordings given");
  }
  assign_currents(o, files);
  InitResult result;
  result.manifest_text = compose_text(o, files, result.warnings);
  for (ReadFile& f : files) result.files.push_back(std::move(f.info));
  return result;
}

InitResult init_campaign(const InitOptions& o, bool overwrite) {
  std::error_code ec;
  if (fs::exists(o.manifest, ec) && !overwrite)
    throw Error(o.manifest.string() + ": exists; pass --overwrite to replace it");
  if (lower(o.manifest.extension().string()) != ".toml")
    throw Error(o.manifest.string() + ": a campaign manifest is a .toml file");
  const fs::path folder = fs::absolute(o.manifest).parent_path();
  if (!fs::is_directory(folder, ec)) throw Error(folder.string() + ": no such folder for the manifest");
  InitResult result = compose_campaign(o);
  // Loaded beside its destination (its run paths are relative to it) under a
  // hidden name, exactly as `mrid fit` will read it; only then put in place.
  const fs::path check = folder / ("." + o.manifest.stem().string() + ".init." + std::to_string(::getpid()) + ".toml");
  try {
    {
      std::ofstream out(check);
      out << result.manifest_text;
      if (!out.flush()) throw Error(check.string() + ": cannot be written");
    }
    load_campaign(check);
  } catch (const Error& e) {
    fs::remove(check, ec);
    std::string message = e.what();
    for (auto at = message.find(check.string()); at != std::string::npos; at = message.find(check.string()))
      message.replace(at, check.string().size(), o.manifest.string());
    throw Error(message);
  } catch (...) {
    fs::remove(check, ec);
    throw;
  }
  if (const std::error_code moved = replace_file(check, o.manifest)) {
    fs::remove(check, ec);
    throw Error(o.manifest.string() + ": cannot be written (" + moved.message() + ")");
  }
  return result;
}

}  // namespace mrid
