#include "kernel/protocol/sample_preparation.h"

#include <algorithm>
#include <cmath>

#include "kernel/core/error.h"
#include "kernel/protocol/sample_methods.h"

namespace triaxcal::kernel {
namespace {

// The consolidated porosity a method gives against its preparation friction, measured on the
// paper-size sample (radius 0.85-1.41 mm in 39.1 x 80 mm, 100 kPa, kn 60 kN/m, seed 1; the
// compaction from its shared start): the search's model at the reference overlap scale.
// Another sample (size, radii) shifts the curve more than it changes its shape, so the search
// learns that shift from its own attempts (kernel/protocol/sample_preparation.h).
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
  static const FrictionCurve kCompaction{{0.372, 0.397, 0.418, 0.427, 0.436},
                                         {0.0, 0.1, 0.3, 0.5, 1.0}};
  return method == PreparationMethod::kCompaction ? kCompaction : kExpansion;
}

// The contacts' overlap scale sigma d / kn: how far the confining stress presses spheres of
// mean diameter d into each other, relative to d. Softer contacts or a higher stress pack
// denser: on the paper-size sample (compaction, friction 0.1 and 0.3) kn 25 / 60 / 150 kN/m at
// 100 kPa gave 0.3834 / 0.3972 / 0.4044 and 0.4056 / 0.4182 / 0.4234, and 300 kPa at 60 kN/m
// 0.3778 and 0.4005 (porosity without the overlaps' volume): -2.3 to -3.2 per unit of overlap
// scale, the pressure's effect and the stiffness's one and the same; with the overlaps
// subtracted (SamplePorosity) the searches at 200 and 300 kPa and at 25 kN/m measured -1.9 to
// -2.2. (Radius expansion's is not measured; it is taken alike.)
constexpr double kReferenceOverlapScale = 100e3 * 2.26e-3 / 6e4;
constexpr double kPorosityPerOverlapScale = -2.0;

double OverlapScale(double confining_stress, double normal_stiffness, double mean_diameter) {
  return confining_stress * mean_diameter / normal_stiffness;
}

double ModelOffset(double confining_stress, double normal_stiffness, double mean_diameter) {
  return kPorosityPerOverlapScale *
         (OverlapScale(confining_stress, normal_stiffness, mean_diameter) - kReferenceOverlapScale);
}

double MeanDiameter(const SampleOptions& sample) { return sample.radius_min + sample.radius_max; }

struct Trial {
  PreparationStatus status = PreparationStatus::kNotConverged;
  std::string message;
  Packing packing;
  long steps = 0;
};

PreparationStatus StatusOf(ConsolidationStatus status) {
  switch (status) {
    case ConsolidationStatus::kConverged:
      return PreparationStatus::kReady;
    case ConsolidationStatus::kNotConverged:
      return PreparationStatus::kNotConverged;
    case ConsolidationStatus::kStopped:
      return PreparationStatus::kStopped;
    case ConsolidationStatus::kUnstable:
      return PreparationStatus::kUnstable;
  }
  return PreparationStatus::kUnstable;  // not reached
}

// The walls as the particles see them while a packing is made: their friction, the particles'
// stiffness (PFC's walls take the balls' stiffness).
LinearContactParams PreparationWalls(const LinearContactParams& wall,
                                     const LinearContactParams& particles) {
  LinearContactParams w = wall;
  w.normal_stiffness = particles.normal_stiffness;
  w.shear_stiffness = particles.shear_stiffness;
  return w;
}

// Makes the packing with preparation friction `mu`: the method's growth or compaction (the
// compaction from `start` when given), consolidation with the same friction, then with the
// model's (contact.friction), which is what the test starts from.
Trial MakeWithFriction(const SampleOptions& sample, const EngineOptions& engine_options,
                       const LinearContactParams& contact, const LinearContactParams& wall,
                       double confining_stress, const ServoOptions& servo, double mu,
                       const Packing* start, const std::function<bool()>& keep_going) {
  // The model's own law (linear or Hertz-Mindlin, its rolling resistance), so that the packing
  // holds its porosity when the test consolidates it; no dashpots, as every preparation.
  ContactModel model;
  model.linear = contact;
  model.linear.friction = mu;
  model.linear.normal_damping_ratio = 0.0;
  model.linear.shear_damping_ratio = 0.0;
  const LinearContactParams wall_contact = PreparationWalls(wall, contact);
  SampleOptions grow = sample;
  grow.generation_friction = mu;
  if (grow.method == PreparationMethod::kRadiusExpansion)
    grow.growth_wall_stress = confining_stress;
  SampleReport report;
  std::unique_ptr<Engine> engine;
  if (start != nullptr) {
    engine = BuildEngineFromPacking(*start, engine_options, model, wall_contact);
    report.porosity = start->porosity;
  } else {
    engine = BuildCylindricalSample(grow, engine_options, model, wall_contact, &report);
  }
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
      speed_factor * ServoMaxSpeed(*engine, servo, confining_stress, wall_contact);
  auto consolidate = [&]() {
    const ConsolidationOutcome c =
        ConsolidateIsotropically(engine.get(), confining_stress, servo, max_speed,
                                 [&](long) { return !keep_going || keep_going(); });
    trial.steps += c.steps;
    trial.message = c.message;
    trial.status = StatusOf(c.status);
    return c.steps;
  };
  long consolidation_steps = consolidate();
  if (trial.status == PreparationStatus::kReady && contact.friction != mu) {
    model.linear.friction = contact.friction;
    engine->set_contact_model(model);
    consolidation_steps += consolidate();
  }
  trial.packing = PackingFromEngine(*engine, sample.particle_density);
  trial.packing.method = PreparationMethodName(sample.method);
  trial.packing.generation_friction = mu;
  trial.packing.confining_stress = confining_stress;
  trial.packing.porosity_generated = report.porosity;
  trial.packing.generation_steps = report.growth_steps + report.settle_steps;
  trial.packing.consolidation_steps = consolidation_steps;
  return trial;
}

}  // namespace

