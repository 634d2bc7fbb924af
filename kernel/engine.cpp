#include "kernel/engine.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <numeric>
#include <thread>
#include <utility>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

#include "kernel/contact/undamped_pair_kernel.h"
#include "kernel/core/error.h"
#include "kernel/state/leapfrog_update.h"

namespace triaxcal::kernel {
namespace {

void ValidateLinear(const std::string& prefix, const LinearContactParams& p) {
  RequirePositive(prefix + "normal_stiffness", p.normal_stiffness);
  RequirePositive(prefix + "shear_stiffness", p.shear_stiffness);
  RequireNonNegative(prefix + "friction", p.friction);
  RequireInHalfOpenRange(prefix + "normal_damping_ratio", p.normal_damping_ratio, 0.0, 1.0);
  RequireInHalfOpenRange(prefix + "shear_damping_ratio", p.shear_damping_ratio, 0.0, 1.0);
  RequireNonNegative(prefix + "rolling_friction", p.rolling_friction);
  RequirePositive(prefix + "rolling_stiffness_factor", p.rolling_stiffness_factor);
  if (p.hertz()) {
    RequirePositive(prefix + "shear_modulus", p.shear_modulus);
    RequireInHalfOpenRange(prefix + "poisson_ratio", p.poisson_ratio, 0.0, 0.5);
    RequireInRange(prefix + "normal_exponent", p.normal_exponent, kMinNormalExponent,
                   kMaxNormalExponent);
  }
}

}  // namespace

void EngineOptions::Validate() const {
  RequireInRange("engine.time_step_safety", time_step_safety, 1e-6, 1.0);
  RequireNonNegative("engine.time_step", time_step);
  RequirePositive("engine.skin", skin);
  RequireInHalfOpenRange("engine.local_damping", local_damping, 0.0, 1.0);
  RequireInRange("engine.threads", threads, 0, 1024);
}

void ContactModel::Validate() const {
  ValidateLinear("contact.", linear);
  RequireNonNegative("contact.bond_tensile_strength", bond.tensile);
  RequireNonNegative("contact.bond_shear_strength", bond.shear);
}

Engine::Engine(const EngineOptions& options, const ContactModel& model)
    : options_(options), model_(model) {
  options_.Validate();
  model_.Validate();
  threads_ = options_.threads > 0 ? options_.threads : omp_get_max_threads();
  thread_shares_.assign(threads_, 1.0);
  thread_busy_.resize(threads_);
  pass1_done_ = std::make_unique<PassDone[]>(threads_);
}

void Engine::set_contact_model(const ContactModel& model) {
  model.Validate();
  model_ = model;
}

void Engine::set_local_damping(double alpha) {
  RequireInHalfOpenRange("engine.local_damping", alpha, 0.0, 1.0);
  options_.local_damping = alpha;
}

std::int32_t Engine::AddParticle(const Vec3& position, double radius, double density) {
  RequirePositive("particle.radius", radius);
  RequirePositive("particle.density", density);
  const auto id = static_cast<std::int32_t>(particles_.size());
  particles_.Add(position, radius, density, id);
  packed_current_ = false;
  for (auto& h : wall_history_) h.emplace_back();
  rebuild_requested_ = true;
  return id;
}

int Engine::AddPlane(const PlaneWall& wall) {
  TRIAXCAL_CHECK(wall_count() < kMaxWalls);
  TRIAXCAL_CHECK(walls_.cylinders.empty());  // planes are numbered first
  ValidateLinear("wall." + wall.name + ".", wall.contact);
  PlaneWall w = wall;
  w.SetNormal(w.normal);
  walls_.planes.push_back(w);
  wall_history_.emplace_back(particles_.size());
  rebuild_requested_ = true;
  return static_cast<int>(walls_.planes.size()) - 1;
}

int Engine::AddCylinder(const CylinderWall& wall) {
  TRIAXCAL_CHECK(wall_count() < kMaxWalls);
  ValidateLinear("wall." + wall.name + ".", wall.contact);
  RequirePositive("wall." + wall.name + ".radius", wall.radius);
  walls_.cylinders.push_back(wall);
  wall_history_.emplace_back(particles_.size());
  rebuild_requested_ = true;
  return static_cast<int>(walls_.cylinders.size()) - 1;
}

std::int32_t Engine::IndexOfId(std::int32_t id) const {
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    if (particles_.id[i] == id) return static_cast<std::int32_t>(i);
  }
  return -1;
}

