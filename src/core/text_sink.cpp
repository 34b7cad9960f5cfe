#include "core/text_sink.h"

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>
#include <fcntl.h>
#include <unistd.h>

#include "core/atomic_file.h"
#include "core/error.h"

namespace mrid {

// Not value-initialised: the chunk is written before it is read.
TextSink::TextSink() : chunk_(new char[kChunk]) {}

TextSink::~TextSink() = default;

void TextSink::put(std::string_view s) {
  while (!s.empty()) {
    const std::size_t n = std::min(s.size(), kChunk);
    std::memcpy(room(n), s.data(), n);
    used_ += n;
    s.remove_prefix(n);
  }
}

void TextSink::make_room(std::size_t n) {
  if (n > kChunk) throw std::logic_error("TextSink::room: " + std::to_string(n) + " characters asked, more than a chunk");
  flush();
}

void TextSink::flush() {
  if (used_ == 0) return;
  const std::size_t n = used_;
  used_ = 0;  // before consume(), which may throw: a sink that failed holds nothing
  consume({chunk_.get(), n});
}

namespace {

class FileSink final : public TextSink {
 public:
  FileSink(const std::filesystem::path& tmp, const std::filesystem::path& target) : target_(target) {
    fd_ = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
    if (fd_ < 0) fail("cannot open for writing (missing folder or no permission?)");
  }
  ~FileSink() override {
    if (fd_ >= 0) ::close(fd_);
  }
  void finish() {
    flush();
    const int fd = fd_;
    fd_ = -1;
    if (::close(fd) != 0) fail("write failed");  // a deferred write error shows here
  }

 private:
  void consume(std::string_view bytes) override {
    while (!bytes.empty()) {
      const ssize_t n = ::write(fd_, bytes.data(), bytes.size());
      if (n < 0 && errno == EINTR) continue;
      if (n == 0) errno = EIO;
      if (n <= 0) fail("write failed (disk full?)");
      bytes.remove_prefix(static_cast<std::size_t>(n));
    }
  }
  [[noreturn]] void fail(const char* what) const {
    const int error = errno;  // before the strings below allocate
    throw Error(target_.string() + ": " + what + ": " + std::strerror(error));
  }

  std::filesystem::path target_;
  int fd_ = -1;
};

}  // namespace

void write_streamed_atomically(const std::filesystem::path& target,
                               const std::function<void(TextSink&)>& compose) {
  write_atomically(target, [&](const std::filesystem::path& tmp) {
    FileSink sink(tmp, target);
    compose(sink);
    sink.finish();
  });
}

}  // namespace mrid