double ConfinedNormalStiffness(const LinearContactParams& contact, double confining_stress,
                               double mean_diameter) {
  // Two grains of the mean size: R* = d / 4.
  return contact.SecantNormalStiffness(confining_stress * mean_diameter * mean_diameter,
                                       0.25 * mean_diameter);
}

double PreparationPorosityModel(PreparationMethod method, double friction, double confining_stress,
                                double normal_stiffness, double mean_diameter) {
  return CurveOf(method).Porosity(friction) +
         ModelOffset(confining_stress, normal_stiffness, mean_diameter);
}

PreparedSample MakeCompactionStart(const SampleOptions& sample, const EngineOptions& engine_options,
                                   const LinearContactParams& wall, double confining_stress,
                                   const ServoOptions& servo,
                                   const std::function<bool()>& keep_going) {
  sample.Validate();
  ContactModel model;
  model.linear.normal_stiffness = sample.approach_normal_stiffness;
  model.linear.shear_stiffness = sample.approach_normal_stiffness / sample.approach_stiffness_ratio;
  model.linear.friction = sample.approach_friction;
  const LinearContactParams wall_contact = PreparationWalls(wall, model.linear);
  SampleOptions cloud = sample;
  cloud.method = PreparationMethod::kCompaction;
  cloud.generation_friction = sample.approach_friction;
  std::unique_ptr<Engine> engine =
      BuildCylindricalSample(cloud, engine_options, model, wall_contact, nullptr);
  const double start_porosity = std::min(sample.porosity + kStartPorosityOffset,
                                         0.5 * (sample.porosity + sample.cloud_porosity));
  const double max_speed = ServoMaxSpeed(*engine, servo, confining_stress, wall_contact);
  bool stopped = false;
  const ConsolidationOutcome c =
      ConsolidateIsotropically(engine.get(), confining_stress, servo, max_speed, [&](long) {
        stopped = keep_going && !keep_going();
        return !stopped && SamplePorosity(*engine) > start_porosity;
      });
  PreparedSample out;
  out.total_steps = c.steps;
  out.status = stopped ? PreparationStatus::kStopped : PreparationStatus::kReady;
  if (!stopped && c.status != ConsolidationStatus::kStopped) {
    // Converged before it got there: a cloud as dense as the start (cloud_porosity near the
    // target) stands already; it is as good a start.
    out.status = StatusOf(c.status);
  }
  out.message = out.status == PreparationStatus::kReady ? "ready" : c.message;
  StopAllMotion(engine.get());
  out.packing = PackingFromEngine(*engine, sample.particle_density);
  out.packing.method = "compaction_start";
  out.packing.generation_friction = sample.approach_friction;
  out.packing.confining_stress = confining_stress;
  out.packing.porosity_generated = sample.cloud_porosity;
  out.packing.generation_steps = c.steps;
  return out;
}

