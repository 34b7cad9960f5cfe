// Numbers as text at the speed of the numbers. printf and iostreams parse a
// format and consult the locale for every value, and a table set holds ~10^5
// of them, written three ways (CSV, C header, JSON). Here one shortest
// round-trip conversion (std::to_chars, Ryu) per value yields its digits,
// from which each format is derived exactly; printf's rounding is reproduced
// (the rare tie cases fall back to std::to_chars with a precision, which is
// exact). Each function writes exactly what its printf counterpart writes in
// the C locale.
#pragma once
#include <charconv>
#include <string>

namespace mrid {

// The shortest decimal that reads back as v: ±0.d1d2…dk · 10^(exponent+1),
// i.e. d1.d2…dk · 10^exponent, no trailing zeros (0 is "0", exponent 0).
struct DecimalDigits {
  double value = 0.0;
  char digits[17] = {};
  int count = 0;  // 0 for inf and nan
  int exponent = 0;
  bool negative = false;
};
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

// printf("%#.*g", precision, v): the decimal point and trailing zeros kept,
// so the text is always a floating literal in C.
void append_general_keep_point(std::string& out, const DecimalDigits& d, int precision);
void append_general_keep_point(std::string& out, double v, int precision);

// The shortest text that reads back as exactly v, as nlohmann::json writes
// it: "0.07", "1e-05", "12.0" (an integral value keeps ".0").
void append_json_number(std::string& out, const DecimalDigits& d);
void append_json_number(std::string& out, double v);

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
