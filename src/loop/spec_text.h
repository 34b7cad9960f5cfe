// The KEY=VALUE options of a controller or excitation as the command line and
// loop.toml give them ("skyhook:alpha=0.9", "harmonic:f=4,g=0.12"). `kind`
// ("controller", "excitation") and the whole `text` name what was wrong.
#pragma once
#include <map>
#include <string>

namespace mrid::loop_spec {

// The comma-separated KEY=VALUE items of `body` (empty items skipped).
std::map<std::string, std::string> options(const std::string& kind, const std::string& text,
                                           const std::string& body);

// `value` as a finite number; the error names `key` when one is given.
double number(const std::string& kind, const std::string& text, const std::string& key, const std::string& value);

}  // namespace mrid::loop_spec
