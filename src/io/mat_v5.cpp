#include "io/mat_v5.h"

#include <zlib.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <limits>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <optional>

#include "core/error.h"

namespace mrid::mat_v5 {
namespace {

// The format's data types (MATLAB's "MAT-File Format", table 1-1).
enum : std::uint32_t {
  kInt8 = 1, kUInt8 = 2, kInt16 = 3, kUInt16 = 4, kInt32 = 5, kUInt32 = 6,
  kSingle = 7, kDouble = 9, kInt64 = 12, kUInt64 = 13, kMatrix = 14, kCompressed = 15,
};
constexpr int kSingleClass = 7;
constexpr std::size_t kHeaderBytes = 128;
// A matrix's array flags, dimensions and name (≤ 63 characters) fit in this,
// unless it has hundreds of dimensions (and is refused for them anyway).
constexpr std::size_t kHeadBytes = 4096;
constexpr std::size_t kMaxDims = 64, kMaxNameBytes = 255;  // twice and four times MATLAB's own limits
// Deflate's best ratio: no compressed element can hold more.
constexpr std::size_t kDeflateMaxRatio = 1032;

template <class T>
T load(const char* at, bool swap) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, at, sizeof(T));
  if (swap) std::reverse(b, b + sizeof(T));
  T value;
  std::memcpy(&value, b, sizeof(T));
  return value;
}

// A tagged data element: its type and where its data lie.
struct Element {
  std::uint32_t type = 0;
  std::size_t data = 0, bytes = 0;
  std::size_t next = 0;  // the following element (data padded to 8 bytes)
};

// The element whose tag is at `at` of `s`, or nullopt when the tag or its data
// run past the end. A "small data element" packs its byte count (≤ 4) into
// the tag's upper 16 bits and its data into the tag's second word.
std::optional<Element> element_at(std::string_view s, std::size_t at, bool swap) {
  if (at > s.size() || s.size() - at < 8) return std::nullopt;
  const auto first = load<std::uint32_t>(s.data() + at, swap);
  if ((first >> 16) != 0) {
    const std::size_t bytes = first >> 16;
    if (bytes > 4) return std::nullopt;
    return Element{first & 0xFFFFu, at + 4, bytes, at + 8};
  }
  const std::size_t bytes = load<std::uint32_t>(s.data() + at + 4, swap);
  if (s.size() - at - 8 < bytes) return std::nullopt;
  return Element{first, at + 8, bytes, std::min(s.size(), at + 8 + (bytes + 7) / 8 * 8)};
}

std::size_t value_bytes(std::uint32_t type) {
  switch (type) {
    case kInt8: case kUInt8: return 1;
    case kInt16: case kUInt16: return 2;
    case kInt32: case kUInt32: case kSingle: return 4;
    case kDouble: case kInt64: case kUInt64: return 8;
    default: return 0;
  }
}

template <class T>
void convert(const char* data, Eigen::Index n, bool swap, double* out) {
  for (Eigen::Index i = 0; i < n; ++i) out[i] = static_cast<double>(load<T>(data + i * sizeof(T), swap));
}

void convert_values(std::uint32_t type, const char* data, Eigen::Index n, bool swap, double* out) {
  switch (type) {
    case kInt8: return convert<std::int8_t>(data, n, swap, out);
    case kUInt8: return convert<std::uint8_t>(data, n, swap, out);
    case kInt16: return convert<std::int16_t>(data, n, swap, out);
    case kUInt16: return convert<std::uint16_t>(data, n, swap, out);
    case kInt32: return convert<std::int32_t>(data, n, swap, out);
    case kUInt32: return convert<std::uint32_t>(data, n, swap, out);
    case kSingle: return convert<float>(data, n, swap, out);
    case kDouble: return convert<double>(data, n, swap, out);
    case kInt64: return convert<std::int64_t>(data, n, swap, out);
    case kUInt64: return convert<std::uint64_t>(data, n, swap, out);
    default: return;  // value_bytes() refused it
  }
}

