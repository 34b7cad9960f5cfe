// A large text written as it is composed, through one small buffer. Holding a
// whole table file in memory first cost more than composing it: every page
// of a multi-megabyte string is faulted in, zero-filled, copied when the
// string grows, and copied again into the file. A TextSink keeps one 64 KiB
// chunk, which stays in cache, and hands it on each time it fills.
#pragma once
#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

namespace mrid {

class TextSink {
 public:
  // The most room() may ask for at once.
  static constexpr std::size_t kChunk = std::size_t{1} << 16;

  TextSink();
  virtual ~TextSink();
  TextSink(const TextSink&) = delete;
  TextSink& operator=(const TextSink&) = delete;

  // Room for n ≤ kChunk characters at the end of the text; the caller writes
  // there and says with end_at() where it stopped.
  char* room(std::size_t n) {
    if (used_ + n > kChunk) make_room(n);
    return chunk_.get() + used_;
  }
  void end_at(const char* end) { used_ = static_cast<std::size_t>(end - chunk_.get()); }

  void put(std::string_view s);
  TextSink& operator+=(std::string_view s) {
    put(s);
    return *this;
  }
  TextSink& operator+=(char c) {
    *room(1) = c;
    ++used_;
    return *this;
  }

  // Hands what is buffered on (done by the sinks' finishers, and when full).
  void flush();

 protected:
  virtual void consume(std::string_view bytes) = 0;

 private:
  void make_room(std::size_t n);  // flush(); n > kChunk is a caller's bug: throws
  std::unique_ptr<char[]> chunk_;
  std::size_t used_ = 0;
};

// The text into a string (tests, and texts small enough to hold).
class StringSink final : public TextSink {
 public:
  explicit StringSink(std::string& out) : out_(out) {}
  ~StringSink() override { flush(); }

 private:
  void consume(std::string_view bytes) override { out_.append(bytes); }
  std::string& out_;
};

// Writes the text `compose` produces to `target`, atomically as
// write_atomically does: a temporary file beside it, renamed once complete.
// A failed write names `target` and leaves any previous file untouched.
void write_streamed_atomically(const std::filesystem::path& target,
                               const std::function<void(TextSink&)>& compose);

}  // namespace mrid
