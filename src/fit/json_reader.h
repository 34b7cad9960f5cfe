// Typed reads from the JSON records mrid writes (fit.json, truth.json). A
// value a reader takes is checked for its type, and a number for being
// finite, so a hand-edited or damaged record fails naming the file and the
// key path ("out/fit.json: runs[3].params.alpha: expected a number, got
// null") instead of entering a model as NaN. `where` is the path of the
// object read from, with its trailing dot ("runs[3]."), "" at the top level.
#pragma once
#include <climits>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/number_text.h"

namespace mrid {

class JsonReader {
 public:
  explicit JsonReader(std::string file) : file(std::move(file)) {}
  const std::string file;

  // "null", "a string", …: what was found instead.
  static std::string describe(const nlohmann::json& v) {
    switch (v.type()) {
      case nlohmann::json::value_t::null: return "null";
      case nlohmann::json::value_t::boolean: return v.get<bool>() ? "true" : "false";
      case nlohmann::json::value_t::string: return "a string";
      case nlohmann::json::value_t::array: return "an array";
      case nlohmann::json::value_t::object: return "an object";
      case nlohmann::json::value_t::binary: return "binary data";
      default: return "the number " + general_text(v.get<double>());
    }
  }

  [[noreturn]] void fail(const std::string& path, const std::string& why) const {
    throw Error(file + ": " + path + ": " + why);
  }

  // The object's member `key`; missing is an error.
  const nlohmann::json& at(const nlohmann::json& j, const std::string& key, const std::string& where) const {
    require_object(j, where);
    if (!j.contains(key)) throw Error(file + ": missing key '" + where + key + "'");
    return j.at(key);
  }
  bool has(const nlohmann::json& j, const std::string& key, const std::string& where) const {
    require_object(j, where);
    return j.contains(key);
  }

  // Required finite numbers.
  double finite(const nlohmann::json& v, const std::string& path) const {
    if (!v.is_number()) fail(path, "expected a number, got " + describe(v));
    const double d = v.get<double>();
    // JSON has no inf; nlohmann reads a literal beyond the double range (1e999) as one.
    if (!std::isfinite(d)) fail(path, "expected a finite number, got " + v.dump());
    return d;
  }
  double num(const nlohmann::json& j, const std::string& key, const std::string& where) const {
    return finite(at(j, key, where), where + key);
  }
  double num_or(const nlohmann::json& j, const std::string& key, const std::string& where, double fallback) const {
    return has(j, key, where) ? num(j, key, where) : fallback;
  }
  // Values mrid writes as null when they could not be computed (a standard
  // error, a score): null or absent read back as NaN, anything else but a
  // finite number is an error.
  double nullable(const nlohmann::json& v, const std::string& path) const {
    return v.is_null() ? NAN : finite(v, path);
  }
  double nullable(const nlohmann::json& j, const std::string& key, const std::string& where) const {
    return has(j, key, where) ? nullable(j.at(key), where + key) : NAN;
  }

  std::vector<double> nums(const nlohmann::json& j, const std::string& key, const std::string& where) const {
    return numbers(at(j, key, where), where + key, false);
  }
  std::vector<double> nullable_nums(const nlohmann::json& j, const std::string& key, const std::string& where) const {
    return numbers(at(j, key, where), where + key, true);
  }
  std::vector<double> numbers(const nlohmann::json& v, const std::string& path, bool nulls) const {
    if (!v.is_array()) fail(path, "expected an array of numbers, got " + describe(v));
    std::vector<double> out;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const std::string p = path + "[" + std::to_string(i) + "]";
      out.push_back(nulls ? nullable(v[i], p) : finite(v[i], p));
    }
    return out;
  }

  // Integers within [lowest, INT_MAX] (counts and indices; a double's
  // integer part is not taken for one).
  long integer(const nlohmann::json& v, const std::string& path, long lowest = LONG_MIN,
               long highest = LONG_MAX) const {
    if (!v.is_number_integer()) fail(path, "expected an integer, got " + describe(v));
    if (v.is_number_unsigned() ? v.get<unsigned long long>() > static_cast<unsigned long long>(highest)
                               : v.get<long long>() < lowest || v.get<long long>() > highest)
      fail(path, "expected an integer from " + std::to_string(lowest) + " to " + std::to_string(highest) +
                     ", got " + v.dump());
    return static_cast<long>(v.get<long long>());
  }
  int int_or(const nlohmann::json& j, const std::string& key, const std::string& where, int fallback,
             int lowest = INT_MIN) const {
    return has(j, key, where) ? static_cast<int>(integer(j.at(key), where + key, lowest, INT_MAX)) : fallback;
  }
  long long_or(const nlohmann::json& j, const std::string& key, const std::string& where, long fallback,
               long lowest = LONG_MIN) const {
    return has(j, key, where) ? integer(j.at(key), where + key, lowest) : fallback;
  }

  bool boolean_or(const nlohmann::json& j, const std::string& key, const std::string& where, bool fallback) const {
    if (!has(j, key, where)) return fallback;
    const nlohmann::json& v = j.at(key);
    if (!v.is_boolean()) fail(where + key, "expected true or false, got " + describe(v));
    return v.get<bool>();
  }

  std::string text(const nlohmann::json& v, const std::string& path) const {
    if (!v.is_string()) fail(path, "expected a string, got " + describe(v));
    return v.get<std::string>();
  }
  std::string text(const nlohmann::json& j, const std::string& key, const std::string& where) const {
    return text(at(j, key, where), where + key);
  }
  std::string text_or(const nlohmann::json& j, const std::string& key, const std::string& where,
                      const std::string& fallback) const {
    return has(j, key, where) ? text(j.at(key), where + key) : fallback;
  }
  std::vector<std::string> texts_or(const nlohmann::json& j, const std::string& key, const std::string& where) const {
    std::vector<std::string> out;
    if (!has(j, key, where)) return out;
    const nlohmann::json& v = j.at(key);
    if (!v.is_array()) fail(where + key, "expected an array of strings, got " + describe(v));
    for (std::size_t i = 0; i < v.size(); ++i) out.push_back(text(v[i], where + key + "[" + std::to_string(i) + "]"));
    return out;
  }

  // `j` must be an object; `where` names it.
  void require_object(const nlohmann::json& j, const std::string& where) const {
    if (j.is_object()) return;
    fail(where.empty() ? std::string("the top level") : where.substr(0, where.size() - 1),
         "expected an object, got " + describe(j));
  }
  void require_array(const nlohmann::json& j, const std::string& path) const {
    if (!j.is_array()) fail(path, "expected an array, got " + describe(j));
  }
};

}  // namespace mrid