template <class T>
double narrowed(double v) {
  if (!(v == v)) return 0.0;  // NaN
  const double lo = static_cast<double>(std::numeric_limits<T>::min());
  const double hi = static_cast<double>(std::numeric_limits<T>::max());
  return static_cast<double>(static_cast<T>(std::clamp(std::trunc(v), lo, hi)));  // every bound is exact in double
}

// Values stored in a wider type than their class (a single stored as double,
// an int16 as double) take the class's value, as matio gives them: rounded to
// float, or truncated and saturated to the integer type. Values stored in
// the class's own type or a narrower one are unchanged by this.
void narrow_to_class(int class_code, Eigen::MatrixXd& m) {
  double (*f)(double) = nullptr;
  switch (class_code) {
    case kSingleClass: f = [](double v) { return static_cast<double>(static_cast<float>(v)); }; break;
    case 8: f = narrowed<std::int8_t>; break;
    case 9: f = narrowed<std::uint8_t>; break;
    case 10: f = narrowed<std::int16_t>; break;
    case 11: f = narrowed<std::uint16_t>; break;
    case 12: f = narrowed<std::int32_t>; break;
    case 13: f = narrowed<std::uint32_t>; break;
    default: return;  // double; 64-bit integers are held as the nearest double either way
  }
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = f(m.data()[i]);
}

// A matrix element's header: the sub-elements every class starts with.
struct MatrixHead {
  int class_code = 0;
  bool complex = false, logical = false;
  std::vector<std::int64_t> dims;
  std::string name;
  std::size_t rest = 0;  // the next sub-element (a numeric matrix's real part)
};

// `corrupt(what)` makes the error to throw.
template <class Corrupt>
MatrixHead read_head(std::string_view c, bool swap, Corrupt&& corrupt) {
  const auto need = [&](std::size_t at, const char* what) {
    const auto e = element_at(c, at, swap);
    if (!e) throw corrupt(std::string("its ") + what + " run past its end");
    return *e;
  };
  const Element flags = need(0, "array flags");
  if (flags.type != kUInt32 || flags.bytes != 8) throw corrupt("its array flags are not two uint32 words");
  const auto word = load<std::uint32_t>(c.data() + flags.data, swap);
  MatrixHead h;
  h.class_code = static_cast<int>(word & 0xFFu);
  h.complex = (word & 0x0800u) != 0;
  h.logical = (word & 0x0200u) != 0;
  const Element dims = need(flags.next, "dimensions");
  if (dims.type != kInt32 || dims.bytes == 0 || dims.bytes % 4 != 0)
    throw corrupt("its dimensions are not int32 values");
  // MATLAB itself stops at 32 dimensions and 63-character names; more is a
  // corrupt size field (and would make a message of megabytes).
  if (dims.bytes / 4 > kMaxDims) throw corrupt("it claims " + std::to_string(dims.bytes / 4) + " dimensions");
  for (std::size_t k = 0; k < dims.bytes; k += 4) {
    const auto d = load<std::int32_t>(c.data() + dims.data + k, swap);
    if (d < 0) throw corrupt("it has a negative dimension");
    h.dims.push_back(d);
  }
  const Element name = need(dims.next, "name");
  if (name.type != kInt8 && name.type != kUInt8) throw corrupt("its name is not a character string");
  if (name.bytes > kMaxNameBytes) throw corrupt("its name is " + std::to_string(name.bytes) + " bytes long");
  h.name.assign(c.data() + name.data, name.bytes);
  h.name.resize(std::min(h.name.size(), h.name.find('\0')));  // as a C string, like matio
  h.rest = name.next;
  return h;
}

