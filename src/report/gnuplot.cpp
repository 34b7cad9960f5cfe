#include "report/gnuplot.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/file.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdlib>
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
#include "core/file_util.h"
#include "report/figure_script.h"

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
std::string tail_of(std::string text) {
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  std::size_t pos = text.size();
  for (int lines = 0; lines < 6 && pos != std::string::npos && pos > 0; ++lines)
    pos = text.rfind('\n', pos - 1);
  return pos == std::string::npos ? text : text.substr(pos + 1);
}

std::string log_tail(const fs::path& log) { return tail_of(read_text(log)); }

Error timed_out(const GnuplotOptions& options) {
  std::ostringstream m;
  m << "gnuplot ('" << options.executable << "') did not finish within " << options.timeout_s
    << " s and was stopped";
  return Error(m.str());
}

const GnuplotPool* g_pool = nullptr;

// The server's input is closed (it died before the script was sent).
struct ServerGone {};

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

// `exe` (looked up on PATH unless it holds a '/') with `argument` when not
// empty; the posix_spawn error number, 0 when it started.
int spawn(pid_t& pid, const std::string& exe, const std::string& argument,
          const posix_spawn_file_actions_t* actions, const posix_spawnattr_t* attributes) {
  std::string arg0 = exe, arg1 = argument;
  char* argv[] = {arg0.data(), argument.empty() ? nullptr : arg1.data(), nullptr};
  return exe.find('/') == std::string::npos ? posix_spawnp(&pid, exe.c_str(), actions, attributes, argv, environ)
                                            : posix_spawn(&pid, exe.c_str(), actions, attributes, argv, environ);
}

pid_t spawn_gnuplot(const fs::path& script, const fs::path& log, const std::string& exe) {
  const SpawnActions actions(log);
  pid_t pid = 0;
  const bool search_path = exe.find('/') == std::string::npos;
  const int rc = spawn(pid, exe, script.string(), actions.get(), nullptr);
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
  if (g_pool && g_pool->try_run(script, options)) return;
  const pid_t pid = spawn_gnuplot(script, log, options.executable);
  const int status = wait_with_timeout(pid, options.timeout_s);
  if (status == -1) throw timed_out(options);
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

// A pipe whose both ends close on exec: only the server's dup2'd copies
// reach gnuplot, and no other server inherits them (its stdin would then
// never see end-of-file).
std::array<int, 2> cloexec_pipe() {
  std::array<int, 2> fds{-1, -1};
  if (pipe2(fds.data(), O_CLOEXEC) != 0) throw Error(std::string("cannot create a pipe for gnuplot: ") + std::strerror(errno));
  return fds;
}

// False when the server has gone (EPIPE). SIGPIPE is blocked meanwhile, and
// one it raised is taken, so that neither this process nor the gnuplots it
// may start later inherit a changed disposition.
bool write_all(int fd, const std::string& text) {
  sigset_t pipe_signal, before;
  sigemptyset(&pipe_signal);
  sigaddset(&pipe_signal, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &pipe_signal, &before);
  bool ok = true;
  for (std::size_t done = 0; done < text.size();) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      ok = false;
      const timespec now{0, 0};
      sigtimedwait(&pipe_signal, nullptr, &now);
      break;
    }
    done += static_cast<std::size_t>(n);
  }
  pthread_sigmask(SIG_SETMASK, &before, nullptr);
  return ok;
}

void mark_dead(const fs::path& dead) { std::ofstream{dead}; }

// Holds an flock(2) lock through a descriptor of its own (a fresh open:
// locks taken through an inherited descriptor would be shared with the
// processes that inherited it).
class FileLock {
 public:
  explicit FileLock(const fs::path& file) : fd_(::open(file.c_str(), O_RDWR | O_CLOEXEC)) {
    if (fd_ >= 0 && flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd_);
      fd_ = -1;
    }
  }
  ~FileLock() {
    if (fd_ >= 0) ::close(fd_);
  }
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;
  bool held() const { return fd_ >= 0; }

 private:
  int fd_;
};

}  // namespace