double Engine::CriticalTimeStep() const {
  // One contact, the other end held (a wall, or a much heavier neighbour), on a sphere of mass m,
  // inertia I and radius r, with the contact point at r from its centre:
  // - normal: m u'' = -kn u, so omega^2 = kn / m;
  // - tangential: the spring stretches by delta = u + r theta (translation u of the centre across
  //   the normal, rotation theta about the axis normal to both), so m u'' = -ks delta and
  //   I theta'' = -r ks delta give delta'' = -ks (1 / m + r^2 / I) delta:
  //   omega^2 = ks (1 + m r^2 / I) / m = 3.5 ks / m for a solid sphere (I = 0.4 m r^2). (With
  //   the centre held by other contacts, rotation alone gives ks r^2 / I = 2.5 ks / m, slower
  //   than the free sphere's coupled mode.) The other combination, rolling (delta = 0), has no
  //   stiffness.
  // So the tangential mode is the faster one whenever kn / ks < 1 + m r^2 / I = 3.5, as with
  // the paper's kn / ks = 1.33 (omega 1.62 times the normal one). The contact point is a little
  // nearer the centre (r - overlap / 2), which only lowers the frequency: r bounds it. Both the
  // particle law and every wall's law count; a wall does not move, so for it the model is exact
  // (tests/kernel/engine_physics_test.cpp steps a sphere on a plane either side of 2 / omega).
  // A pair of free spheres vibrates sqrt(2) times faster and a particle with several contacts
  // faster still: the safety factor and the contact network's limit (kernel/measure/stability.h)
  // are for those.
  //
  // A rolling spring (rolling friction above 0) adds k_r = f ks R^2 against the rotation
  // alone: the tangential pair of modes then has the stiffness matrix (per unit mass and
  // inertia) [[ks / m, ks r / sqrt(m I)], [ks r / sqrt(m I), (ks r^2 + k_r) / I]], whose larger
  // eigenvalue lies below its trace, ks (1 + m r^2 / I) / m + k_r / I: the bound taken, exact
  // for k_r = 0. R = r1 r2 / (r1 + r2) is below r r_max / (r + r_max) for a particle pair (r_max
  // the largest radius) and r for a wall.
  //
  // A Hertz-Mindlin law's stiffnesses grow with the contact radius a = sqrt(R* delta): its
  // tangent normal stiffness dFn / ddelta = 3/2 (4/3 E*) a and its shear stiffness 8 G* a (the
  // power-law form: alpha (4/3 E*) s and 8 G* s, s its StiffnessScale) are
  // taken at the largest overlap the particles have now (LargestOverlap), and at least at
  // kHertzReferenceOverlap of the radius (an engine without contacts yet has no overlap to go
  // by; the protocols' network checks, kernel/measure/stability.h, see the overlaps as they
  // grow).
  struct Law {
    const LinearContactParams* params;
    bool wall;
  };
  std::vector<Law> laws = {{&model_.linear, false}};
  for (int w = 0; w < wall_count(); ++w) laws.push_back({&WallParams(w), true});
  double r_max = 0.0;
  for (const double r : particles_.radius) r_max = std::max(r_max, r);
  const bool any_hertz =
      std::any_of(laws.begin(), laws.end(), [](const Law& law) { return law.params->hertz(); });
  const double overlap = any_hertz ? LargestOverlap() : 0.0;
  // sqrt(m / k) = 1 / omega, as sqrt(m_min / k_max) was written before rotation counted: where
  // the normal mode is the faster one the step keeps its bits.
  double critical = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    const double m = particles_.mass(i), r = particles_.radius[i];
    const double rotation_factor = 1.0 + m * r * r * particles_.inv_inertia[i];
    for (const Law& law : laws) {
      const LinearContactParams& c = *law.params;
      const double radius = law.wall ? r : r * r_max / (r + r_max);  // R* at most
      double normal = c.normal_stiffness, shear = c.shear_stiffness;
      if (c.hertz()) {
        const StiffnessCoefficients k = c.Coefficients();
        const double a = c.StiffnessScale(std::max(kHertzReferenceOverlap * r, overlap), radius);
        normal = c.TangentOverSecant() * k.normal * a;
        shear = k.shear * a;
      }
      double tangential = rotation_factor * shear;
      if (c.rolling_friction > 0.0) {
        const double rolling = c.rolling_stiffness_factor * shear * radius * radius;
        tangential += m * rolling * particles_.inv_inertia[i];
      }
      const double k = std::max(normal, tangential);
      critical = std::min(critical, std::sqrt(m / k));
    }
  }
  return critical;
}

double Engine::LargestOverlap() const {
  const Particles& p = particles_;
  double largest = 0.0;
  if (list_valid_) {
    for (std::size_t k = 0; k < contacts_.size(); ++k) {
      const std::int32_t i = contacts_.first[k], j = contacts_.second[k];
      const double gap = Norm(p.position[j] - p.position[i]) - p.radius[i] - p.radius[j];
      largest = std::max(largest, -gap);
    }
  }
  for (int w = 0; w < wall_count(); ++w) {
    for (std::size_t i = 0; i < p.size(); ++i) {
      const WallContactGeometry g = walls_.Probe(w, p.position[i], p.radius[i]);
      if (g.in_reach) largest = std::max(largest, g.overlap);
    }
  }
  return largest;
}

void Engine::SetTimeStep(double dt) {
  const double critical = CriticalTimeStep();
  if (!(dt > 0.0 && dt <= critical)) {
    throw ConfigError("engine.time_step = " + FormatValue(dt) + " s: must be in (0, " +
                      FormatValue(critical) +
                      "] (critical step 1 / omega of one contact, rotation included)");
  }
  time_step_ = dt;
}