// Up to `limit` bytes of the zlib stream [data, data + n); fewer when the
// stream ends (or is cut short) before. Throws corrupt(...) on invalid data.
template <class Corrupt>
std::string inflated(const char* data, std::size_t n, std::size_t limit, Corrupt&& corrupt) {
  z_stream z{};
  if (inflateInit(&z) != Z_OK) throw Error("zlib failed to initialise");
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data));
  z.avail_in = static_cast<uInt>(n);  // a tag's uint32 count
  std::string out;
  std::size_t produced = 0;
  int rc = Z_OK;
  // Grown as data arrive: a corrupt size claims memory only for what inflates.
  while (produced < limit && rc == Z_OK) {
    if (produced == out.size())
      out.resize(std::min(limit, std::max<std::size_t>(2 * out.size(), std::size_t{1} << 16)));
    z.next_out = reinterpret_cast<Bytef*>(out.data() + produced);
    z.avail_out = static_cast<uInt>(std::min<std::size_t>(out.size() - produced, UINT_MAX));
    rc = inflate(&z, Z_NO_FLUSH);
    produced = static_cast<std::size_t>(reinterpret_cast<char*>(z.next_out) - out.data());
  }
  const std::string message = z.msg ? z.msg : "";
  inflateEnd(&z);
  if (rc == Z_DATA_ERROR || rc == Z_NEED_DICT || rc == Z_STREAM_ERROR)
    throw corrupt("its compressed data are invalid (zlib: " + (message.empty() ? "error" : message) + ")");
  if (rc == Z_MEM_ERROR) throw Error("zlib ran out of memory");
  out.resize(produced);  // Z_BUF_ERROR: the input ended first
  return out;
}

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& name : names) out += (out.empty() ? "" : ", ") + name;
  return out;
}

}  // namespace

std::string kind_of(int class_code, bool complex, bool logical) {
  if (complex) return "complex";
  if (logical) return "logical";
  switch (class_code) {
    case 0: return "empty";
    case 1: return "a cell array";
    case 2: return "a struct";
    case 3: return "an object";
    case 4: return "a char array";
    case 5: return "sparse";
    case 16: return "a function handle";
    case 17: return "an opaque object";
    default: return class_code >= 6 && class_code <= 15 ? "" : "of an unsupported class";
  }
}

std::string variable_label(const std::filesystem::path& file, const std::string& name) {
  return file.string() + ": variable '" + name + "'";
}

void check_real_matrix(const std::filesystem::path& file, const std::string& name, const std::string& kind,
                       const std::vector<std::int64_t>& dims) {
  if (!kind.empty())
    throw Error(variable_label(file, name) + " is not a real numeric matrix (it is " + kind + ")");
  if (dims.size() > 2) {
    std::string shape;
    for (const auto d : dims) {
      if (!shape.empty()) shape += 'x';
      shape += std::to_string(d);
    }
    throw Error(variable_label(file, name) + " is a " + shape + " array, expected a matrix (2 dimensions)");
  }
}

Error missing_variable(const std::filesystem::path& file, const std::string& name,
                       const std::vector<std::string>& present) {
  return Error(file.string() + ": no variable '" + name + "'; " +
               (present.empty() ? std::string("the file has no variables") : "the file has: " + joined(present)));
}

File::File(std::filesystem::path path, bool swapped) : path_(std::move(path)), swapped_(swapped) {
  std::ifstream in(path_, std::ios::binary);
  if (!in) throw Error(path_.string() + ": cannot open for reading");
  in.seekg(0, std::ios::end);
  bytes_.resize(static_cast<std::size_t>(std::max<std::streamoff>(0, in.tellg())));
  in.seekg(0);
  if (!in.read(bytes_.data(), static_cast<std::streamsize>(bytes_.size())))
    throw Error(path_.string() + ": read error");
  const std::string_view all(bytes_);
  std::size_t at = kHeaderBytes;
  for (int index = 1; at < all.size(); ++index) {
    const auto variable = [&](const std::string& what) {
      return Error(path_.string() + ": corrupt MAT file (variable #" + std::to_string(index) + ": " + what + ")");
    };
    if (all.size() - at < 8)
      throw Error(path_.string() + ": truncated MAT file (variable #" + std::to_string(index) +
                  " has an incomplete tag at byte " + std::to_string(at) + ")");
    const auto type = load<std::uint32_t>(all.data() + at, swapped_);
    const std::size_t end = at + 8 + load<std::uint32_t>(all.data() + at + 4, swapped_);
    if (end > all.size())
      throw Error(path_.string() + ": truncated MAT file (variable #" + std::to_string(index) + " needs " +
                  std::to_string(end) + " bytes, the file has " + std::to_string(all.size()) + ")");
    if (type == kMatrix || type == kCompressed) {
      Entry entry{"", at + 8, end, type == kCompressed};
      std::string storage;
      entry.name = read_head(content(entry, kHeadBytes, storage), swapped_, variable).name;
      entries_.push_back(std::move(entry));
    }
    // Uncompressed elements are padded to 8 bytes; compressed ones are not.
    at = type == kCompressed ? end : (end + 7) / 8 * 8;
  }
}

