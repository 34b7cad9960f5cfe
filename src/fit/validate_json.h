// validation.json: the record `mrid validate` writes. Units as in fit.json
// (mm, N, A, s); scores are fractions (nrmse 0.01 = 1 % of peak force).
#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>

#include "fit/validate.h"

namespace mrid {

// {"tool", "fit_json", "campaign": {"name", "source"}, "model" (as in fit.json),
//  "runs": [{"file", "current_a", "rmse_n", "nrmse", "nrmse_offset_free", "r2",
//            "samples", "window": {"first_sample", "count", "t0_s", "t1_s", "source"},
//            "x_offset_mm", "stroke": {"frequency_hz", "amplitude_mm"}, "substeps",
//            ["segment"]}], "worst_nrmse", "worst_nrmse_offset_free", "warnings", "seconds"}
// Undefined scores (a zero peak force) are null.
nlohmann::json to_json(const ValidationSummary& summary);

void write_validation_json(const std::filesystem::path& file, const ValidationSummary& summary);

}  // namespace mrid
