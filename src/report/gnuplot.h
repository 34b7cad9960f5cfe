// Internal to the report stage: a scratch folder that is always removed, a
// gnuplot run with a timeout, and the clean-up that lets gnuplot's SVG files
// be inlined side by side in one HTML page.
#pragma once
#include <sys/types.h>

#include <filesystem>
#include <string>
#include <vector>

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

// gnuplot processes kept for many scripts. `mrid batch` keeps one per job
// (report.h's ReportGnuplots) before forking its campaigns, and a campaign's
// report runs its script in a free one instead of starting gnuplot, which
// costs ~40 ms of CPU (82 shared libraries) of a report's ~150. A script runs
// there as in a process of its own: `load`ed, every figure beginning with
// `reset session`, its output closed after it; an error, a timeout or the
// server's death ends in run_gnuplot's errors. A server that died or was
// stopped is marked and not used again: later reports start their own.
class GnuplotPool {
 public:
  // Starts `servers` gnuplot processes; `folder` (existing, private to this
  // pool) holds their logs and lock files. Throws mrid::Error when gnuplot
  // cannot be started.
  GnuplotPool(int servers, const std::string& executable, const std::filesystem::path& folder);
  ~GnuplotPool();  // closes the servers' input, waits 1 s for them to end, then kills
  GnuplotPool(const GnuplotPool&) = delete;
  GnuplotPool& operator=(const GnuplotPool&) = delete;

  // Runs `script` in a free, live server of `options.executable` and returns
  // true; false when there is none (the caller runs gnuplot itself). A free
  // server is one no process holds the lock of, so forked children of the
  // pool's owner share it. Throws as run_gnuplot does.
  bool try_run(const std::filesystem::path& script, const GnuplotOptions& options) const;

 private:
  struct Server {
    pid_t pid = -1;
    int input = -1, output = -1;  // its stdin (written) and stdout (read)
    std::filesystem::path log, lock, dead;
  };
  void start(int servers, const std::filesystem::path& folder);
  void stop();  // closes every server's input, waits 1 s in all, kills the rest
  void run_in(const Server& server, const std::filesystem::path& script, const GnuplotOptions& options) const;

  std::string executable_;
  std::vector<Server> servers_;
};

// The pool run_gnuplot tries first (nullptr, the default: none).
void use_gnuplot_pool(const GnuplotPool* pool);

// gnuplot's SVG made fit for inlining into HTML: the XML prolog, the
// namespace URLs and the generic <title> removed, and every id (and reference
// to one) prefixed with `id_prefix`, because all figures define the same
// marker ids (gpPt0, …) and ids must be unique within a page. Throws
// mrid::Error naming `file` when it holds no complete <svg> element.
std::string inline_svg(const std::string& svg_text, const std::string& id_prefix,
                       const std::string& file);

}  // namespace mrid::report_internal
