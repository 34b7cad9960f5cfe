#include "report/figure_script.h"

#include <cstdio>

#include "core/error.h"
#include "core/number_text.h"

namespace mrid::report_internal {

namespace fs = std::filesystem;

namespace {

constexpr const char* kPreamble = R"(set encoding utf8
set termoption noenhanced
set grid lc rgb '#d8d8d8' lw 0.6
set border lc rgb '#444444'
set style line 1 lc rgb '#8c8c8c' lw 1.6
set style line 2 lc rgb '#d62728' lw 1.1
set style line 3 lc rgb '#1f77b4' lw 1.0
set style line 4 lc rgb '#1f77b4' lw 1.4
set style line 5 lc rgb '#ff7f0e' lw 1.4 dt 2
set key Left reverse opaque box lc rgb '#cccccc' samplen 1.5 spacing 1.1 font ',9'
set palette defined (0 '#440154', 1 '#3b528b', 2 '#21918c', 3 '#5ec962', 4 '#fde725')
)";

std::string read_svg(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(file.string() + ": gnuplot did not write this figure");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

std::string gp_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("''") : std::string(1, c);
  return q + "'";
}

// Seven digits ("%.7g") resolve far finer than a figure's pixels.
std::string gp_num(double v) {
  std::string s;
  append_general(s, v, 7);
  return s;
}

DataFile::DataFile(fs::path path) : path_(std::move(path)), out_(path_) {
  if (!out_) throw Error(path_.string() + ": cannot write a report data file");
}

void DataFile::close() {
  out_.close();
  if (!out_) throw Error(path_.string() + ": writing a report data file failed");
}

Script::Script(const fs::path& dir) : dir_(dir) { s_ << kPreamble; }

void Script::figure(const std::string& name, int width, int height) {
  s_ << "reset session\n" << kPreamble << "set terminal svg size " << width << "," << height
     << " font 'sans,10' background rgb 'white'\n"
     << "set output " << gp_quote((dir_ / (name + ".svg")).string()) << "\n";
  names_.push_back(name);
}

std::map<std::string, std::string> render_figures(const Script& sc, const std::string& script_name,
                                                  const GnuplotOptions& options) {
  const fs::path script = sc.path(script_name);
  {
    std::ofstream out(script);
    out << sc.text();
    if (!out) throw Error(script.string() + ": cannot write the gnuplot script");
  }
  run_gnuplot(script, sc.path("gnuplot.log"), options);

  std::map<std::string, std::string> svgs;
  int k = 0;
  for (const std::string& name : sc.names()) {
    const fs::path file = sc.path(name + ".svg");
    std::ostringstream prefix;
    prefix << "f" << k++ << "-";
    svgs[name] = inline_svg(read_svg(file), prefix.str(), file.string());
  }
  return svgs;
}

}  // namespace mrid::report_internal
