// Tables built from the model fitted to the shipped noisy fixture, against
// tables built from the noise-free truth (issue: within 5 N for |v| ≤ 90 mm/s).
#include <catch2/catch.hpp>
#include <cmath>

#include "fit/pipeline.h"
#include "model/synth.h"
#include "report/truth_compare.h"
#include "tables/tables.h"

using namespace mrid;

TEST_CASE("forward tables of the fitted fixture model are within 5 N of the truth's") {
  const FitRecord record =
      fit_campaign_record(load_campaign(MRID_SOURCE_DIR "/fixtures/bench"), {}, "test");
  REQUIRE(record.summary.all_converged());
  const TableSet fitted = build_tables(record.summary.joint.model, record.stroke, {});

  // The truth the fixture was generated from (fixtures/bench/truth.json).
  const TableSet exact = build_tables(truth_current_model(SynthTruth{}), Stroke{4.0, 4.0}, {});

  double worst = 0.0;
  for (std::size_t r = 0; r < fitted.current_a.size(); ++r)
    for (std::size_t c = 0; c < fitted.velocity_mm_s.size(); ++c) {
      if (std::abs(fitted.velocity_mm_s[c]) > 90.0) continue;
      worst = std::max({worst, std::abs(fitted.force_accel_n(r, c) - exact.force_accel_n(r, c)),
                        std::abs(fitted.force_decel_n(r, c) - exact.force_decel_n(r, c))});
    }
  // The joint model's loop error is ~0.02 % of ~500 N RMS; near velocity
  // reversal (steep z) the pointwise error is a few times the RMS. 5 N is the
  // issue's bar; a fit with the seed's biases misses it by several times.
  INFO("worst |ΔF| = " << worst << " N");
  CHECK(worst < 5.0);
  WARN("forward tables of the fitted fixture vs the truth's: worst |dF| = " << worst << " N");
}