GnuplotPool::GnuplotPool(int servers, const std::string& executable, const fs::path& folder)
    : executable_(executable) {
  try {
    start(servers, folder);
  } catch (...) {
    stop();  // the servers started so far
    throw;
  }
}

void GnuplotPool::start(int servers, const fs::path& folder) {
  const std::string& executable = executable_;
  for (int k = 0; k < servers; ++k) {
    Server sv;
    sv.log = folder / ("server-" + std::to_string(k) + ".log");
    sv.lock = folder / ("server-" + std::to_string(k) + ".lock");
    sv.dead = folder / ("server-" + std::to_string(k) + ".dead");
    std::ofstream{sv.lock};
    const auto in = cloexec_pipe();
    std::array<int, 2> out{};
    try {
      out = cloexec_pipe();
    } catch (...) {
      ::close(in[0]);
      ::close(in[1]);
      throw;
    }
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, in[0], 0);
    posix_spawn_file_actions_adddup2(&actions, out[1], 1);
    posix_spawn_file_actions_addopen(&actions, 2, sv.log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    // A process group of its own: a Ctrl-C at the terminal would make gnuplot
    // abandon the script it runs and report success. The batch's campaigns
    // see the interrupt and stop; the server ends with the pool.
    posix_spawnattr_t attributes;
    posix_spawnattr_init(&attributes);
    posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETPGROUP);
    posix_spawnattr_setpgroup(&attributes, 0);
    const int rc = spawn(sv.pid, executable, "", &actions, &attributes);
    posix_spawnattr_destroy(&attributes);
    posix_spawn_file_actions_destroy(&actions);
    ::close(in[0]);
    ::close(out[1]);
    sv.input = in[1];
    sv.output = out[0];
    if (rc != 0) {
      ::close(sv.input);
      ::close(sv.output);
      throw Error("cannot start gnuplot ('" + executable + "'): " + std::strerror(rc));
    }
    servers_.push_back(sv);
  }
}

GnuplotPool::~GnuplotPool() { stop(); }

void GnuplotPool::stop() {
  for (const Server& sv : servers_) {
    ::close(sv.input);  // end of input: gnuplot exits
    ::close(sv.output);
  }
  // One second in all; wait_with_timeout kills and reaps a server still running then.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(1);
  for (const Server& sv : servers_) {
    const std::chrono::duration<double> left = deadline - std::chrono::steady_clock::now();
    try {
      wait_with_timeout(sv.pid, std::max(0.01, left.count()));
    } catch (const Error&) {  // not ours to wait for any more: nothing to do
    }
  }
}

bool GnuplotPool::try_run(const fs::path& script, const GnuplotOptions& options) const {
  if (options.executable != executable_) return false;
  for (const Server& sv : servers_) {
    if (fs::exists(sv.dead)) continue;
    const FileLock lock(sv.lock);
    if (!lock.held() || fs::exists(sv.dead)) continue;  // in use, or died meanwhile
    // A server whose input is gone is marked, and the report starts its own.
    try {
      run_in(sv, script, options);
      return true;
    } catch (const ServerGone&) {
      mark_dead(sv.dead);
      return false;
    }
  }
  return false;
}

