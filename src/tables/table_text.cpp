#include "tables/table_text.h"

#include <algorithm>
#include <cstring>
#include <functional>
#include <string_view>


namespace mrid::table_text {

using nlohmann::json;

namespace {

char* put_chars(char* p, std::string_view s) {
  copy_short(p, s.data(), s.size());
  return p + s.size();
}

// A grid cell's text, written by `format` (at most kMaxNumberChars + 1: a C
// float's "f") from the
// value's digits: from a forward grid's, converted once for the three files,
// or from an inverse grid's value, converted here unless it repeats its
// predecessor bit for bit; then its text is copied. Most cells of an inverse
// grid are saturated and repeat one current, and holding their digits
// (32 bytes a cell) cost more than converting the few distinct ones.
template <typename Format>
class CellText {
 public:
  explicit CellText(Format format) : format_(format) {}
  char* write(char* out, const DecimalDigits& d) { return format_(out, d); }
  char* write(char* out, double v) {
    if (!have_ || std::memcmp(&v, &last_, sizeof last_) != 0) {
      size_ = static_cast<std::size_t>(format_(text_, decimal_digits(v)) - text_);
      last_ = v;
      have_ = true;
    }
    copy_short(out, text_, size_);
    return out + size_;
  }

 private:
  Format format_;
  char text_[kMaxNumberChars + 1];
  std::size_t size_ = 0;
  double last_ = 0.0;
  bool have_ = false;
};

std::vector<DecimalDigits> axis_digits(const std::vector<double>& a) {
  std::vector<DecimalDigits> d;
  d.reserve(a.size());
  for (double v : a) d.push_back(decimal_digits(v));
  return d;
}

// CSV cells: printf's "%.10g" (10 significant digits: far below the model's
// accuracy, short enough to read).
constexpr int kCsvDigits = 10;

// Each axis value's text, written once per file rather than once per row.
std::vector<std::string> csv_axis(const std::vector<DecimalDigits>& axis) {
  std::vector<std::string> text(axis.size());
  for (std::size_t k = 0; k < axis.size(); ++k) append_general(text[k], axis[k], kCsvDigits);
  return text;
}

// `values`: a grid's, row-major, as doubles or as their digits.
template <typename Values>
void long_csv(TextSink& os, const std::string& head, std::size_t rows, std::size_t cols, const Values& values,
              const std::vector<std::string>& row_axis, const std::vector<std::string>& col_axis,
              const std::vector<std::uint8_t>& codes) {
  os.put(head);
  CellText cell([](char* p, const DecimalDigits& d) { return write_general(p, d, kCsvDigits); });
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < cols; ++c) {
      char* p = os.room(row_axis[r].size() + col_axis[c].size() + kMaxNumberChars + 8);
      p = put_chars(p, row_axis[r]);
      *p++ = ',';
      p = put_chars(p, col_axis[c]);
      *p++ = ',';
      p = cell.write(p, values[r * cols + c]);
      *p++ = ',';
      p = write_int(p, codes[r * cols + c]);
      *p++ = '\n';
      os.end_at(p);
    }
}

const char* branch_text(bool acc) { return acc ? "accelerating (a > 0)" : "decelerating (a <= 0)"; }

// A float literal valid in C99 and C++: printf's "%#.9gf" (9 digits hold a
// float exactly; "#" keeps the decimal point).
char* c_float(char* out, const DecimalDigits& d) {
  out = write_general_keep_point(out, d, 9);
  *out = 'f';
  return out + 1;
}

std::string c_float(double v) {
  char buf[kMaxNumberChars + 1];
  return std::string(buf, c_float(buf, decimal_digits(v)));
}

// Eight values per line: "\n  v, v, …".
template <typename Write>
void c_array(TextSink& os, const std::string& decl, std::size_t count, Write&& write) {
  os.put(decl);
  os.put(" = {");
  for (std::size_t k = 0; k < count; ++k) {
    char* p = os.room(kMaxNumberChars + 8);
    p = put_chars(p, k % 8 == 0 ? std::string_view("\n  ") : std::string_view(" "));
    p = write(p, k);
    *p++ = ',';
    os.end_at(p);
  }
  os.put("\n};\n\n");
}

void c_array(TextSink& os, const std::string& decl, const std::vector<DecimalDigits>& values) {
  c_array(os, decl, values.size(), [&](char* p, std::size_t k) { return c_float(p, values[k]); });
}

void c_array(TextSink& os, const std::string& decl, const std::vector<double>& values) {
  CellText cell([](char* p, const DecimalDigits& d) { return c_float(p, d); });
  c_array(os, decl, values.size(), [&](char* p, std::size_t k) { return cell.write(p, values[k]); });
}

void c_array(TextSink& os, const std::string& decl, const std::vector<std::uint8_t>& values) {
  c_array(os, decl, values.size(), [&](char* p, std::size_t k) { return write_int(p, values[k]); });
}

void c_axis_macros(TextSink& os, const std::string& name, const std::vector<double>& a) {
  os += "#define MRID_TABLES_N_" + name + ' ' + std::to_string(a.size()) + '\n';
  os += "#define MRID_TABLES_" + name + "_MIN " + c_float(a.front()) + '\n';
  os += "#define MRID_TABLES_" + name + "_MAX " + c_float(a.back()) + '\n';
  os += "#define MRID_TABLES_" + name + "_STEP " +
        c_float((a.back() - a.front()) / static_cast<double>(a.size() - 1)) + "\n\n";
}

void json_number(TextSink& out, const DecimalDigits& d) {
  out.end_at(write_json_number(out.room(kMaxNumberChars), d));
}

void json_number(TextSink& out, const json& v) {
  if (v.is_number_float()) json_number(out, decimal_digits(v.get<double>()));
  else out += v.dump();
}

bool all_numbers(const json& a) {
  return std::all_of(a.begin(), a.end(), [](const json& e) { return e.is_number(); });
}

std::string indent(int depth) { return std::string(static_cast<std::size_t>(depth), ' '); }

// A grid as an array of rows, each row one line, at nesting `depth`;
// `cell(p, r, c)` writes a cell at p and returns its end.
template <typename Cell>
void json_rows(TextSink& b, std::size_t rows, std::size_t cols, int depth, Cell&& cell) {
  const std::string pad = indent(depth + 1);
  b.put("[\n");
  for (std::size_t r = 0; r < rows; ++r) {
    b.put(pad);
    b.put("[");
    for (std::size_t c = 0; c < cols; ++c) {
      char* p = b.room(kMaxNumberChars + 2);
      if (c) p = put_chars(p, ", ");
      b.end_at(cell(p, r, c));
    }
    b.put(r + 1 < rows ? "],\n" : "]\n");
  }
  b.put(indent(depth));
  b.put("]");
}

template <typename Values>
void json_grid(TextSink& out, std::size_t rows, std::size_t cols, const Values& values, int depth) {
  CellText cell([](char* p, const DecimalDigits& d) { return write_json_number(p, d); });
  json_rows(out, rows, cols, depth,
            [&](char* p, std::size_t r, std::size_t c) { return cell.write(p, values[r * cols + c]); });
}

void json_codes(TextSink& out, const FlagGrid<std::uint8_t>& g, int depth) {
  json_rows(out, g.rows, g.cols, depth, [&](char* p, std::size_t r, std::size_t c) { return write_int(p, g(r, c)); });
}

void json_axis(TextSink& out, const std::vector<DecimalDigits>& a) {
  out += '[';
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (k) out += ", ";
    json_number(out, a[k]);
  }
  out += ']';
}