void Engine::ResetTimeStep() {
  if (options_.time_step > 0.0) {
    SetTimeStep(options_.time_step);
  } else {
    time_step_ = options_.time_step_safety * CriticalTimeStep();
  }
}

void Engine::ScaleRadii(double factor) {
  RequirePositive("radius scale factor", factor);
  double growth = 0.0;
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    const double r = particles_.radius[i];
    growth = std::max(growth, r * factor - r);
    particles_.SetRadius(i, r * factor);
  }
  radius_growth_ += growth;
  packed_current_ = false;
}

bool Engine::PackedRowsMatchParticles() const {
  if (packed_particles_.size() != particles_.size()) return false;
  const Particles& p = particles_;
  const auto same = [](const double* row, const Vec3& v) {  // bit for bit, -0.0 and NaN too
    return std::memcmp(row, &v.x, 3 * sizeof(double)) == 0;
  };
  for (std::size_t i = 0; i < p.size(); ++i) {
    const PackedParticle& r = packed_particles_[i];
    if (!same(&r.x, p.position[i]) || !same(&r.vx, p.velocity[i]) ||
        !same(&r.wx, p.angular_velocity[i]) ||
        std::memcmp(&r.radius, &p.radius[i], sizeof(double)) != 0) {
      return false;
    }
  }
  return true;
}

bool Engine::NeedsRebuild() const {
  if (rebuild_requested_ || !list_valid_) return true;
  const double reach = max_displacement_ + radius_growth_;
  if (2.0 * reach > options_.skin) return true;
  for (int w = 0; w < wall_count(); ++w) {
    if (reach + std::fabs(walls_.Position(w) - wall_ref_[w]) > options_.skin) return true;
  }
  return false;
}

void Engine::BalanceThreads() {
  const long n = static_cast<long>(particles_.size());
  // Measured with the ranges in use: each thread's speed over the steps since the last
  // rebuild, particles a second of its busy time. None when a thread did no work (a team
  // smaller than asked for, or no step since).
  const std::size_t team = thread_busy_.size();
  bool measured = !shares_fixed_ && team > 1 && ranges_.start.size() == team + 1;
  std::vector<double> rate(team, 0.0);
  double total_rate = 0.0;
  for (std::size_t t = 0; measured && t < team; ++t) {
    measured = thread_busy_[t].seconds > 0.0;
    if (!measured) break;
    rate[t] =
        static_cast<double>(ranges_.start[t + 1] - ranges_.start[t]) / thread_busy_[t].seconds;
    total_rate += rate[t];
  }
  if (measured && total_rate > 0.0) {
    // The shares move halfway to the measured speeds, which damps one interval's noise, and
    // never below half an equal share.
    const double old_total = std::accumulate(thread_shares_.begin(), thread_shares_.end(), 0.0);
    for (std::size_t t = 0; t < team; ++t) {
      const double target = std::max(rate[t] / total_rate, 0.5 / static_cast<double>(team));
      thread_shares_[t] = 0.5 * thread_shares_[t] / old_total + 0.5 * target;
    }
  }
  for (auto& b : thread_busy_) b.seconds = 0.0;
  ranges_ = ParticleRanges::Proportional(n, thread_shares_);
}

void Engine::SetThreadShares(const std::vector<double>& shares) {
  TRIAXCAL_CHECK(shares.size() == static_cast<std::size_t>(threads_));
  for (double s : shares) RequirePositive("thread share", s);
  thread_shares_ = shares;
  shares_fixed_ = true;  // in effect from the next rebuild, which it does not hasten
}

