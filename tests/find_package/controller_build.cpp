// Links the full table builder through mrid::tables: builds small tables.
#include <cstdio>

#include "tables/tables.h"

int main() {
  mrid::CurrentModel m;
  m.shape = {2.0915, -0.4165, 31.7313, 2.0};
  m.c0 = 2.3264;
  m.alpha.coefficients = {44.0};
  m.k0.coefficients = {1.9};
  mrid::TableOptions o;
  o.current_a = {0.0, 1.0, 0.5};
  const mrid::TableSet t = mrid::build_tables(m, {4.0, 4.0}, o);
  std::printf("%zu\n", t.current_a.size());
  return t.current_a.size() == 3 ? 0 : 1;
}