void GnuplotPool::run_in(const Server& sv, const fs::path& script, const GnuplotOptions& options) const {
  // Unique even when a killed campaign's pid comes back with a later one.
  static const std::string nonce = [] {
    std::random_device rd;
    return std::to_string(rd()) + std::to_string(rd());
  }();
  static std::atomic<int> runs{0};
  const std::string token = std::to_string(getpid()) + "-" + nonce + "-" + std::to_string(++runs);
  const std::uintmax_t log_from = file_size_or_zero(sv.log);
  // The terminal a fresh gnuplot has, the script, then whether it ended or
  // failed: the last figure's output closed, the error number reported on
  // stdout with the token, and cleared.
  const std::string commands = "set terminal unknown\nload " + gp_quote(script.string()) + "\nunset output\nset print '-'\n" +
                               "print sprintf('mrid-done " + token + " %d', GPVAL_ERRNO)\nreset errors\nset print\n";
  if (!write_all(sv.input, commands)) throw ServerGone{};
  const std::string done = "mrid-done " + token + " ";
  const auto log_tail_since = [&] {  // what gnuplot said about this script
    return tail_of(read_text(sv.log).substr(std::min<std::uintmax_t>(log_from, file_size_or_zero(sv.log))));
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(options.timeout_s);
  std::string pending;
  for (;;) {
    // Anything else on stdout (a script's prints, the marker of an earlier,
    // abandoned script) is passed over.
    if (const std::size_t at = pending.find(done); at != std::string::npos) {
      if (pending.find('\n', at) != std::string::npos) {
        if (std::atoi(pending.c_str() + at + done.size()) == 0) return;
        const std::string tail = log_tail_since();
        throw Error("gnuplot ('" + options.executable + "') failed" + (tail.empty() ? "" : ": " + tail));
      }
    } else if (pending.size() > 2 * done.size()) {
      pending.erase(0, pending.size() - done.size());
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    pollfd p{sv.output, POLLIN, 0};
    const int ready = left.count() > 0 ? ::poll(&p, 1, static_cast<int>(std::min<long long>(left.count(), 1000))) : 0;
    if (ready < 0 && errno == EINTR) continue;
    if (ready == 0) {
      if (std::chrono::steady_clock::now() < deadline) continue;
      kill(sv.pid, SIGKILL);
      mark_dead(sv.dead);
      throw timed_out(options);
    }
    char buf[4096];
    const ssize_t n = ::read(sv.output, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {  // gnuplot ended in the middle of the script
      mark_dead(sv.dead);
      const std::string tail = log_tail_since();
      throw Error("gnuplot ('" + options.executable + "') failed (it ended)" + (tail.empty() ? "" : ": " + tail));
    }
    pending.append(buf, static_cast<std::size_t>(n));
  }
}

void use_gnuplot_pool(const GnuplotPool* pool) { g_pool = pool; }

namespace {

void replace_all(std::string& s, const std::string& from, const std::string& to) {
  for (std::size_t pos = s.find(from); pos != std::string::npos; pos = s.find(from, pos + to.size()))
    s.replace(pos, from.size(), to);
}

// gnuplot opens and at once closes a group here and there, with attributes
// that depend on what the same process drew before (the last stroke colour:
// a kept gnuplot, see GnuplotPool, wrote `rgb( 68, 68, 68)` where a fresh one
// wrote `currentColor`). Such a group draws nothing.
void drop_empty_groups(std::string& s) {
  const std::string close = "</g>";
  std::string out;
  out.reserve(s.size());
  std::size_t from = 0;
  for (std::size_t at = s.find(close); at != std::string::npos; at = s.find(close, at + close.size())) {
    std::size_t gt = at;  // the '>' before </g>, across whitespace
    while (gt > from && std::isspace(static_cast<unsigned char>(s[gt - 1]))) --gt;
    if (gt == from || s[gt - 1] != '>') continue;
    const std::size_t lt = s.rfind('<', gt - 1);
    if (lt == std::string::npos || lt < from || s.compare(lt, 3, "<g ") != 0 || s[gt - 2] == '/') continue;
    std::size_t next = at + close.size();
    if (next < s.size() && s[next] == '\n') ++next;
    out.append(s, from, lt - from);
    from = next;
    at = next - close.size();
  }
  out.append(s, from, std::string::npos);
  s = std::move(out);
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
  drop_empty_groups(s);
  return prefix_ids(s, id_prefix);
}

}  // namespace mrid::report_internal