void Engine::Rebuild() {
  const double start = omp_get_wtime();
  BalanceThreads();
  const std::size_t n = particles_.size();
  double r_max = 0.0;
  for (std::size_t i = 0; i < n; ++i) r_max = std::max(r_max, particles_.radius[i]);
  const double cell = 2.0 * r_max + options_.skin;
  grid_.Build(particles_, cell);

  std::vector<std::int32_t> new_index_of_old;
  if (options_.reorder_particles && n > 1) {
    // Cell order: the grid lists particles cell by cell, which is the new memory order.
    // One parallel region for every array, each thread its range of new indices (a region per
    // array cost a fork and a join each, ~3 us apiece on the loaded 2-core machine).
    const std::vector<std::int32_t>& order = grid_.items();
    new_index_of_old.resize(n);
    permute_scratch_.Resize(n);  // nothing to do in steady state
    history_scratch_.resize(wall_history_.size());
    for (auto& h : history_scratch_) h.resize(n);
    const long count = static_cast<long>(n);
#pragma omp parallel num_threads(threads_)
    {
      const int thread = omp_get_thread_num(), team = omp_get_num_threads();
      const long begin = ranges_.Begin(count, thread, team);
      const long end = ranges_.Begin(count, thread + 1, team);
      for (long k = begin; k < end; ++k) new_index_of_old[order[k]] = static_cast<std::int32_t>(k);
      particles_.GatherInto(order, begin, end, &permute_scratch_);
      for (std::size_t w = 0; w < wall_history_.size(); ++w) {
        GatherByOrder(order, wall_history_[w], &history_scratch_[w], begin, end);
      }
    }
    particles_.Swap(&permute_scratch_);
    for (std::size_t w = 0; w < wall_history_.size(); ++w) {
      wall_history_[w].swap(history_scratch_[w]);
    }
    packed_current_ = false;
    grid_.ApplyOrder();
  }
  RebuildContactList(particles_, grid_, options_.skin, new_index_of_old, threads_, &contacts_,
                     &contact_scratch_, simd_path_, ranges_);

  // Wall candidates: particles whose gap to the wall is below the skin. Others lose any history.
  // And the reference positions for the skin test. Each thread does the particles it moves
  // (ranges_), whose masks, histories and reference positions it reads every step: with
  // the references copied by one thread, the other's half stayed in the copier's cache and
  // every particle update read it from there (pass 2 of the second thread ~10 % slower).
  // Stores go through raw pointers: a byte store may alias anything, and through the members
  // GCC reloaded every vector's data after each.
  const int walls = wall_count();
  wall_mask_.resize(n);
  position_ref_.resize(n);
  const long count = static_cast<long>(n);
  long candidates[kMaxWalls] = {};
  const Vec3* __restrict position = particles_.position.data();
  const double* __restrict radius = particles_.radius.data();
  std::uint8_t* __restrict masks = wall_mask_.data();
  Vec3* __restrict reference = position_ref_.data();
  ContactHistory* histories[kMaxWalls];
  for (int w = 0; w < walls; ++w) histories[w] = wall_history_[w].data();
  const double skin = options_.skin;
#pragma omp parallel num_threads(threads_) reduction(+ : candidates[:kMaxWalls])
  {
    const int thread = omp_get_thread_num(), team = omp_get_num_threads();
    const long end = ranges_.Begin(count, thread + 1, team);
    for (long i = ranges_.Begin(count, thread, team); i < end; ++i) {
      std::uint8_t mask = 0;
      for (int w = 0; w < walls; ++w) {
        const WallContactGeometry g = walls_.Probe(w, position[i], radius[i]);
        if (g.overlap > -skin) {
          mask |= static_cast<std::uint8_t>(1u << w);
          ++candidates[w];
        } else {
          histories[w][i] = ContactHistory();
        }
      }
      masks[i] = mask;
      reference[i] = position[i];
    }
  }
  for (int w = 0; w < kMaxWalls; ++w) wall_candidates_[w] = static_cast<std::size_t>(candidates[w]);

  wall_ref_.resize(walls);
  for (int w = 0; w < walls; ++w) wall_ref_[w] = walls_.Position(w);
  max_displacement_ = 0.0;
  radius_growth_ = 0.0;
  rebuild_requested_ = false;
  list_valid_ = true;
  FindRangeHeads();
  ++timing_.rebuilds;
  timing_.neighbor_s += omp_get_wtime() - start;
}

long Engine::InstallBonds(double max_gap) {
  RequireNonNegative("bond gap", max_gap);
  if (NeedsRebuild()) Rebuild();
  long installed = 0;
  const Particles& p = particles_;
  for (std::size_t k = 0; k < contacts_.size(); ++k) {
    const std::int32_t i = contacts_.first[k], j = contacts_.second[k];
    const double gap = Norm(p.position[j] - p.position[i]) - p.radius[i] - p.radius[j];
    if (gap <= max_gap && !contacts_.bonded[k]) {
      contacts_.bonded[k] = 1;
      ++installed;
    }
  }
  bonds_remaining_ += installed;
  return installed;
}

std::vector<ShearSpring> Engine::ShearSprings() const {
  std::vector<ShearSpring> springs;
  const Particles& p = particles_;
  for (std::size_t k = 0; k < contacts_.size(); ++k) {
    if (!contacts_.active[k]) continue;
    const ContactHistory h = contacts_.history(k);
    springs.push_back(
        {p.id[contacts_.first[k]], p.id[contacts_.second[k]], h.shear_force, h.rolling_moment});
  }
  return springs;
}

void Engine::RestoreShearSprings(const std::vector<ShearSpring>& springs) {
  if (springs.empty()) return;
  if (NeedsRebuild()) Rebuild();
  // By (lower id, upper id): the spring as the lower-id particle feels it.
  std::map<std::pair<std::int32_t, std::int32_t>, ShearSpring> by_pair;
  for (const ShearSpring& s : springs) {
    if (s.first < s.second) {
      by_pair[{s.first, s.second}] = s;
    } else {
      by_pair[{s.second, s.first}] = {s.second, s.first, -s.force, -s.rolling_moment};
    }
  }
  const Particles& p = particles_;
  for (std::size_t k = 0; k < contacts_.size(); ++k) {
    const std::int32_t a = p.id[contacts_.first[k]], b = p.id[contacts_.second[k]];
    const auto found = by_pair.find({std::min(a, b), std::max(a, b)});
    if (found == by_pair.end()) continue;
    ContactHistory h = contacts_.history(k);
    const ShearSpring& spring = found->second;
    h.shear_force = a < b ? spring.force : -spring.force;
    h.rolling_moment = a < b ? spring.rolling_moment : -spring.rolling_moment;
    h.active = 1;
    contacts_.set_history(k, h);
  }
}

