#include "core/number_text.h"

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <system_error>

namespace mrid {

namespace {

// Longest %g/%e/%f text of a double at precision ≤ 17: sign, 309 integer
// digits, point, 17 fraction digits.
constexpr int kBuffer = 400;

// Precision up to which the shortest digits decide printf's text: a
// rounding boundary at p ≤ 14 digits is ≥ 10^-14 of the value away from its
// neighbours, ≫ the half-ulp (1.1·10^-16) between the shortest digits and
// the exact value, so both round alike (and, with ≤ p shortest digits, the
// exact value's further digits round away).
constexpr int kFastDigits = 14;

// Composes a number's text at `p`, which the caller sized (kMaxNumberChars
// for what the write_* functions produce).
struct Text {
  char* p;
  void put(char c) { *p++ = c; }
  void put(const char* s, int n) {
    if (n > 0) copy_short(p, s, static_cast<std::size_t>(n));
    p += std::max(n, 0);
  }
  void zeros(int n) {
    static constexpr char kZeros[] = "00000000000000000000000000000000";
    if (n > 32) std::memset(p, '0', static_cast<std::size_t>(n));
    else if (n > 0) copy_short(p, kZeros, static_cast<std::size_t>(n));
    p += std::max(n, 0);
  }
  void exponent(int x) {  // printf's: sign and at least two digits
    put(x < 0 ? '-' : '+');
    const int a = std::abs(x);
    if (a >= 100) put(static_cast<char>('0' + a / 100));
    put(static_cast<char>('0' + a / 10 % 10));
    put(static_cast<char>('0' + a % 10));
  }
};

char* chars_or_throw(std::to_chars_result r) {
  if (r.ec != std::errc()) throw std::runtime_error("number_text: to_chars buffer too small");
  return r.ptr;
}

// printf("%#.*g") straight from std::to_chars: exact, used for ties. Writes
// at `out`, which has room for `room` characters.
char* exact_keep_point(char* out, int room, double v, int p) {
  char buf[kBuffer];
  const auto sci = std::to_chars(buf, buf + kBuffer, v, std::chars_format::scientific, p - 1);
  if (sci.ec != std::errc()) throw std::runtime_error("number_text: to_chars buffer too small");
  const char* e = std::find(static_cast<const char*>(buf), static_cast<const char*>(sci.ptr), 'e');
  int x = 0;
  if (e != sci.ptr) std::from_chars(e + 1 + (e[1] == '+'), static_cast<const char*>(sci.ptr), x);
  Text t{out};
  if (e == sci.ptr || x < -4 || x >= p) {
    if (sci.ptr - buf + 1 > room) throw std::runtime_error("number_text: buffer too small");
    t.put(buf, static_cast<int>(e - buf));
    if (p == 1 && e != sci.ptr) t.put('.');
    t.put(e, static_cast<int>(sci.ptr - e));
    return t.p;
  }
  t.p = chars_or_throw(std::to_chars(t.p, out + room - 1, v, std::chars_format::fixed, p - 1 - x));
  if (p - 1 - x == 0) t.put('.');
  return t.p;
}

// d rounded to p significant digits, as printf rounds the exact value.
// The shortest digits lie within half an ulp of the exact value, so they
// round the same way unless they sit exactly on a rounding boundary
// (digit p+1 a final 5): then false, and the caller asks to_chars.
bool round_to(DecimalDigits& d, int p) {
  // Beyond 14 digits the boundaries are too close to the half-ulp for the
  // argument above (and shorter digits than p would need the exact tail).
  if (p > kFastDigits || std::abs(d.value) < std::numeric_limits<double>::min()) return false;
  if (d.count <= p) return true;
  if (d.digits[p] == '5' && d.count == p + 1) return false;
  const bool up = d.digits[p] >= '5';
  d.count = p;
  if (up) {
    int k = p - 1;
    while (k >= 0 && d.digits[k] == '9') d.digits[k--] = '0';
    if (k < 0) {
      d.digits[0] = '1';
      d.count = 1;
      ++d.exponent;
    } else {
      ++d.digits[k];
    }
  }
  while (d.count > 1 && d.digits[d.count - 1] == '0') --d.count;
  return true;
}

char* write_g(char* out, const DecimalDigits& d, int p, bool keep_point) {
  Text t{out};
  if (d.negative) t.put('-');
  const int c = d.count, x = d.exponent;
  if (x < -4 || x >= p) {
    t.put(d.digits[0]);
    if (c > 1 || keep_point) t.put('.');
    t.put(d.digits + 1, c - 1);
    if (keep_point) t.zeros(p - c);
    t.put('e');
    t.exponent(x);
  } else if (x >= 0) {
    const int whole = x + 1;
    t.put(d.digits, std::min(c, whole));
    t.zeros(whole - c);
    if (c > whole || keep_point) t.put('.');
    t.put(d.digits + whole, c - whole);
    if (keep_point) t.zeros(p - std::max(c, whole));
  } else {
    t.put("0.", 2);
    t.zeros(-x - 1);
    t.put(d.digits, c);
    if (keep_point) t.zeros(p - c);
  }
  return t.p;
}

}  // namespace

DecimalDigits decimal_digits(double v) {
  DecimalDigits d;
  d.value = v;
  d.negative = std::signbit(v);
  if (!std::isfinite(v)) return d;  // inf, nan: count 0
  if (v == 0.0) {
    d.digits[0] = '0';
    d.count = 1;
    return d;
  }
  // The shortest round-trip digits in scientific form, "d.ddde±XX": the
  // standard library's own (Ryu), no format to parse but its fixed layout.
  char text[kMaxNumberChars];
  const char* end = chars_or_throw(std::to_chars(text, text + sizeof text, std::abs(v), std::chars_format::scientific));
  const char* e = static_cast<const char*>(std::memchr(text, 'e', static_cast<std::size_t>(end - text)));
  int n = 0;
  for (const char* c = text; c < e; ++c)
    if (*c != '.') d.digits[n++] = *c;
  d.count = static_cast<std::int8_t>(n);
  int exponent = 0;
  std::from_chars(e + (e[1] == '+' ? 2 : 1), end, exponent);
  d.exponent = static_cast<std::int16_t>(exponent);
  return d;
}

// The %g texts at `out` (room: `room` characters, ≥ kMaxNumberChars when
// precision ≤ 17, or kBuffer for any precision).
static char* general_at(char* out, int room, const DecimalDigits& digits, int precision, bool keep_point) {
  const int p = std::max(precision, 1);
  DecimalDigits d = digits;
  if (d.count == 0 || !round_to(d, p)) {
    if (keep_point) return exact_keep_point(out, room, d.value, p);
    return chars_or_throw(std::to_chars(out, out + room, d.value, std::chars_format::general, p));
  }
  return write_g(out, d, p, keep_point);
}

char* write_general(char* out, const DecimalDigits& d, int precision) {
  return general_at(out, kMaxNumberChars, d, std::min(precision, kMaxWritePrecision), false);
}

char* write_general_keep_point(char* out, const DecimalDigits& d, int precision) {
  return general_at(out, kMaxNumberChars, d, std::min(precision, kMaxWritePrecision), true);
}

void append_general(std::string& out, const DecimalDigits& digits, int precision) {
  char buf[kBuffer];
  out.append(buf, static_cast<std::size_t>(general_at(buf, kBuffer, digits, precision, false) - buf));
}

void append_general(std::string& out, double v, int precision) {
  append_general(out, decimal_digits(v), precision);
}

std::string general_text(double v, int precision) {
  std::string out;
  append_general(out, v, precision);
  return out;
}

void append_general_keep_point(std::string& out, const DecimalDigits& digits, int precision) {
  char buf[kBuffer];
  out.append(buf, static_cast<std::size_t>(general_at(buf, kBuffer, digits, precision, true) - buf));
}

void append_general_keep_point(std::string& out, double v, int precision) {
  append_general_keep_point(out, decimal_digits(v), precision);
}

char* write_json_number(char* out, const DecimalDigits& d) {
  Text t{out};
  if (d.count == 0) {  // JSON has no inf or nan; nlohmann writes null
    t.put("null", 4);
    return t.p;
  }
  if (d.negative) t.put('-');
  const int k = d.count, n = d.exponent + 1;  // n: position of the decimal point
  if (d.count == 1 && d.digits[0] == '0') {
    t.put("0.0", 3);
  } else if (k <= n && n <= 15) {
    t.put(d.digits, k);
    t.zeros(n - k);
    t.put(".0", 2);
  } else if (0 < n && n <= 15) {
    t.put(d.digits, n);
    t.put('.');
    t.put(d.digits + n, k - n);
  } else if (-4 < n && n <= 0) {
    t.put("0.", 2);
    t.zeros(-n);
    t.put(d.digits, k);
  } else {
    t.put(d.digits[0]);
    if (k > 1) {
      t.put('.');
      t.put(d.digits + 1, k - 1);
    }
    t.put('e');
    const int e = n - 1;  // nlohmann: at least two digits, like printf
    t.exponent(e);
  }
  return t.p;
}

void append_json_number(std::string& out, const DecimalDigits& d) {
  char buf[kMaxNumberChars];
  out.append(buf, static_cast<std::size_t>(write_json_number(buf, d) - buf));
}

void append_json_number(std::string& out, double v) { append_json_number(out, decimal_digits(v)); }

}  // namespace mrid
