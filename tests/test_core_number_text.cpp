// core/number_text against its independent references: glibc's printf for
// "%.*g" and "%#.*g", nlohmann::json for JSON numbers. Exact text equality.
#include <catch2/catch.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "core/number_text.h"

namespace {

std::string printf_g(const char* flags, int p, double v) {
  char fmt[16], buf[512];
  std::snprintf(fmt, sizeof fmt, "%%%s.%dg", flags, p);
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

// Values chosen to hit every branch: random magnitudes and bit patterns,
// rounding ties (dyadic values whose decimal expansion ends in 5 at the
// rounding digit), carries (9.99…), powers of ten and their neighbours,
// zeros, subnormals, the extremes, and the table axes' own kind of value.
std::vector<double> sample_values() {
  std::vector<double> v = {0.0, -0.0, 1.0, -1.0, 0.5, 0.07, 0.01, 99.0, 100.0, 1e-5, 1.5e-5,
                           123456789.0, 1234567890123.0, 9.9999999995, 9.99999999949,
                           99.999999995, 0.000099999999995, 1e15, 1e16, 1e17, 1e21, 1e22,
                           100.00390625, 0.0001220703125, 2.5, 0.125, 0.375, 1.00000000005,
                           std::numeric_limits<double>::min(), std::numeric_limits<double>::denorm_min(),
                           std::numeric_limits<double>::max(), std::numeric_limits<double>::lowest(),
                           std::numeric_limits<double>::epsilon()};
  for (int e = -30; e <= 30; ++e) {
    const double p = std::pow(10.0, e);
    v.push_back(p);
    v.push_back(std::nextafter(p, 0.0));
    v.push_back(std::nextafter(p, 1e300));
    v.push_back(-9.5 * p);
  }
  std::mt19937_64 rng(20261216);
  std::uniform_real_distribution<double> uniform(-600.0, 600.0);
  std::uniform_int_distribution<int> exponent(-320, 308);
  for (int k = 0; k < 20000; ++k) v.push_back(uniform(rng));
  for (int k = 0; k < 20000; ++k) v.push_back(uniform(rng) * std::pow(10.0, exponent(rng)));
  for (int k = 0; k < 20000; ++k) {
    double d;
    const std::uint64_t bits = rng();
    std::memcpy(&d, &bits, sizeof d);
    if (std::isfinite(d)) v.push_back(d);
  }
  // Ties: odd multiples of 2^-m, whose expansions end in 5.
  for (int m = 1; m <= 40; ++m)
    for (int k = 1; k < 400; k += 2) v.push_back(std::ldexp(static_cast<double>(k), -m) * 37.0);
  for (int k = 0; k < 2000; ++k) v.push_back(std::ldexp(static_cast<double>(2 * k + 1), -8) + 100.0);
  v.erase(std::remove_if(v.begin(), v.end(), [](double d) { return !std::isfinite(d); }), v.end());
  return v;
}

// glibc's "%#.*g" drops the zeros when rounding carries into a new power of
// ten that is written in scientific notation (9999999999.9999981 at 10
// digits gives "1.e+10"); C requires "1.000000000e+10", which is also what
// std::to_chars (specified as printf) writes. Accept exactly that deviation.
bool glibc_keep_point_carry(const std::string& ours, const std::string& theirs, int p) {
  const std::size_t e = theirs.find(".e");
  if (e == std::string::npos || p < 2) return false;
  return ours == theirs.substr(0, e + 1) + std::string(static_cast<std::size_t>(p - 1), '0') + theirs.substr(e + 1);
}

}  // namespace

TEST_CASE("append_general writes what printf %.*g writes") {
  const std::vector<double> values = sample_values();
  for (int p : {1, 2, 3, 6, 9, 10, 15, 16, 17}) {
    std::size_t mismatches = 0;
    for (double v : values) {
      std::string s;
      mrid::append_general(s, v, p);
      if (s != printf_g("", p, v) && ++mismatches < 5)
        FAIL_CHECK("%." << p << "g of " << printf_g("", 17, v) << ": " << s << " vs printf " << printf_g("", p, v));
    }
    CHECK(mismatches == 0);
  }
}

TEST_CASE("append_general_keep_point writes what printf %#.*g writes") {
  const std::vector<double> values = sample_values();
  for (int p : {1, 2, 5, 9, 10, 17}) {
    std::size_t mismatches = 0;
    for (double v : values) {
      std::string s;
      mrid::append_general_keep_point(s, v, p);
      const std::string theirs = printf_g("#", p, v);
      if (s != theirs && !glibc_keep_point_carry(s, theirs, p) && ++mismatches < 5)
        FAIL_CHECK("%#." << p << "g of " << printf_g("", 17, v) << ": " << s << " vs printf " << printf_g("#", p, v));
    }
    CHECK(mismatches == 0);
  }
}

TEST_CASE("non-finite values are written as printf and nlohmann write them") {
  for (double v : {std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()}) {
    std::string s, k, j;
    mrid::append_general(s, v, 10);
    mrid::append_general_keep_point(k, v, 9);
    mrid::append_json_number(j, v);
    CHECK(s == printf_g("", 10, v));
    CHECK(k == printf_g("#", 9, v));
    CHECK(j == nlohmann::json(v).dump());
  }
}

TEST_CASE("append_json_number reads back exactly, in nlohmann's notation") {
  const std::vector<double> values = sample_values();
  std::size_t mismatches = 0, differently_written = 0;
  for (double v : values) {
    std::string s;
    mrid::append_json_number(s, v);
    INFO("value " << printf_g("", 17, v) << " written as " << s);
    const double back = nlohmann::json::parse(s).get<double>();
    if ((back != v || std::signbit(back) != std::signbit(v)) && ++mismatches < 5)
      FAIL_CHECK(printf_g("", 17, v) << " written as " << s << " reads back as " << printf_g("", 17, back));
    // nlohmann's Grisu2 is not always the shortest; where it is, the text is
    // the same, character for character.
    const std::string theirs = nlohmann::json(v).dump();
    if (s != theirs) {
      ++differently_written;
      CHECK(s.size() <= theirs.size());
    }
  }
  CHECK(mismatches == 0);
  // Grisu2 misses the shortest in well under 1 % of doubles.
  CHECK(differently_written < values.size() / 100);
}

TEST_CASE("the write_ functions write what the append_ functions append, within kMaxNumberChars") {
  std::vector<double> values = sample_values();
  values.push_back(std::numeric_limits<double>::infinity());
  values.push_back(-std::numeric_limits<double>::quiet_NaN());
  std::size_t mismatches = 0, overruns = 0;
  for (double v : values) {
    const mrid::DecimalDigits d = mrid::decimal_digits(v);
    // Past the room the functions may use, a guard the writes must not touch.
    char buf[mrid::kMaxNumberChars + 8];
    std::memset(buf, '#', sizeof buf);
    const auto written = [&](char* end) {
      overruns += end - buf > mrid::kMaxNumberChars || std::string(buf + mrid::kMaxNumberChars, 8) != "########";
      return std::string(buf, end);
    };
    std::string json;
    mrid::append_json_number(json, d);
    mismatches += written(mrid::write_json_number(buf, d)) != json;
    for (int p : {1, 9, 10, 17}) {
      std::string g, k;
      mrid::append_general(g, d, p);
      mrid::append_general_keep_point(k, d, p);
      mismatches += written(mrid::write_general(buf, d, p)) != g;
      mismatches += written(mrid::write_general_keep_point(buf, d, p)) != k;
    }
  }
  CHECK(mismatches == 0);
  CHECK(overruns == 0);
}

// decimal_digits takes std::to_chars's shortest round-trip text apart into
// digits and exponent; recomposed, they must give that text back for every
// value (the printf tests above check what is derived from them).
TEST_CASE("decimal_digits gives the shortest round-trip digits, as std::to_chars does") {
  std::vector<double> values = sample_values();
  std::mt19937_64 rng(20261217);
  for (int k = 0; k < 1000000; ++k) {
    double d;
    const std::uint64_t bits = rng();
    std::memcpy(&d, &bits, sizeof d);
    if (std::isfinite(d)) values.push_back(d);
  }
  // Every power of two and its neighbours: a zero mantissa takes the shortest-digit algorithms'
  // shorter-interval path, which random bit patterns almost never reach.
  for (int e = -1074; e <= 1023; ++e) {
    const double p = std::ldexp(1.0, e);
    for (double v : {p, std::nextafter(p, 0.0), std::nextafter(p, 2 * p), -p}) values.push_back(v);
  }
  std::size_t mismatches = 0;
  std::string first;
  for (double v : values) {
    char ref[64];
    const auto r = std::to_chars(ref, ref + sizeof ref, v, std::chars_format::scientific);
    const mrid::DecimalDigits d = mrid::decimal_digits(v);
    // Recompose d as to_chars writes it: [-]d[.ddd]e±XX.
    std::string mine = d.negative ? "-" : "";
    mine += d.digits[0];
    if (d.count > 1) mine += '.' + std::string(d.digits + 1, static_cast<std::size_t>(d.count - 1));
    char exponent[8];
    std::snprintf(exponent, sizeof exponent, "e%c%02d", d.exponent < 0 ? '-' : '+', std::abs(d.exponent));
    mine += exponent;
    if (mine != std::string(ref, r.ptr) && mismatches++ == 0) first = mine + " vs " + std::string(ref, r.ptr);
  }
  INFO("first mismatch: " << first);
  CHECK(mismatches == 0);
  CHECK(mrid::decimal_digits(std::numeric_limits<double>::infinity()).count == 0);
  CHECK(mrid::decimal_digits(std::nan("")).count == 0);
}