// Raw views of the particle arrays for the hot loops. Hoisting the pointers matters: the loops
// store single bytes (contact flags), which may alias anything, so without local copies the
// compiler reloads every std::vector's data pointer after each such store.
struct ParticleView {
  Vec3* __restrict position, * __restrict velocity, * __restrict angular_velocity;
  Vec3* __restrict force, * __restrict torque;
  const double* __restrict radius, * __restrict inv_mass, * __restrict inv_inertia;

  explicit ParticleView(Particles& p)
      : position(p.position.data()),
        velocity(p.velocity.data()),
        angular_velocity(p.angular_velocity.data()),
        force(p.force.data()),
        torque(p.torque.data()),
        radius(p.radius.data()),
        inv_mass(p.inv_mass.data()),
        inv_inertia(p.inv_inertia.data()) {}
};

// The views the sum of a particle's contributions reads (ContactList).
struct ContributionView {
  const Contribution* __restrict contribution;
  const std::int32_t* __restrict run_begin;

  explicit ContributionView(const ContactList& list)
      : contribution(list.contribution.data()), run_begin(list.run_begin.data()) {}
};

// f and t = the sum of particle i's contributions in their fixed order: the pairs where it is
// first, then those where it is second, each in list order, component by component; the
// records lie in that order (ContactList). The vector versions add the same numbers in the same
// order, four (AVX: a build for a CPU that has it) or two (SSE2: every x86-64) components to a
// register. Written for the build's own instruction set, not dispatched (simd_path.h): SSE2's
// three additions a record are about as fast as AVX's two, and inlined into the particle loop.
inline void SumContributions(const ContributionView& v, long i, Vec3* f, Vec3* t) {
  const Contribution* begin = v.contribution + v.run_begin[i];
  const Contribution* end = v.contribution + v.run_begin[i + 1];
#if defined(__AVX__)
  __m256d fxyz_tx = _mm256_setzero_pd();
  __m128d ty_tz = _mm_setzero_pd();
  for (const Contribution* c = begin; c < end; ++c) {
    fxyz_tx = _mm256_add_pd(fxyz_tx, _mm256_loadu_pd(&c->fx));
    ty_tz = _mm_add_pd(ty_tz, _mm_loadu_pd(&c->ty));
  }
  alignas(32) double sum[6];
  _mm256_store_pd(sum, fxyz_tx);
  _mm_store_pd(sum + 4, ty_tz);
  *f = Vec3(sum[0], sum[1], sum[2]);
  *t = Vec3(sum[3], sum[4], sum[5]);
#elif defined(__SSE2__)
  __m128d fx_fy = _mm_setzero_pd(), fz_tx = _mm_setzero_pd(), ty_tz = _mm_setzero_pd();
  for (const Contribution* c = begin; c < end; ++c) {
    fx_fy = _mm_add_pd(fx_fy, _mm_loadu_pd(&c->fx));
    fz_tx = _mm_add_pd(fz_tx, _mm_loadu_pd(&c->fz));
    ty_tz = _mm_add_pd(ty_tz, _mm_loadu_pd(&c->ty));
  }
  alignas(16) double sum[6];
  _mm_store_pd(sum, fx_fy);
  _mm_store_pd(sum + 2, fz_tx);
  _mm_store_pd(sum + 4, ty_tz);
  *f = Vec3(sum[0], sum[1], sum[2]);
  *t = Vec3(sum[3], sum[4], sum[5]);
#else
  *f = Vec3();
  *t = Vec3();
  for (const Contribution* c = begin; c < end; ++c) {
    *f += Vec3(c->fx, c->fy, c->fz);
    *t += Vec3(c->tx, c->ty, c->tz);
  }
#endif
}

void Engine::ComputePairForces() {
  const double dt = time_step_;
  const LinearContactParams params = model_.linear;
  const BondStrength bond = model_.bond;
  const ParticleView p(particles_);
  ContactList* list = &contacts_;
  const long pairs = static_cast<long>(contacts_.size());
  long broke_tensile = 0, broke_shear = 0;

  // firstprivate: each thread's own copies of the pointers, which no store can alias.
#pragma omp parallel for num_threads(threads_) schedule(static) \
    firstprivate(dt, params, bond, p, list) reduction(+ : broke_tensile, broke_shear)
  for (long k = 0; k < pairs; ++k) {
    const std::int32_t i = list->first[k], j = list->second[k];
    const Vec3 d = p.position[j] - p.position[i];
    const double ri = p.radius[i], rj = p.radius[j];
    ContactHistory h = list->history(k);
    if (CertainlyApart(SquaredNorm(d), ri + rj) && !h.bonded) {  // most listed pairs
      list->set_history(k, ContactHistory());
      list->set_force(k, Vec3(), Vec3(), Vec3());
      continue;
    }
    const ContactGeometry g = SphereSphereGeometry(d, ri, rj, CentreDistanceOf(d));
    const BodyMotion motion{p.velocity[j] - p.velocity[i], p.angular_velocity[i],
                            p.angular_velocity[j]};
    const double inv_mass_sum = p.inv_mass[i] + p.inv_mass[j];
    const double effective_radius = LinearRollingResistance::EffectiveRadius(ri, rj);
    const ContactForce c =
        LinearContact(g, motion, inv_mass_sum, effective_radius, params, bond, dt, &h);
    broke_tensile += c.event == ContactEvent::kBondBrokeInTension;
    broke_shear += c.event == ContactEvent::kBondBrokeInShear;
    list->set_history(k, h);
    list->set_force(k, c.force, c.torque_first, c.torque_second);
  }
  bond_breaks_.tensile += broke_tensile;
  bond_breaks_.shear += broke_shear;
  bonds_remaining_ -= broke_tensile + broke_shear;
}