PreparedSample PrepareSample(const SampleOptions& sample, const EngineOptions& engine_options,
                             const LinearContactParams& contact, const LinearContactParams& wall,
                             double confining_stress, const ServoOptions& servo,
                             const PreparationStart& start,
                             const std::function<bool()>& keep_going) {
  sample.Validate();
  servo.Validate();
  RequirePositive("confining_stress", confining_stress);
  PreparedSample out;
  std::shared_ptr<const Packing> compaction_start;
  if (sample.method == PreparationMethod::kCompaction) {
    compaction_start = start.compaction_start;
    if (!compaction_start) {
      PreparedSample made =
          MakeCompactionStart(sample, engine_options, wall, confining_stress, servo, keep_going);
      out.total_steps += made.total_steps;
      if (made.status != PreparationStatus::kReady) {
        out.status = made.status;
        out.message = made.message;
        return out;
      }
      compaction_start = std::make_shared<const Packing>(std::move(made.packing));
    }
  }
  int attempts_started = 0;
  auto attempt = [&](double mu) {
    if (start.on_attempt) start.on_attempt(++attempts_started, mu);
    Trial t = MakeWithFriction(sample, engine_options, contact, wall, confining_stress, servo, mu,
                               compaction_start.get(), keep_going);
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
  // Unless the sample allows more, the model's friction bounds the preparation friction: a
  // packing prepared with more partly collapses when the model's friction takes over (its
  // porosity is measured after that, so allowing it is safe, only not always worth an attempt).
  const bool capped_by_model =
      !sample.generation_friction_above_model && contact.friction < sample.max_generation_friction;
  const double mu_max = capped_by_model ? contact.friction : sample.max_generation_friction;
  // Bracket: lo gives a porosity below the target, hi above (porosity rises with friction).
  double lo_mu = -1.0, lo_n = 0.0, hi_mu = -1.0, hi_n = 0.0;
  // Until the target is bracketed, each attempt moves the model curve onto the attempt's
  // porosity (a shift, learnt from this sample) and the next friction inverts it: on the
  // paper-size sample the first guess is usually within tolerance, and a small or otherwise
  // shifted sample needs one or two more, where halving or doubling the friction needed four.
  const FrictionCurve& curve = CurveOf(sample.method);
  const double d = MeanDiameter(sample);
  const double offset =
      ModelOffset(confining_stress, ConfinedNormalStiffness(contact, confining_stress, d), d);
  double shift = std::isfinite(start.porosity_shift) ? start.porosity_shift : 0.0;
  double mu = curve.Friction(target - offset - shift, mu_max);
  if (start.earlier) {
    const EarlierPreparation& e = *start.earlier;
    const bool same_contacts = SamePreparationContacts(e.contact, contact);
    shift = e.porosity -
            PreparationPorosityModel(sample.method, e.friction, confining_stress,
                                     ConfinedNormalStiffness(e.contact, confining_stress, d), d);
    mu = same_contacts ? std::min(e.friction, mu_max)
                       : curve.Friction(target - offset - shift, mu_max);
  }
  double best_error = INFINITY, best_porosity = NAN, best_friction = NAN;
  constexpr int kMaxAttempts = 8;
  for (int k = 0; k < kMaxAttempts; ++k) {
    Trial t = attempt(mu);
    if (t.status != PreparationStatus::kReady) return accept(std::move(t));
    const double n = t.packing.porosity;
    const double error = std::fabs(n - target);
    if (error < best_error) {
      best_error = error;
      best_porosity = n;
      best_friction = mu;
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
      out.message =
          "sample.porosity = " + FormatValue(target) + " is " + (too_dense ? "denser" : "looser") +
          " than the " + PreparationMethodName(sample.method) + " method reaches at " +
          FormatMeasured(confining_stress * 1e-3) + " kPa with " +
          (contact.hertz()
               ? "Hertz-Mindlin G " + FormatMeasured(contact.shear_modulus * 1e-6) + " MPa, nu " +
                     FormatMeasured(contact.poisson_ratio) +
                     (contact.power_law() ? ", exponent " + FormatMeasured(contact.normal_exponent)
                                          : std::string())
               : "kn " + FormatMeasured(contact.normal_stiffness) + " N/m") +
          ": reachable range [" +
          (measured || too_dense ? FormatMeasured(densest, 5) : std::string("?")) + ", " +
          (measured || too_loose ? FormatMeasured(loosest, 5) : std::string("?")) + "] (" +
          friction + " 0 to " + FormatMeasured(mu_max) +
          (capped_by_model ? ", the model's friction: a packing prepared with more partly "
                             "collapses when the model's friction takes over; "
                             "sample.max_generation_friction allows more"
                           : "") +
          ")";
      return out;
    }
    if (lo_mu >= 0.0 && hi_mu >= 0.0) {
      // Secant inside the bracket, kept away from its ends.
      const double f = std::clamp((target - lo_n) / (hi_n - lo_n), 0.05, 0.95);
      mu = lo_mu + f * (hi_mu - lo_mu);
    } else {
      shift = n - offset - curve.Porosity(mu);
      const double next = curve.Friction(target - offset - shift, mu_max);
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
  out.status = PreparationStatus::kUnreachablePorosity;
  out.message = "sample.porosity = " + FormatValue(target) + ": no " +
                PreparationFrictionName(sample.method) + " within " + std::to_string(kMaxAttempts) +
                " attempts came within sample.porosity_tolerance = " + FormatValue(tol) +
                " (closest " + FormatValue(best_porosity) + " at friction " +
                FormatValue(best_friction) +
                "; a sample this size scatters by about that much between nearby frictions: " +
                "a larger tolerance or sample reaches it)";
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
  engine->RestoreShearSprings(packing.shear_springs);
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
  p.shear_springs = engine.ShearSprings();
  return p;
}

}  // namespace triaxcal::kernel
