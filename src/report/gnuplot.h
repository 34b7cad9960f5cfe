// Internal to the report stage: a scratch folder that is always removed, a
// gnuplot run with a timeout, and the clean-up that lets gnuplot's SVG files
// be inlined side by side in one HTML page.
#pragma once
#include <filesystem>
#include <string>

namespace mrid::report_internal {

// A fresh, uniquely named folder under std::filesystem::temp_directory_path()
// (so $TMPDIR is honoured), removed with everything in it on destruction.
class ScratchFolder {
 public:
  explicit ScratchFolder(const std::string& prefix);
  ~ScratchFolder();
  ScratchFolder(const ScratchFolder&) = delete;
  ScratchFolder& operator=(const ScratchFolder&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

struct GnuplotOptions {
  std::string executable = "gnuplot";  // looked up on PATH unless it contains '/'
  double timeout_s = 120.0;            // killed (and an error thrown) after this long
};

// Runs `executable script` with stdin from /dev/null and stdout/stderr into
// `log` (the tail of which goes into error messages). Throws mrid::Error when
// gnuplot is not installed, exits with an error, or times out.
void run_gnuplot(const std::filesystem::path& script, const std::filesystem::path& log,
                 const GnuplotOptions& options);

// gnuplot's SVG made fit for inlining into HTML: the XML prolog, the
// namespace URLs and the generic <title> removed, and every id (and reference
// to one) prefixed with `id_prefix`, because all figures define the same
// marker ids (gpPt0, …) and ids must be unique within a page. Throws
// mrid::Error naming `file` when it holds no complete <svg> element.
std::string inline_svg(const std::string& svg_text, const std::string& id_prefix,
                       const std::string& file);

}  // namespace mrid::report_internal