// What every thread of pass 2 reads, set up before the parallel region: raw views, copied into
// each thread's own locals (firstprivate or by value), which no store can alias.
struct Engine::MotionPass {
  ParticleView p;
  ContributionView contributions;
  const std::uint8_t* mask;
  int walls;
  long n;
  MotionParams motion;
  MotionArrays arrays;
};

Engine::MotionPass Engine::PrepareMotionPass() {
  // The update writes the moved particles' rows for the next force pass as it goes, from the
  // values in its registers (a separate pack pass at the start of the force pass cost ~4 % of
  // a step, and at 2 threads a barrier).
  packed_particles_.resize(particles_.size());
  if (wall_contacts_.size() < 2 * static_cast<std::size_t>(threads_)) {
    wall_contacts_.resize(2 * threads_);
  }
  const ParticleView p(particles_);
  MotionParams motion;
  motion.dt = time_step_;
  motion.local_damping = options_.local_damping;
  motion.gravity = options_.gravity;
  const long n = static_cast<long>(particles_.size());
  return MotionPass{p,
                    ContributionView(contacts_),
                    wall_mask_.data(),
                    wall_count(),
                    n,
                    motion,
                    MotionArrays{p.force, p.torque, p.velocity, p.angular_velocity, p.position,
                                 position_ref_.data(), p.inv_mass, p.inv_inertia, p.radius,
                                 packed_particles_.data()}};
}

long Engine::PairSplit(int thread, int team) const {
  const long blocks = PairBlocks(contacts_);
  if (thread == 0) return 0;
  if (thread == team) return blocks;
  // The block of the first pair whose first particle is the thread's, or the next block: the
  // previous thread computes the pairs of all its own particles (and maybe a few of this
  // thread's first ones), so that it never waits for this thread (ForcesAndMotion).
  const long n = static_cast<long>(particles_.size());
  const long pair = contacts_.own_begin[ranges_.Begin(n, thread, team)];
  return std::min(blocks, (pair + kPairBlock - 1) / kPairBlock);
}

void Engine::FindRangeHeads() {
  // Thread t's head: its first particles up to the last that a pair of thread t - 1 reaches (as
  // its second particle), rounded up to a whole block. Only the head's records and rows are
  // shared with thread t - 1; the rest of the range can be summed and moved while thread t - 1
  // is still computing its pairs.
  const long n = static_cast<long>(particles_.size());
  head_end_.assign(threads_ + 1, 0);
  heads_fit_ = true;
  for (int t = 1; t < threads_; ++t) {
    const long begin = ranges_.Begin(n, t, threads_), end = ranges_.Begin(n, t + 1, threads_);
    const long k_end =
        std::min(PairSplit(t, threads_) * kPairBlock, static_cast<long>(contacts_.size()));
    long reach = begin;
    for (long k = PairSplit(t - 1, threads_) * kPairBlock; k < k_end; ++k) {
      reach = std::max(reach, static_cast<long>(contacts_.second[k]) + 1);
    }
    reach = std::min(n, (reach + kMoveBlock - 1) / kMoveBlock * kMoveBlock);
    // A range shorter than the reach: pairs of thread t - 1 reach thread t + 1's particles,
    // which would have to wait for it too. Then the passes keep a barrier between them.
    if (reach > end && t + 1 < threads_) heads_fit_ = false;
    head_end_[t] = std::min(reach, end);
  }
}

double Engine::MoveRange(const MotionPass& pass, long begin, long end, ThreadWallContacts* found) {
  const ParticleView& p = pass.p;
  const double dt = pass.motion.dt;
  for (int w = 0; w < pass.walls; ++w) {
    std::vector<WallContactForce>& list = found->of_wall[w];
    if (list.size() < wall_candidates_[w]) list.resize(wall_candidates_[w]);
    found->count[w] = 0;
  }
  // A particle's sum reads only the pair records and its own state, so a block can be moved as
  // soon as it is summed.
  double max_d2 = 0.0;
  for (long first = begin; first < end; first += kMoveBlock) {
    const long count = std::min(kMoveBlock, end - first);
    for (long i = first; i < first + count; ++i) {
      Vec3 f, t;
      SumContributions(pass.contributions, i, &f, &t);
      if (pass.mask[i]) {
        // Returned by value: taking the accumulators' addresses would force them to memory.
        const WallLoad wall = WallContacts(i, pass.walls, dt, found);
        f += wall.force;
        t += wall.torque;
      }
      p.force[i] = f;
      p.torque[i] = t;
    }
    max_d2 =
        std::max(max_d2, MoveParticleBlock(pass.arrays, pass.motion, first, count, simd_path_));
  }
  return max_d2;
}

