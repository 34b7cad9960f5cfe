// `mrid validate --traces`: each predicted run as a CSV, for plotting the
// prediction against the measurement in the user's own tools.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "fit/validate.h"

namespace mrid {

// The CSV file name of summary.runs[index] inside the traces folder:
// "NN_<file stem>[_seg<K>].csv", NN the run's position (names stay unique
// when two folders hold files of the same name).
std::string trace_file_name(const ValidationSummary& summary, std::size_t index);

// Writes one CSV per run into `folder`, replacing the set a previous
// validation left there as a whole (a folder holding anything but traces is
// refused):
// t_s, x_mm (filtered, centred: what the model was driven with), v_mm_s,
// current_a, force_measured_n (calibrated, unfiltered), force_predicted_n
// (with --calibrate-level: with the run's gain and offset applied), scored (1
// inside the scoring window; the level calibration's samples are not). Returns
// the paths written.
std::vector<std::filesystem::path> write_validation_traces(const ValidationSummary& summary,
                                                           const std::filesystem::path& folder);

// Throws when `folder` exists holding anything but traces (checked before
// any output is written).
void check_traces_folder(const std::filesystem::path& folder);

// Removes `folder` if it holds only traces (a validation without --traces
// must not leave an earlier validation's beside its own validation.json).
void remove_traces(const std::filesystem::path& folder);

}  // namespace mrid