std::vector<std::string> File::names() const {
  std::vector<std::string> names;
  for (const auto& e : entries_) names.push_back(e.name);
  return names;
}

std::string_view File::content(const Entry& entry, std::size_t limit, std::string& storage) const {
  const std::string_view element = std::string_view(bytes_).substr(entry.begin, entry.end - entry.begin);
  if (!entry.compressed) return element;
  const auto corrupt = [&](const std::string& what) {
    return Error(path_.string() + ": corrupt MAT file (a compressed variable: " + what + ")");
  };
  storage = inflated(element.data(), element.size(), 8, corrupt);
  if (storage.size() < 8 || load<std::uint32_t>(storage.data(), swapped_) != kMatrix)
    throw corrupt("it does not inflate to a matrix");
  const std::size_t bytes = load<std::uint32_t>(storage.data() + 4, swapped_);
  if (bytes > kDeflateMaxRatio * element.size() + 1024)
    throw corrupt("it claims " + std::to_string(bytes) + " bytes, more than its " +
                  std::to_string(element.size()) + " compressed bytes can hold");
  const std::size_t wanted = 8 + std::min(bytes, limit);
  storage = inflated(element.data(), element.size(), wanted, corrupt);
  if (storage.size() < wanted) throw corrupt("its compressed data end early");
  return std::string_view(storage).substr(8);
}

Eigen::MatrixXd File::matrix(const std::string& name) const {
  const auto entry = std::find_if(entries_.begin(), entries_.end(), [&](const Entry& e) { return e.name == name; });
  if (entry == entries_.end()) throw missing_variable(path_, name, names());
  const auto corrupt = [&](const std::string& what) {
    return Error(variable_label(path_, name) + ": corrupt MAT file (" + what + ")");
  };
  std::string storage;
  const std::string_view c = content(*entry, SIZE_MAX, storage);
  const MatrixHead head = read_head(c, swapped_, corrupt);
  check_real_matrix(path_, name, kind_of(head.class_code, head.complex, head.logical), head.dims);
  const Eigen::Index rows = head.dims.empty() ? 0 : head.dims[0];
  const Eigen::Index cols = head.dims.size() >= 2 ? head.dims[1] : 1;
  if (rows * cols == 0) return Eigen::MatrixXd(rows, cols);
  const auto data = element_at(c, head.rest, swapped_);
  if (!data) throw corrupt("its data run past its end");
  const std::size_t size = value_bytes(data->type);
  if (size == 0) throw corrupt("its data have type " + std::to_string(data->type) + ", not a numeric type");
  // (Divided, not multiplied: dimensions of 2^31 each would overflow.)
  if (data->bytes % size != 0 || data->bytes / size != static_cast<std::size_t>(rows * cols))
    throw corrupt("its data hold " + std::to_string(data->bytes / size) + " values, its dimensions " +
                  std::to_string(rows) + "x" + std::to_string(cols) + " need " + std::to_string(rows * cols));
  Eigen::MatrixXd out(rows, cols);
  convert_values(data->type, c.data() + data->data, out.size(), swapped_, out.data());
  narrow_to_class(head.class_code, out);
  return out;
}

}  // namespace mrid::mat_v5