double Engine::MoveShare(const MotionPass pass, int thread, int team, WallTally* tallies,
                         long wait_for, double* working) {
  // Each thread takes one contiguous range of whole blocks (the last may be partial), the same
  // particles whose rows it wrote in the last step and whose pairs it computed in the force pass
  // (ForcesAndMotion). The range's head (FindRangeHeads) comes last, once the previous thread
  // has its pairs done (its `pass1_done_` at `wait_for`; -1: no waiting, the caller had a
  // barrier); its wall contacts go to a list of their own, added first.
  const long begin = ranges_.Begin(pass.n, thread, team);
  const long end = ranges_.Begin(pass.n, thread + 1, team);
  const bool heads = wait_for >= 0 && thread > 0;  // waits only in a full team (ForcesAndMotion)
  const long head_end = heads ? head_end_[thread] : begin;
  const double start = omp_get_wtime();
  double max_d2 = MoveRange(pass, head_end, end, &wall_contacts_[2 * thread + 1]);
  double waited = 0.0;
  if (heads) {
    const double wait_from = omp_get_wtime();
    const std::atomic<long>& previous = pass1_done_[thread - 1].step;
    // Spin briefly (the wait is a few microseconds when every thread has a core), then yield:
    // with more threads than cores the thread waited for may need this core to finish.
    for (int spins = 0; previous.load(std::memory_order_acquire) != wait_for; ++spins) {
      if (spins < 1000) {
#if defined(__x86_64__) || defined(__i386__)
        _mm_pause();  // a spin-wait hint: lets the other hyperthread run, saves power
#endif
      } else {
        std::this_thread::yield();
      }
    }
    waited = omp_get_wtime() - wait_from;
  }
  max_d2 = std::max(max_d2, MoveRange(pass, begin, head_end, &wall_contacts_[2 * thread]));
  // The time this thread worked, for the balance: neither the wait above nor the wait for its
  // turn below is its work (counted, they made the balance give the waiting thread less and
  // less to do).
  if (working) *working = omp_get_wtime() - start - waited;
    // The wall tallies add every particle's wall contact in particle order. Each thread adds
    // those of its own range, in turn, to the running totals: the same sums in the same order as
    // one thread adding them all, but read where they were just written (one thread reading
    // them all made the other core's lines cross over every step: 2 threads ran ~20 % slower).
    // No barrier of its own: the end of the caller's parallel region has one.
#pragma omp for ordered schedule(static, 1) nowait
  for (int turn = 0; turn < team; ++turn) {
#pragma omp ordered
    AddToWallTallies(wall_contacts_[2 * turn], tallies);  // the head
    AddToWallTallies(wall_contacts_[2 * turn + 1], tallies);
  }
  return max_d2;
}

void Engine::FinishMotionPass(const WallTally* tallies, double max_d2) {
  for (int w = 0; w < wall_count(); ++w) walls_.tally(w) = tallies[w];
  max_displacement_ = std::sqrt(max_d2);
  packed_current_ = true;
}

void Engine::IntegrateParticles() {
  const MotionPass pass = PrepareMotionPass();
  WallTally tallies[kMaxWalls];
  double max_d2 = 0.0;
#pragma omp parallel num_threads(threads_) reduction(max : max_d2)
  max_d2 = std::max(
      max_d2, MoveShare(pass, omp_get_thread_num(), omp_get_num_threads(), tallies, -1, nullptr));
  FinishMotionPass(tallies, max_d2);
}

