// The finite-difference steps of porosity parameters (a density's porosity, a density map's
// porosity_at_reference and porosity_slope).
//
// Why they need their own: a candidate's packing is searched only to within
// simulation.sample.porosity_tolerance of its target, and a finite-difference neighbour
// consolidates its centre's packing when that lands within the tolerance of the neighbour's
// target (calibrate/fit/dem_simulator.h). Same spheres, same contacts: the same porosity and
// the same curves. A porosity step that moves every target by less than the tolerance
// therefore differences nothing: its Jacobian column is zero, the search never moves the
// parameter, and the identifiability analysis calls it insensitive. On the KFS density map,
// 2 % of the slope's box moved the porosities by at most 0.0009 against a tolerance of 0.003,
// and the fit kept the slope where it started; three tolerances' step scored 0.076 against its
// centre's 0.116 (docs/how_the_defaults_were_chosen.md, "Porosity difference step"). A step that
// moves the most-moved condition's porosity by several tolerances makes the neighbours search
// packings of their own at a porosity that really differs, so the difference measures the
// density's effect.
//
// The identifiability analysis takes this step for a porosity parameter instead of its
// relative step: 5 % of a porosity of 0.43 is a density change of 0.02, the spacing of two
// lab density groups, beyond the reach of the preparation at the loose and the dense end.
#pragma once

#include <vector>

#include "calibrate/fit/calibration_config.h"

namespace triaxcal::calibrate {

// optimizer.porosity_step_tolerances when the job does not set it. 3: the centre and a
// neighbour each land anywhere within one tolerance of their targets, so the porosity they
// difference is 3 +- 2 tolerances apart, never less than one tolerance.
inline constexpr double kDefaultPorosityStepTolerances = 3.0;

// Per free coordinate of job.parameters (physical units), the finite-difference step of a
// porosity parameter: job.porosity_step_tolerances x simulation.sample.porosity_tolerance
// divided by how far one unit of the parameter moves the porosity of its most-moved condition
// (1 for a porosity, max |x - reference| over the conditions for a map's slope). 0 for the
// other parameters, for every parameter when porosity_step_tolerances is 0, and for a slope
// whose conditions all lie at the map's reference.
std::vector<double> PorosityDifferenceSteps(const CalibrationJob& job);

// The same steps as least forward-difference steps in the optimiser's unit box
// (OptimizerOptions::minimum_jacobian_steps), at most 0.5. A log-scaled parameter takes the
// step's logarithm at its upper bound, where a fixed step is the smallest in ln.
std::vector<double> UnitDifferenceSteps(const ParameterSpace& space,
                                        const std::vector<double>& steps);

}  // namespace triaxcal::calibrate
