#include "report/gnuplot.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <map>
#include <random>
#include <cctype>
#include <sstream>
#include <thread>
#include <vector>

#include "core/error.h"

extern char** environ;

namespace mrid::report_internal {

namespace fs = std::filesystem;

ScratchFolder::ScratchFolder(const std::string& prefix) {
  const fs::path base = fs::temp_directory_path();
  std::random_device rd;
  for (int attempt = 0; attempt < 100; ++attempt) {
    std::ostringstream name;
    name << prefix << getpid() << "-" << std::hex << rd() << rd();
    const fs::path candidate = base / name.str();
    std::error_code ec;
    if (fs::create_directory(candidate, ec)) {  // false when it already exists
      path_ = candidate;
      return;
    }
    if (ec) throw Error(candidate.string() + ": cannot create a scratch folder: " + ec.message());
  }
  throw Error(base.string() + ": cannot create a uniquely named scratch folder");
}

ScratchFolder::~ScratchFolder() {
  std::error_code ec;  // a destructor must not throw; nothing useful to do on failure
  fs::remove_all(path_, ec);
}

namespace {

std::string read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The last few lines of gnuplot's output: the error is at the end.
std::string log_tail(const fs::path& log) {
  std::string text = read_text(log);
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  std::size_t pos = text.size();
  for (int lines = 0; lines < 6 && pos != std::string::npos && pos > 0; ++lines)
    pos = text.rfind('\n', pos - 1);
  return pos == std::string::npos ? text : text.substr(pos + 1);
}

class SpawnActions {
 public:
  explicit SpawnActions(const fs::path& log) {
    posix_spawn_file_actions_init(&actions_);
    posix_spawn_file_actions_addopen(&actions_, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&actions_, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    posix_spawn_file_actions_adddup2(&actions_, 1, 2);
  }
  ~SpawnActions() { posix_spawn_file_actions_destroy(&actions_); }
  const posix_spawn_file_actions_t* get() const { return &actions_; }

 private:
  posix_spawn_file_actions_t actions_;
};

pid_t spawn_gnuplot(const fs::path& script, const fs::path& log, const std::string& exe) {
  const SpawnActions actions(log);
  std::string arg0 = exe, arg1 = script.string();
  char* argv[] = {arg0.data(), arg1.data(), nullptr};
  pid_t pid = 0;
  const bool search_path = exe.find('/') == std::string::npos;
  const int rc = search_path ? posix_spawnp(&pid, exe.c_str(), actions.get(), nullptr, argv, environ)
                             : posix_spawn(&pid, exe.c_str(), actions.get(), nullptr, argv, environ);
  if (rc == ENOENT)
    throw Error("gnuplot not found (looked for '" + exe +
                "'" + (search_path ? " on PATH" : "") +
                "): install it with apt-get install gnuplot-nox, or name the executable "
                "with --gnuplot");
  if (rc != 0) throw Error("cannot run gnuplot ('" + exe + "'): " + std::strerror(rc));
  return pid;
}

// Exit status, or std::nullopt-like -1 after killing it at the deadline.
int wait_with_timeout(pid_t pid, double timeout_s) {
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    int status = 0;
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) return status;
    if (r < 0 && errno != EINTR) throw Error(std::string("waiting for gnuplot: ") + std::strerror(errno));
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

}  // namespace

void run_gnuplot(const fs::path& script, const fs::path& log, const GnuplotOptions& options) {
  const pid_t pid = spawn_gnuplot(script, log, options.executable);
  const int status = wait_with_timeout(pid, options.timeout_s);
  if (status == -1) {
    std::ostringstream m;
    m << "gnuplot ('" << options.executable << "') did not finish within " << options.timeout_s
      << " s and was stopped";
    throw Error(m.str());
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return;
  std::ostringstream m;
  m << "gnuplot ('" << options.executable << "') failed ";
  if (WIFEXITED(status))
    m << "with exit status " << WEXITSTATUS(status);
  else
    m << "on signal " << WTERMSIG(status);
  const std::string tail = log_tail(log);
  if (!tail.empty()) m << ": " << tail;
  throw Error(m.str());
}

namespace {

void replace_all(std::string& s, const std::string& from, const std::string& to) {
  for (std::size_t pos = s.find(from); pos != std::string::npos; pos = s.find(from, pos + to.size()))
    s.replace(pos, from.size(), to);
}

void erase_between(std::string& s, const std::string& open, const std::string& close) {
  for (std::size_t a = s.find(open); a != std::string::npos; a = s.find(open, a)) {
    const std::size_t b = s.find(close, a + open.size());
    if (b == std::string::npos) return;
    s.erase(a, b + close.size() - a);
  }
}

// Prefixes every id="…" / id='…'. gnuplot itself repeats some ids within one
// file (a plot's group, e.g. for error bars); repeats get a -2, -3, … suffix.
// Nothing references those, and a reference would resolve to the first anyway.
std::string prefix_ids(const std::string& s, const std::string& prefix) {
  // A scan, not std::regex: a report's SVG is megabytes, and libstdc++'s
  // regex took most of the report's own time on it.
  auto word = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; };
  std::map<std::string, int> seen;
  std::string out;
  out.reserve(s.size() + s.size() / 16);
  std::size_t last = 0;
  for (std::size_t at = s.find("id=", 0); at != std::string::npos; at = s.find("id=", at + 3)) {
    if ((at > 0 && word(s[at - 1])) || at + 3 >= s.size()) continue;
    const char q = s[at + 3];
    if (q != '"' && q != '\'') continue;
    const std::size_t close = s.find(q, at + 4);
    if (close == std::string::npos) break;
    const std::string id = s.substr(at + 4, close - at - 4);
    if (id.find_first_of("'\"") != std::string::npos) continue;
    const int n = ++seen[id];
    out.append(s, last, at - last);
    out += "id=";
    out += q;
    out += prefix;
    out += id;
    if (n > 1) out.append(1, '-').append(std::to_string(n));
    out += q;
    last = close + 1;
    at = close - 2;  // the search resumes after the closing quote
  }
  out.append(s, last, std::string::npos);
  return out;
}

}  // namespace

std::string inline_svg(const std::string& svg_text, const std::string& id_prefix,
                       const std::string& file) {
  const std::size_t start = svg_text.find("<svg");
  const std::size_t end = svg_text.rfind("</svg>");
  if (start == std::string::npos || end == std::string::npos || end < start)
    throw Error(file + ": gnuplot wrote no complete <svg> element");
  std::string s = svg_text.substr(start, end + 6 - start);
  // HTML5 knows the SVG and xlink namespaces; the URLs would only make the
  // page look as if it referenced the web.
  erase_between(s, "xmlns=\"", "\"");
  erase_between(s, "xmlns:xlink=\"", "\"");
  replace_all(s, "<title>Gnuplot</title>", "");
  for (const char* q : {"'", "\""})
    replace_all(s, std::string("href=") + q + "#", std::string("href=") + q + "#" + id_prefix);
  replace_all(s, "url(#", "url(#" + id_prefix);
  return prefix_ids(s, id_prefix);
}

}  // namespace mrid::report_internal
