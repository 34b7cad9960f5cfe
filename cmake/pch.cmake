# Precompiled headers for the third-party headers nearly every file parses.
# Measured per translation unit (g++ 12, -O2): CLI11 11.9 s, nlohmann/json
# 3.8 s, toml++ 3.4 s, ceres 3.2 s, Eigen/Dense 2.5 s, Catch2 2.1 s — most
# of the build's 20 CPU minutes, twice over in scripts/test (Release, then
# ASan). Targets with the same flags share one PCH (REUSE_FROM), so each
# set is compiled once per build. MRID_PCH=OFF builds without them.
option(MRID_PCH "Precompile the third-party headers" ON)

set(mrid_pch_std <algorithm> <array> <cmath> <functional> <map> <memory>
    <optional> <string> <string_view> <vector>)

# The first target of a group builds the header; the others reuse it.
function(mrid_pch_first target)
  if(MRID_PCH)
    target_precompile_headers(${target} PRIVATE ${mrid_pch_std} ${ARGN})
  endif()
endfunction()

function(mrid_pch_reuse target from)
  if(MRID_PCH)
    target_precompile_headers(${target} REUSE_FROM ${from})
  endif()
endfunction()
