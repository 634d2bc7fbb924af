#include "kernel/protocol/sample_preparation.h"

#include <algorithm>
#include <cmath>

#include "kernel/core/error.h"

namespace triaxcal::kernel {
namespace {

// The consolidated porosity a method gives against its preparation friction, measured on the
// paper-size sample (radius 0.85-1.41 mm in 39.1 x 80 mm, 100 kPa, seed 1): the search's model.
// Another sample (size, radii, pressure) shifts the curve more than it changes its shape, so
// the search learns that shift from its own attempts (kernel/protocol/sample_preparation.h).
struct FrictionCurve {
  double n[5];
  double mu[5];

  double Porosity(double friction) const {
    for (int k = 1; k < 5; ++k) {
      if (friction <= mu[k] || k == 4) {
        const double f = (friction - mu[k - 1]) / (mu[k] - mu[k - 1]);
        return n[k - 1] + f * (n[k] - n[k - 1]);
      }
    }
    return n[4];
  }
  // The friction whose porosity is `porosity`, clamped to [0, max_friction].
  double Friction(double porosity, double max_friction) const {
    if (porosity <= n[0]) return 0.0;
    for (int k = 1; k < 5; ++k) {
      if (porosity <= n[k]) {
        const double f = (porosity - n[k - 1]) / (n[k] - n[k - 1]);
        return std::min(max_friction, mu[k - 1] + f * (mu[k] - mu[k - 1]));
      }
    }
    return max_friction;
  }
};

const FrictionCurve& CurveOf(PreparationMethod method) {
  static const FrictionCurve kExpansion{{0.371, 0.395, 0.419, 0.44, 0.46},
                                        {0.0, 0.1, 0.3, 0.6, 1.0}};
  static const FrictionCurve kCompaction{{0.372, 0.397, 0.417, 0.428, 0.44},
                                         {0.0, 0.1, 0.3, 0.5, 1.0}};
  return method == PreparationMethod::kCompaction ? kCompaction : kExpansion;
}

// The curve's shift with the confining stress: compaction's measured range (friction 0 and 1)
// was [0.3715, 0.4390] at 100 kPa, [0.3630, 0.4340] at 200 and [0.3529, 0.4270] at 300 kPa,
// about -0.0075 per 100 kPa; radius expansion's is not measured (0).
double PressureShift(PreparationMethod method, double confining_stress) {
  if (method != PreparationMethod::kCompaction) return 0.0;
  return -0.0075 * (confining_stress / 100e3 - 1.0);
}

struct Trial {
  PreparationStatus status = PreparationStatus::kNotConverged;
  std::string message;
  Packing packing;
  long steps = 0;
};

// Grows the sample at fixed walls with friction `mu`, then consolidates it with the same friction.
Trial MakeWithFriction(const SampleOptions& sample, const EngineOptions& engine_options,
                       const LinearContactParams& wall, double confining_stress,
                       const ServoOptions& servo, double mu,
                       const std::function<bool()>& keep_going) {
  ContactModel model;
  model.linear.normal_stiffness = sample.generation_normal_stiffness;
  model.linear.shear_stiffness =
      sample.generation_normal_stiffness / sample.generation_stiffness_ratio;
  model.linear.friction = mu;
  LinearContactParams wall_contact = wall;
  wall_contact.normal_stiffness = model.linear.normal_stiffness;
  wall_contact.shear_stiffness = model.linear.shear_stiffness;
  SampleOptions grow = sample;
  grow.generation_friction = mu;
  if (grow.method == PreparationMethod::kRadiusExpansion)
    grow.growth_wall_stress = confining_stress;
  SampleReport report;
  std::unique_ptr<Engine> engine =
      BuildCylindricalSample(grow, engine_options, model, wall_contact, &report);
  Trial trial;
  trial.steps = report.growth_steps + report.settle_steps;
  // A distributed packing relaxed at fixed walls is prestressed far above the confining
  // stress when its nominal porosity is below random close packing (~1 MPa at 0.32 with
  // kn = 6e4 N/m). Walls let out at the servo's usual speed cap outran the packing's elastic
  // rebound: it burst, and re-jammed as loose as a cloud compacted at the same friction (nominal
  // 0.32 and 0.45 consolidated at 0.417 and 0.426). A tenth of the cap lets it unload
  // elastically, keeping the density the overlaps stood for.
  const double speed_factor = sample.method == PreparationMethod::kDistribute ? 0.1 : 1.0;
  const double max_speed =
      speed_factor * ServoMaxSpeed(*engine, servo, confining_stress, wall_contact.normal_stiffness);
  const ConsolidationOutcome c = ConsolidateIsotropically(
      engine.get(), confining_stress, servo, max_speed,
      [&](long) { return !keep_going || keep_going(); });
  trial.steps += c.steps;
  trial.message = c.message;
  switch (c.status) {
    case ConsolidationStatus::kConverged: trial.status = PreparationStatus::kReady; break;
    case ConsolidationStatus::kNotConverged: trial.status = PreparationStatus::kNotConverged; break;
    case ConsolidationStatus::kStopped: trial.status = PreparationStatus::kStopped; break;
    case ConsolidationStatus::kUnstable: trial.status = PreparationStatus::kUnstable; break;
  }
  trial.packing = PackingFromEngine(*engine, sample.particle_density);
  trial.packing.method = PreparationMethodName(sample.method);
  trial.packing.generation_friction = mu;
  trial.packing.confining_stress = confining_stress;
  trial.packing.porosity_generated = report.porosity;
  trial.packing.generation_steps = report.growth_steps + report.settle_steps;
  trial.packing.consolidation_steps = c.steps;
  return trial;
}

}  // namespace

PreparedSample PrepareSample(const SampleOptions& sample, const EngineOptions& engine_options,
                             const LinearContactParams& wall, double confining_stress,
                             const ServoOptions& servo, const std::function<bool()>& keep_going) {
  sample.Validate();
  servo.Validate();
  RequirePositive("confining_stress", confining_stress);
  PreparedSample out;
  auto attempt = [&](double mu) {
    Trial t = MakeWithFriction(sample, engine_options, wall, confining_stress, servo, mu,
                               keep_going);
    out.total_steps += t.steps;
    if (t.status == PreparationStatus::kReady) {
      out.attempts.push_back({mu, t.packing.porosity});
    }
    return t;
  };
  auto accept = [&](Trial&& t) {
    out.status = t.status;
    out.message = t.status == PreparationStatus::kReady ? "ready" : t.message;
    out.packing = std::move(t.packing);
    return out;
  };

  if (!sample.auto_generation_friction) return accept(attempt(sample.generation_friction));

  const double target = sample.porosity, tol = sample.porosity_tolerance;
  const double mu_max = sample.max_generation_friction;
  // Bracket: lo gives a porosity below the target, hi above (porosity rises with friction).
  double lo_mu = -1.0, lo_n = 0.0, hi_mu = -1.0, hi_n = 0.0;
  // Until the target is bracketed, each attempt moves the model curve onto the attempt's
  // porosity (a shift, learnt from this sample) and the next friction inverts it: on the
  // paper-size sample the first guess is usually within tolerance, and a small or otherwise
  // shifted sample needs one or two more, where halving or doubling the friction needed four.
  const FrictionCurve& curve = CurveOf(sample.method);
  double shift = PressureShift(sample.method, confining_stress);
  double mu = curve.Friction(target - shift, mu_max);
  Trial best;
  double best_error = INFINITY;
  constexpr int kMaxAttempts = 7;
  for (int k = 0; k < kMaxAttempts; ++k) {
    Trial t = attempt(mu);
    if (t.status != PreparationStatus::kReady) return accept(std::move(t));
    const double n = t.packing.porosity;
    const double error = std::fabs(n - target);
    if (error < best_error) {
      best_error = error;
      best = t;
    }
    if (error <= tol) return accept(std::move(t));
    if (n < target) {
      lo_mu = mu;
      lo_n = n;
    } else {
      hi_mu = mu;
      hi_n = n;
    }
    // Out of reach: measure the other end of the range too (one more preparation, on a run
    // that is refused anyway), so that the message gives the reachable porosities as numbers.
    const bool too_dense = hi_mu == 0.0 && hi_n > target;
    const bool too_loose = lo_mu == mu_max && lo_n < target;
    if (too_dense || too_loose) {
      const double other_mu = too_dense ? mu_max : 0.0;
      const Trial other = attempt(other_mu);
      const double densest = too_dense ? hi_n : other.packing.porosity;
      const double loosest = too_dense ? other.packing.porosity : lo_n;
      const std::string friction = "sample." + PreparationFrictionName(sample.method);
      const bool measured = other.status == PreparationStatus::kReady;
      out.status = PreparationStatus::kUnreachablePorosity;
      out.message = "sample.porosity = " + FormatValue(target) + " is " +
                    (too_dense ? "denser" : "looser") + " than the " +
                    PreparationMethodName(sample.method) + " method reaches at " +
                    FormatValue(confining_stress * 1e-3) + " kPa: reachable range [" +
                    (measured || too_dense ? FormatValue(densest) : std::string("?")) + ", " +
                    (measured || too_loose ? FormatValue(loosest) : std::string("?")) + "] (" +
                    friction + " 0 to " + FormatValue(mu_max) + ")";
      return out;
    }
    if (lo_mu >= 0.0 && hi_mu >= 0.0) {
      // Secant inside the bracket, kept away from its ends.
      const double f = std::clamp((target - lo_n) / (hi_n - lo_n), 0.05, 0.95);
      mu = lo_mu + f * (hi_mu - lo_mu);
    } else {
      shift = n - curve.Porosity(mu);
      const double next = curve.Friction(target - shift, mu_max);
      // The learnt step must move the right way; where the curve's flat ends keep it from
      // moving, go to the end of the range, which also settles whether the target is reachable.
      const bool all_too_loose = lo_mu < 0.0;  // every attempt so far above the target
      if (all_too_loose) {
        mu = next < mu ? next : (mu > 0.05 ? 0.5 * mu : 0.0);
      } else {
        mu = next > mu ? next : std::min(mu_max, std::max(2.0 * mu, mu + 0.1));
      }
    }
  }
  // The sheared sample's check is 0.005: accept the best attempt within it, refuse otherwise.
  if (best_error <= 0.005) return accept(std::move(best));
  out.status = PreparationStatus::kUnreachablePorosity;
  out.message = "sample.porosity = " + FormatValue(target) + ": no " +
                PreparationFrictionName(sample.method) + " within " + std::to_string(kMaxAttempts) +
                " attempts came within 0.005 (closest " + FormatValue(best.packing.porosity) + ")";
  return out;
}

std::unique_ptr<Engine> BuildEngineFromPacking(const Packing& packing,
                                               const EngineOptions& engine_options,
                                               const ContactModel& model,
                                               const LinearContactParams& wall) {
  auto engine = std::make_unique<Engine>(engine_options, model);
  AddSampleWalls(packing.cylinder_radius, packing.bottom_z, packing.top_z, wall, engine.get());
  for (std::size_t k = 0; k < packing.radii.size(); ++k) {
    engine->AddParticle(packing.positions[k], packing.radii[k], packing.particle_density);
  }
  engine->ResetTimeStep();
  return engine;
}

Packing PackingFromEngine(const Engine& engine, double particle_density) {
  Packing p;
  const Particles& q = engine.particles();
  p.positions.resize(q.size());
  p.radii.resize(q.size());
  for (std::size_t i = 0; i < q.size(); ++i) {  // by stable id, so a rebuilt engine is the same
    p.positions[q.id[i]] = q.position[i];
    p.radii[q.id[i]] = q.radius[i];
  }
  p.particle_density = particle_density;
  p.cylinder_radius = engine.cylinders()[0].radius;
  p.bottom_z = engine.planes()[0].point.z;
  p.top_z = engine.planes()[1].point.z;
  p.porosity = SamplePorosity(engine);
  return p;
}

}  // namespace triaxcal::kernel
