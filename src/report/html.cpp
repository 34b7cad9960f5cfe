#include "report/html.h"

#include <cmath>

#include "core/format.h"

namespace mrid::report_internal {

std::string html_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

// "191.47 + 35.224·I + 22.781·I² − 1.5337·I³"
std::string polynomial_text(const Polynomial& p) {
  static const char* powers[] = {"", "·I", "·I²", "·I³", "·I⁴", "·I⁵"};
  std::string s;
  for (std::size_t k = 0; k < p.coefficients.size(); ++k) {
    const double c = p.coefficients[k];
    const std::string pow = k < 6 ? powers[k] : "·I^" + std::to_string(k);
    if (k == 0)
      s += fmt::format("{:.5g}", c);
    else
      s += (c < 0 ? " − " : " + ") + fmt::format("{:.5g}", std::abs(c)) + pow;
  }
  return s;
}

const char* const kPageStyle = R"(
body{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;margin:1.5em auto;max-width:1320px;padding:0 1em;color:#222}
h1{font-size:1.5em;margin-bottom:.2em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:1.6em}
h3{font-size:1.05em;margin:1.2em 0 .3em}
table{border-collapse:collapse;font-size:.85em}td,th{padding:.2em .5em;border-bottom:1px solid #e4e4e4;text-align:right;white-space:nowrap}
th{background:#f3f3f3}td.l,th.l{text-align:left}
table.meta td{text-align:left;border:none;padding:.1em .8em .1em 0}table.meta td:first-child{color:#666}
.se{color:#777;font-size:.9em}.bad{color:#b00020;font-weight:bold}.ok{color:#1b7a1b}
.warn{background:#fdecea;border:2px solid #d93025;border-radius:4px;padding:.6em 1em;margin:1em 0}
.warn h2{border:none;margin:0 0 .3em;color:#b00020;font-size:1.15em}
.note{background:#fff8e1;border:1px solid #f0c36d;border-radius:4px;padding:.5em 1em;margin:1em 0}
.grid2{display:grid;grid-template-columns:repeat(auto-fit,minmax(420px,1fr));gap:10px}
.grid3{display:grid;grid-template-columns:repeat(3,minmax(0,1fr));gap:6px}
@media (max-width:900px){.grid3{grid-template-columns:1fr}}
figure{margin:0}figcaption{font-size:.8em;color:#555;text-align:center}
svg{width:100%;height:auto;display:block}
.scroll{overflow-x:auto}
code{background:#f3f3f3;padding:0 .2em}
)";

}  // namespace mrid::report_internal