// {"accelerating": {a_name: grid, b_name: codes}, "decelerating": {…}} in
// key order (nlohmann's objects are sorted, and the file always was).
void json_branches(TextSink& out, int depth, const std::string& values_name,
                   const std::function<void(bool, int)>& values, const std::string& codes_name,
                   const std::function<void(bool, int)>& codes) {
  const std::string pad1 = indent(depth + 1), pad2 = indent(depth + 2);
  const bool codes_first = codes_name < values_name;
  out += "{\n";
  for (bool acc : {true, false}) {
    out += pad1 + (acc ? "\"accelerating\": {\n" : "\"decelerating\": {\n");
    for (int k = 0; k < 2; ++k) {
      const bool is_codes = (k == 0) == codes_first;
      out += pad2 + '"' + (is_codes ? codes_name : values_name) + "\": ";
      (is_codes ? codes : values)(acc, depth + 2);
      out += k == 0 ? ",\n" : "\n";
    }
    out += pad1 + (acc ? "},\n" : "}\n");
  }
  out += indent(depth) + "}";
}

}  // namespace

std::vector<DecimalDigits> grid_digits(const Grid& g) { return axis_digits(g.values); }

TableDigits axis_digits(const TableSet& t) {
  TableDigits d;
  d.velocity = axis_digits(t.velocity_mm_s);
  d.current = axis_digits(t.current_a);
  d.force = axis_digits(t.force_n);
  return d;
}

