// Internal to the report stage: the pieces every gnuplot page is drawn with —
// data files, a script of many figures with the house style, and the one
// gnuplot run that turns the script into inline-ready SVG. Shared by the fit
// report (report_figures.h) and the validation page (validation_page.h).
#pragma once
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "report/gnuplot.h"

namespace mrid::report_internal {

// gnuplot single-quoted string: no escapes except '' for a quote.
std::string gp_quote(const std::string& s);

// %.7g: plenty for a plotted value, and short data files.
std::string gp_num(double v);

// Whitespace-separated numeric rows; every failure names the file.
class DataFile {
 public:
  explicit DataFile(std::filesystem::path path);
  template <typename... T>
  void row(const T&... values) {
    bool first = true;
    ((out_ << (first ? "" : " ") << gp_num(values), first = false), ...);
    out_ << '\n';
  }
  void blank() { out_ << '\n'; }
  void close();

 private:
  std::filesystem::path path_;
  std::ofstream out_;
};

// Loops: the key above the plot in one line, where it cannot hide the loop.
inline constexpr const char* kLoopKey = "set key outside top center horizontal noopaque nobox\n";

// One gnuplot script drawing many SVG figures into a scratch folder.
class Script {
 public:
  explicit Script(const std::filesystem::path& dir);
  // Starts a figure: its own terminal size, output file, and a clean state.
  void figure(const std::string& name, int width, int height);
  std::ostream& operator()() { return s_; }
  std::filesystem::path path(const std::string& file) const { return dir_ / file; }
  std::string data(const std::string& file) const { return gp_quote(path(file).string()); }
  const std::vector<std::string>& names() const { return names_; }
  std::string text() const { return s_.str() + "unset output\n"; }

 private:
  std::filesystem::path dir_;
  std::ostringstream s_;
  std::vector<std::string> names_;
};

// Writes the script into its folder (as `script_name`), runs gnuplot once and
// returns each figure's SVG by name, inlined (inline_svg) with ids unique in a page.
std::map<std::string, std::string> render_figures(const Script& script,
                                                  const std::string& script_name,
                                                  const GnuplotOptions& options);

}  // namespace mrid::report_internal
