// Runs that stronger bonds would repeat step for step, so that a calibration need not run them.
//
// A bond's strengths enter a triaxial run only through its breakage tests (tension above the
// tensile strength, shear above the shear strength: kernel/contact/contact_bond.h); whether
// bonds are installed at all depends only on a strength being positive, and the preparation and
// consolidation before them do not see the strengths (kernel/protocol/triaxial_test.cpp). So if
// no bond broke in a run, every test along its trajectory came out "holds", and a run with the
// same everything but strengths at least as large passes the very same tests: it is the same
// run, bit for bit. A calibration candidate that differs from a simulated one only by a larger
// bond_tensile_N (the shear strength is a fixed multiple of it), where no bond broke in any of
// that candidate's runs, therefore has that candidate's conditions.
//
// Where bonds never break, as with the 5 kN bonds of the paper's Table 2 at 100-300 kPa, that is
// each Levenberg-Marquardt Jacobian's bond column (a forward step to a larger strength) and the
// identifiability step's stronger neighbour: 7 of the Table 2 twin's 46 evaluations. A weaker
// strength is not covered: the largest bond forces are sampled at a few strains only, so they
// cannot prove that no bond would have broken at every step.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

#include "calibrate/fit/simulated_condition.h"

namespace triaxcal::calibrate {

class UnbrokenBondRuns {
 public:
  // `bond_tensile` is the bond tensile strength's index in a candidate's physical values
  // (CalibrationJob::parameters order).
  explicit UnbrokenBondRuns(std::size_t bond_tensile) : bond_tensile_(bond_tensile) {}

  // Keeps a simulated candidate (physical values, the packing seeds its conditions average, its
  // journal record) if a stronger one would repeat its runs: bonds in place (a positive
  // strength), every condition completed and no bond broken in any packing. The most recent
  // kKept are kept.
  void Remember(int record, const std::vector<double>& values,
                const std::vector<std::uint64_t>& seeds,
                const std::vector<SimulatedCondition>& conditions);

  struct Match {
    int record = -1;  // the journal record of the candidate whose runs these are
    const std::vector<SimulatedCondition>* conditions = nullptr;
  };
  // A kept candidate whose runs this one would repeat: the same seeds, the same values except a
  // bond tensile strength at most this one's; the latest such. Empty if none.
  std::optional<Match> Find(const std::vector<double>& values,
                            const std::vector<std::uint64_t>& seeds) const;

  // Enough for a Jacobian's centre and the optimum the identifiability step returns to, which
  // may lie a few dozen evaluations back; each keeps only its conditions' curves.
  static constexpr std::size_t kKept = 64;

 private:
  struct Kept {
    int record = -1;
    std::vector<double> values;
    std::vector<std::uint64_t> seeds;
    std::vector<SimulatedCondition> conditions;
  };
  std::size_t bond_tensile_;
  std::deque<Kept> kept_;
};

// The runs of `conditions` as another candidate's that repeats them: the same results, with no
// steps, attempts or wall time of their own (nothing was run), so that a calibration's run cost
// counts each run once.
std::vector<SimulatedCondition> RepeatedRuns(const std::vector<SimulatedCondition>& conditions);

}  // namespace triaxcal::calibrate
