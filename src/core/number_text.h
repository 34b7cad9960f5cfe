// Numbers as text at the speed of the numbers. printf and iostreams parse a
// format and consult the locale for every value, and a table set holds ~10^5
// of them, written three ways (CSV, C header, JSON). Here one shortest
// round-trip conversion (std::to_chars) per value yields its digits,
// from which each format is derived exactly; printf's rounding is reproduced
// (the rare tie cases fall back to std::to_chars with a precision, which is
// exact). Each function writes exactly what its printf counterpart writes in
// the C locale.
#pragma once
#include <charconv>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

namespace mrid {

// The shortest decimal that reads back as v: ±0.d1d2…dk · 10^(exponent+1),
// i.e. d1.d2…dk · 10^exponent, no trailing zeros (0 is "0", exponent 0).
// 32 bytes: a table set holds ~4·10^4 of them.
struct DecimalDigits {
  double value = 0.0;
  char digits[17] = {};
  bool negative = false;
  std::int8_t count = 0;  // 0 for inf and nan
  std::int16_t exponent = 0;  // |exponent| ≤ 324
};
static_assert(sizeof(DecimalDigits) == 32);
DecimalDigits decimal_digits(double v);

// The write_* functions write the same texts at `out`, which must have room
// for kMaxNumberChars characters, and return the end; they are for callers
// composing large texts in a buffer of their own. Their precision is at
// most 17 (what tells doubles apart); a larger one is taken as 17, so unlike
// printf they do not print the binary value's further decimal digits.
constexpr int kMaxNumberChars = 32, kMaxWritePrecision = 17;
char* write_general(char* out, const DecimalDigits& d, int precision);
char* write_general_keep_point(char* out, const DecimalDigits& d, int precision);
char* write_json_number(char* out, const DecimalDigits& d);

// printf("%.*g", precision, v).
void append_general(std::string& out, const DecimalDigits& d, int precision);
void append_general(std::string& out, double v, int precision);
// v as printf's %.*g writes it (and an iostream, whose default precision is
// 6): for values in messages.
std::string general_text(double v, int precision = 6);

// printf("%#.*g", precision, v): the decimal point and trailing zeros kept,
// so the text is always a floating literal in C.
void append_general_keep_point(std::string& out, const DecimalDigits& d, int precision);
void append_general_keep_point(std::string& out, double v, int precision);

// The shortest text that reads back as exactly v, as nlohmann::json writes
// it: "0.07", "1e-05", "12.0" (an integral value keeps ".0").
void append_json_number(std::string& out, const DecimalDigits& d);
void append_json_number(std::string& out, double v);

// memcpy of the few characters of a number (any n; meant for n ≤ 32) as
// fixed-size, overlapping moves that compile inline: a library call per
// piece of a number was a fifth of its cost.
inline void copy_short(char* dst, const char* src, std::size_t n) {
  if (n > 32) {
    std::memcpy(dst, src, n);
  } else if (n >= 16) {
    std::memcpy(dst, src, 16);
    std::memcpy(dst + n - 16, src + n - 16, 16);
  } else if (n >= 8) {
    std::memcpy(dst, src, 8);
    std::memcpy(dst + n - 8, src + n - 8, 8);
  } else if (n >= 4) {
    std::memcpy(dst, src, 4);
    std::memcpy(dst + n - 4, src + n - 4, 4);
  } else if (n > 0) {
    dst[0] = src[0];
    dst[n / 2] = src[n / 2];
    dst[n - 1] = src[n - 1];
  }
}

// An integer at `out` (room: 20 characters), returning the end.
inline char* write_int(char* out, long long v) {
  if (v >= 0 && v < 10) {  // flags and codes: the common case, without a conversion
    *out = static_cast<char>('0' + v);
    return out + 1;
  }
  return std::to_chars(out, out + 20, v).ptr;
}

inline void append_int(std::string& out, long long v) {
  char buf[20];
  out.append(buf, static_cast<std::size_t>(write_int(buf, v) - buf));
}

}  // namespace mrid
