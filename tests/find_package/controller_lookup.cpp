// Embeds only the header-only lookup: prints the current for a force demand.
#include <cstdio>
#include <cstdlib>

#include "tables/lookup.h"

int main(int argc, char** argv) {
  if (argc != 4) return 1;
  const mrid::TableSet t = mrid::load_table_set(argv[1]);
  const double f = std::atof(argv[2]), v = std::atof(argv[3]);
  std::printf("%.9g %.9g\n", t.current(f, v, true), t.force(v, t.current(f, v, true), true));
  return 0;
}