void forward_csv(TextSink& os, const TableSet& t, const TableDigits& d, bool acc) {
  const std::string head = std::string("# mrid forward table, ") + branch_text(acc) +
                           " branch. Long format: one row per cell, current-major then velocity.\n"
                           "# flags: bit 1 = |v| beyond the stroke's peak velocity (value at peak held), "
                           "bit 2 = current outside the runs' range.\n"
                           "current_A,velocity_mm_s,force_N,flags\n";
  const Grid& g = acc ? t.force_accel_n : t.force_decel_n;
  long_csv(os, head, g.rows, g.cols, acc ? d.force_accel : d.force_decel, csv_axis(d.current), csv_axis(d.velocity),
                  (acc ? t.force_accel_flags : t.force_decel_flags).values);
}

void inverse_csv(TextSink& os, const TableSet& t, const TableDigits& d, bool acc) {
  const std::string head = std::string("# mrid inverse table, ") + branch_text(acc) +
                           " branch. Long format: one row per cell, velocity-major then force demand.\n"
                           "# saturation: 0 = achieved, 1 = demand below every achievable force, "
                           "2 = demand above every achievable force (closest achievable used).\n"
                           "velocity_mm_s,force_N,current_A,saturation\n";
  const Grid& g = acc ? t.current_accel_a : t.current_decel_a;
  long_csv(os, head, g.rows, g.cols, g.values, csv_axis(d.velocity), csv_axis(d.force),
                  (acc ? t.current_accel_saturation : t.current_decel_saturation).values);
}

void c_header(TextSink& os, const TableSet& t, const TableDigits& d) {
  os += "/* mrid lookup tables, generated by `mrid tables` (source: " + t.source + ").\n"
        " * Units: velocity mm/s, current A, force N. Branch ACCEL: a > 0, DECEL: a <= 0.\n"
        " * Forward FORCE_*[current][velocity]; inverse CURRENT_*[velocity][force].\n"
        " * Saturation codes: 0 achieved, 1 demand below, 2 demand above the achievable force.\n"
        " * Valid C99 and C++. */\n"
        "#ifndef MRID_TABLES_H\n#define MRID_TABLES_H\n\n"
        "#if defined(__GNUC__)\n#define MRID_TABLES_UNUSED __attribute__((unused))\n#else\n"
        "#define MRID_TABLES_UNUSED\n#endif\n\n";
  c_axis_macros(os, "VELOCITY", t.velocity_mm_s);
  c_axis_macros(os, "CURRENT", t.current_a);
  c_axis_macros(os, "FORCE", t.force_n);
  os += "#define MRID_TABLES_PEAK_VELOCITY " + c_float(t.peak_velocity_mm_s) + "\n\n";
  const std::string f = "static const float MRID_TABLES_UNUSED ";
  const std::string u = "static const unsigned char MRID_TABLES_UNUSED ";
  c_array(os, f + "mrid_velocity_mm_s[MRID_TABLES_N_VELOCITY]", d.velocity);
  c_array(os, f + "mrid_current_a[MRID_TABLES_N_CURRENT]", d.current);
  c_array(os, f + "mrid_force_n[MRID_TABLES_N_FORCE]", d.force);
  const std::string fwd = "[MRID_TABLES_N_CURRENT * MRID_TABLES_N_VELOCITY]";
  const std::string inv = "[MRID_TABLES_N_VELOCITY * MRID_TABLES_N_FORCE]";
  os += "/* Row-major flat arrays: FORCE_x[i * N_VELOCITY + j], CURRENT_x[j * N_FORCE + k]. */\n";
  c_array(os, f + "mrid_force_accel_n" + fwd, d.force_accel);
  c_array(os, f + "mrid_force_decel_n" + fwd, d.force_decel);
  c_array(os, f + "mrid_current_accel_a" + inv, t.current_accel_a.values);
  c_array(os, f + "mrid_current_decel_a" + inv, t.current_decel_a.values);
  c_array(os, u + "mrid_current_accel_saturation" + inv, t.current_accel_saturation.values);
  c_array(os, u + "mrid_current_decel_saturation" + inv, t.current_decel_saturation.values);
  os += "#endif /* MRID_TABLES_H */\n";
}

