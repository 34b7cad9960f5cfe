// Internal to the report stage: what every self-contained page shares — the
// escaping, the number formats and the inline style sheet.
#pragma once
#include <string>

#include "fit/fit.h"

namespace mrid::report_internal {

std::string html_escape(const std::string& s);

// "191.47 + 35.224·I + 22.781·I² − 1.5337·I³"
std::string polynomial_text(const Polynomial& p);

// The pages' CSS (no external references).
extern const char* const kPageStyle;

}  // namespace mrid::report_internal