void Engine::ForcesAndMotion(double* forces_done) {
  const LinearContactParams& law = model_.linear;
  const BondStrength& bond = model_.bond;
  const double dt = time_step_;
  const bool any_bonded = bonds_remaining_ > 0;
  const bool rows_current = packed_current_;
  const MotionPass pass = PrepareMotionPass();  // sizes the rows the force pass reads
  PackedParticle* rows = packed_particles_.data();
  WallTally tallies[kMaxWalls];
  double max_d2 = 0.0;
  long broke_tensile = 0, broke_shear = 0;
  // One parallel region for both passes: a join and a fork between them cost ~2.9 us on this
  // 2-core machine, and the threads hand over with a flag (below), not even a barrier.
#pragma omp parallel num_threads(threads_) reduction(max : max_d2) \
    reduction(+ : broke_tensile, broke_shear)
  {
    const int thread = omp_get_thread_num(), team = omp_get_num_threads();
    const double busy_from = omp_get_wtime();
    // Each thread computes the pairs of the particles it moves: the only rows and records that
    // cross between the threads' caches are those of the pairs that join the two ranges (a
    // split by pair count alone put ~80 more particles' pairs on the other thread: ~250 more
    // crossing pairs, each a row read and a record written in the other's range).
    const BondBreaks broke = UndampedPairForcesShare(
        particles_, law, bond, dt, any_bonded, &contacts_, rows, rows_current, thread, team,
        PairSplit(thread, team), PairSplit(thread + 1, team), simd_path_);
    broke_tensile += broke.tensile;
    broke_shear += broke.shear;
    const double busy = omp_get_wtime() - busy_from;
    // Every record a particle sums is written before it sums them. Without a barrier when the
    // ranges' heads allow: each thread but the first starts with the particles beyond its head,
    // whose records and rows only it writes and reads, and waits for the previous thread's
    // pairs only before its head (a barrier waited for the slower thread and cost ~4 us on the
    // loaded host; the threads' passes differ by ~5 us, thread 0 slower in the first).
    const bool point_to_point = heads_fit_ && team == threads_;
    if (point_to_point) {
      pass1_done_[thread].step.store(step_count_, std::memory_order_release);
    } else {
#pragma omp barrier
    }
    if (thread == 0) *forces_done = omp_get_wtime();
    double moving = 0.0;
    max_d2 = std::max(
        max_d2, MoveShare(pass, thread, team, tallies, point_to_point ? step_count_ : -1, &moving));
    thread_busy_[thread].seconds += busy + moving;  // team <= threads_ (num_threads)
  }
  bond_breaks_.tensile += broke_tensile;
  bond_breaks_.shear += broke_shear;
  bonds_remaining_ -= broke_tensile + broke_shear;
  FinishMotionPass(tallies, max_d2);
}

Engine::WallLoad Engine::WallContacts(long i, int walls, double dt, ThreadWallContacts* found) {
  WallLoad load;
  const Particles& p = particles_;
  const Vec3 x = p.position[i], v = p.velocity[i], w = p.angular_velocity[i];
  const double radius = p.radius[i];
  for (int wall = 0; wall < walls; ++wall) {
    if (!(wall_mask_[i] & (1u << wall))) continue;
    const WallContactGeometry geo = walls_.Probe(wall, x, radius);
    ContactHistory& h = wall_history_[wall][i];
    if (!geo.in_reach || !Touching(geo.overlap)) {
      h = ContactHistory();
      continue;
    }
    const BodyMotion motion{geo.surface_velocity - v, w, Vec3()};
    const ContactForce c =
        LinearContact(geo, motion, p.inv_mass[i], radius, WallParams(wall), {}, dt, &h);
    if (h.active) {
      // Component by component: a whole-Vec3 copy went through the stack as three 8-byte
      // stores and a 16-byte reload, a failed store forward.
      WallContactForce& listed = found->of_wall[wall][found->count[wall]++];
      listed.force.x = c.force.x;
      listed.force.y = c.force.y;
      listed.force.z = c.force.z;
      listed.normal_spring = c.normal_spring;
      const LinearContactParams& law = WallParams(wall);
      listed.normal_stiffness = law.hertz() ? law.TangentOverSecant() * law.Coefficients().normal *
                                                  law.StiffnessScale(geo.overlap, radius)
                                            : law.normal_stiffness;
    }
    load.force += c.force;
    load.torque += c.torque_first;
  }
  return load;
}

void Engine::AddToWallTallies(const ThreadWallContacts& found, WallTally* tallies) const {
  for (int w = 0; w < wall_count(); ++w) {
    const WallContactForce* __restrict contact = found.of_wall[w].data();
    const std::size_t count = found.count[w];
    // The running sums in locals: added through `tallies`, which the compiler cannot tell from
    // the lists, every add went to memory and back, a store-to-load round trip on each chain
    // (~3.4 us a step for the bench's ~2,500 wall contacts). Same adds, same order.
    double fx = tallies[w].force.x, fy = tallies[w].force.y, fz = tallies[w].force.z;
    double normal = tallies[w].normal_force, stiffness = tallies[w].stiffness;
    for (std::size_t k = 0; k < count; ++k) {
      fx -= contact[k].force.x;
      fy -= contact[k].force.y;
      fz -= contact[k].force.z;
      normal += contact[k].normal_spring;
      stiffness += contact[k].normal_stiffness;
    }
    tallies[w].force = Vec3(fx, fy, fz);
    tallies[w].normal_force = normal;
    tallies[w].contacts += static_cast<int>(count);
    tallies[w].stiffness = stiffness;
  }
}

void Engine::MoveWalls() { walls_.Move(time_step_); }

void Engine::Step() {
  if (time_step_ <= 0.0) ResetTimeStep();
  if (NeedsRebuild()) Rebuild();
  const LinearContactParams& law = model_.linear;
  double t0 = omp_get_wtime(), t1;
  if (law.normal_damping_ratio == 0.0 && law.shear_damping_ratio == 0.0) {
    ForcesAndMotion(&t1);
  } else {
    ComputePairForces();
    t1 = omp_get_wtime();
    IntegrateParticles();
  }
  double t2 = omp_get_wtime();
  MoveWalls();
  double t3 = omp_get_wtime();
  timing_.contact_s += t1 - t0;
  timing_.integrate_s += t2 - t1;
  timing_.other_s += t3 - t2;
  time_ += time_step_;
  ++step_count_;
}

}  // namespace triaxcal::kernel