void json_text(TextSink& out, const json& v, int depth) {
  const std::string pad = indent(depth + 1);
  if (v.is_object() && !v.empty()) {
    out += "{\n";
    std::size_t k = 0;
    for (auto it = v.begin(); it != v.end(); ++it) {
      out += pad + json(it.key()).dump() + ": ";
      json_text(out, it.value(), depth + 1);
      out += ++k < v.size() ? ",\n" : "\n";
    }
    out += indent(depth) + "}";
  } else if (v.is_array() && !v.empty() && all_numbers(v)) {
    out += '[';
    for (std::size_t k = 0; k < v.size(); ++k) {
      if (k) out += ", ";
      json_number(out, v[k]);
    }
    out += ']';
  } else if (v.is_array() && !v.empty()) {
    out += "[\n";
    for (std::size_t k = 0; k < v.size(); ++k) {
      out += pad;
      json_text(out, v[k], depth + 1);
      out += k + 1 < v.size() ? ",\n" : "\n";
    }
    out += indent(depth) + "]";
  } else if (v.is_number()) {
    json_number(out, v);
  } else {
    out += v.dump();
  }
}

void tables_json(TextSink& out, const TableSet& t, const TableDigits& d, const json& meta) {
  json keys = meta;
  for (const char* k : {"axes", "forward", "inverse"}) keys[k] = nullptr;  // written below
  out += "{\n";
  std::size_t n = 0;
  for (auto it = keys.begin(); it != keys.end(); ++it) {
    out += ' ';
    out += json(it.key()).dump();
    out += ": ";
    if (it.key() == "axes") {
      out += "{\n  \"current_a\": ";
      json_axis(out, d.current);
      out += ",\n  \"force_n\": ";
      json_axis(out, d.force);
      out += ",\n  \"velocity_mm_s\": ";
      json_axis(out, d.velocity);
      out += "\n }";
    } else if (it.key() == "forward") {
      json_branches(
          out, 1, "force_n",
          [&](bool acc, int depth) {
            const Grid& g = acc ? t.force_accel_n : t.force_decel_n;
            json_grid(out, g.rows, g.cols, acc ? d.force_accel : d.force_decel, depth);
          },
          "flags", [&](bool acc, int depth) { json_codes(out, acc ? t.force_accel_flags : t.force_decel_flags, depth); });
    } else if (it.key() == "inverse") {
      json_branches(
          out, 1, "current_a",
          [&](bool acc, int depth) {
            const Grid& g = acc ? t.current_accel_a : t.current_decel_a;
            json_grid(out, g.rows, g.cols, g.values, depth);
          },
          "saturation",
          [&](bool acc, int depth) {
            json_codes(out, acc ? t.current_accel_saturation : t.current_decel_saturation, depth);
          });
    } else {
      json_text(out, it.value(), 1);
    }
    out += ++n < keys.size() ? ",\n" : "\n";
  }
  out += "}\n";
}

}  // namespace mrid::table_text
