#include "loop/spec_text.h"

#include <cmath>
#include <sstream>

#include "core/error.h"

namespace mrid::loop_spec {

std::map<std::string, std::string> options(const std::string& kind, const std::string& text,
                                           const std::string& body) {
  std::map<std::string, std::string> kv;
  std::stringstream in(body);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (item.empty()) continue;
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0) throw Error(kind + " '" + text + "': '" + item + "' is not KEY=VALUE");
    kv[item.substr(0, eq)] = item.substr(eq + 1);
  }
  return kv;
}

double number(const std::string& kind, const std::string& text, const std::string& key, const std::string& value) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == value.size() && std::isfinite(v)) return v;
  std::string what = key.empty() ? "'" : key + "=";
  what += value;
  if (key.empty()) what += '\'';
  throw Error(kind + " '" + text + "': " + what + " is not a number");
}

}  // namespace mrid::loop_spec
