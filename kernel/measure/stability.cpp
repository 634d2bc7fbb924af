#include "kernel/measure/stability.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

#include "kernel/contact/contact_geometry.h"
#include "kernel/core/error.h"
#include "kernel/core/rng.h"
#include "kernel/wall/wall_set.h"

namespace triaxcal::kernel {
namespace {

constexpr long kCheckEvery = 5;

Vec3 Segment(const Eigen::VectorXd& x, long at) { return {x[at], x[at + 1], x[at + 2]}; }

void AddTo(Eigen::VectorXd* y, long at, const Vec3& v) {
  (*y)[at] += v.x;
  (*y)[at + 1] += v.y;
  (*y)[at + 2] += v.z;
}

// The largest eigenvalue of the k x k Lanczos tridiagonal matrix and the last component of its
// eigenvector (which, times the next off-diagonal, is the Ritz pair's residual).
struct TopRitz {
  double value, last_component;
};

TopRitz TopRitzPair(const std::vector<double>& alpha, const std::vector<double>& beta) {
  const long k = static_cast<long>(alpha.size());
  Eigen::VectorXd diagonal = Eigen::Map<const Eigen::VectorXd>(alpha.data(), k);
  Eigen::VectorXd sub = Eigen::Map<const Eigen::VectorXd>(beta.data(), k - 1);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver;
  solver.computeFromTridiagonal(diagonal, sub, Eigen::ComputeEigenvectors);
  // Eigenvalues come in increasing order.
  return {solver.eigenvalues()[k - 1], solver.eigenvectors()(k - 1, k - 1)};
}

// A contact's springs as the network sees them, at overlap `overlap` (m) and effective radius
// R* (m): kn and ks, N/m (Hertz-Mindlin: its tangent normal stiffness 3/2 (4/3 E*) a and its
// shear stiffness 8 G* a, a = sqrt(R* |overlap|)), and the rolling spring k_r = f ks R*^2,
// N m / rad (rolling_models.h; 0 for a law without rolling friction, whose spring never holds a
// moment).
struct SpringStiffness {
  double kn, ks, kr;
};
SpringStiffness SpringsOf(const LinearContactParams& law, double overlap, double effective_radius) {
  SpringStiffness k{law.normal_stiffness, law.shear_stiffness, 0.0};
  if (law.hertz()) {
    const double a = law.StiffnessScale(overlap, effective_radius);
    k.kn = law.TangentOverSecant() * law.Coefficients().normal * a;
    k.ks = law.Coefficients().shear * a;
  }
  if (law.rolling_friction > 0.0) {
    k.kr = law.rolling_stiffness_factor * k.ks * effective_radius * effective_radius;
  }
  return k;
}

}  // namespace

NetworkStiffness::NetworkStiffness(const Engine& engine) {
  const Particles& p = engine.particles();
  const std::size_t n = p.size();
  inv_sqrt_mass_.resize(n);
  inv_sqrt_inertia_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    inv_sqrt_mass_[i] = std::sqrt(p.inv_mass[i]);
    inv_sqrt_inertia_[i] = std::sqrt(p.inv_inertia[i]);
  }
  const LinearContactParams& law = engine.contact_model().linear;
  const ContactList& list = engine.contacts();
  // Springs are the contacts as the positions are now (touching, or bonded), not the last force
  // pass's flags: so a freshly built engine can be measured (after RefreshContactList()).
  for (std::size_t k = 0; k < list.size(); ++k) {
    const std::int32_t i = list.first[k], j = list.second[k];
    const Vec3 d = p.position[j] - p.position[i];
    const CentreDistance c = CentreDistanceOf(d);
    const ContactGeometry g = SphereSphereGeometry(d, p.radius[i], p.radius[j], c);
    if (!(c.distance > 0.0) || (!Touching(g.overlap) && !list.bonded[k])) continue;
    const SpringStiffness ks = SpringsOf(
        law, g.overlap, LinearRollingResistance::EffectiveRadius(p.radius[i], p.radius[j]));
    springs_.push_back({i, j, g.normal, g.arm_first, g.arm_second, ks.kn, ks.ks, ks.kr});
    NoteDamping(law, ks.kn, ks.ks, 1.0 / (p.inv_mass[i] + p.inv_mass[j]));
  }
  const WallSet& walls = engine.walls();
  for (int w = 0; w < walls.count(); ++w) {
    const LinearContactParams& wall_law = walls.contact(w);
    for (std::size_t i = 0; i < n; ++i) {
      const WallContactGeometry g = walls.Probe(w, p.position[i], p.radius[i]);
      if (!g.in_reach || !Touching(g.overlap)) continue;
      const SpringStiffness k = SpringsOf(wall_law, g.overlap, p.radius[i]);
      springs_.push_back(
          {static_cast<std::int32_t>(i), -1, g.normal, g.arm_first, 0.0, k.kn, k.ks, k.kr});
      NoteDamping(wall_law, k.kn, k.ks, 1.0 / p.inv_mass[i]);
    }
  }
}

void NetworkStiffness::NoteDamping(const LinearContactParams& law, double kn, double ks,
                                   double effective_mass) {
  // The engine's dashpots (kernel/contact/damping_models.h): c = 2 zeta sqrt(m* k), over k.
  damping_time_ =
      std::max({damping_time_, 2.0 * law.normal_damping_ratio * std::sqrt(effective_mass / kn),
                2.0 * law.shear_damping_ratio * std::sqrt(effective_mass / ks)});
}

// For a spring between i and j (n from i towards j, arms a_i and a_j to the contact point), the
// relative displacement of j's surface against i's there is
//   delta = (u_j - u_i) - (a_i theta_i + a_j theta_j) x n
// (the engine's relative velocity, integrated), the force on i is f = kn (n.delta) n + ks
// (delta - (n.delta) n), on j -f, and each torque is the arm cross the force; as the gradient of
// the energy delta.f / 2: K q gives -f on u_i, +f on u_j, -a_i n x f on theta_i and -a_j n x f
// on theta_j. A rolling spring k_r adds the energy k_r |r|^2 / 2 of the relative rotation
// r = theta_j - theta_i in the tangent plane: -k_r r on theta_i, +k_r r on theta_j. A wall is a
// j that does not move.
void NetworkStiffness::Apply(const Eigen::VectorXd& x, Eigen::VectorXd* y) const {
  y->setZero(x.size());
  for (const Spring& s : springs_) {
    const long bi = 6L * s.i;
    const Vec3 ui = Segment(x, bi) * inv_sqrt_mass_[s.i];
    const Vec3 ti = Segment(x, bi + 3) * inv_sqrt_inertia_[s.i];
    Vec3 du = -ui;
    Vec3 turn = ti * s.arm_i;
    if (s.j >= 0) {
      const long bj = 6L * s.j;
      du += Segment(x, bj) * inv_sqrt_mass_[s.j];
      turn += Segment(x, bj + 3) * (inv_sqrt_inertia_[s.j] * s.arm_j);
    }
    const Vec3 delta = du - Cross(turn, s.normal);
    const double dn = Dot(delta, s.normal);
    const Vec3 f = s.normal * (s.kn * dn) + (delta - s.normal * dn) * s.ks;
    const Vec3 nxf = Cross(s.normal, f);
    AddTo(y, bi, f * -inv_sqrt_mass_[s.i]);
    AddTo(y, bi + 3, nxf * (-s.arm_i * inv_sqrt_inertia_[s.i]));
    Vec3 moment;  // the rolling spring's on j, N m (its opposite on i)
    if (s.kr > 0.0) {
      Vec3 relative = -ti;
      if (s.j >= 0) relative += Segment(x, 6L * s.j + 3) * inv_sqrt_inertia_[s.j];
      moment = TangentialPart(relative, s.normal) * s.kr;
      AddTo(y, bi + 3, moment * -inv_sqrt_inertia_[s.i]);
    }
    if (s.j >= 0) {
      const long bj = 6L * s.j;
      AddTo(y, bj, f * inv_sqrt_mass_[s.j]);
      AddTo(y, bj + 3, nxf * (-s.arm_j * inv_sqrt_inertia_[s.j]));
      if (s.kr > 0.0) AddTo(y, bj + 3, moment * inv_sqrt_inertia_[s.j]);
    }
  }
}

double NetworkStiffness::GershgorinBound() const {
  // Per spring and end: the diagonal block's top eigenvalue (normal kn / m, across the normal
  // ks (1 / m + a^2 / I): the spring's translation and rotation rows of B^T D B, B the
  // displacement map of Apply; a rolling spring adds k_r / I to the rotation's diagonal, and the
  // trace, ks (1 / m + a^2 / I) + k_r / I, bounds that 2 x 2 block's top eigenvalue), then each
  // particle's block row sum. The coupling bound sqrt(w_i w_j) holds for any positive
  // semidefinite spring, the rolling one included.
  auto one_end = [](const Spring& s, double inv_sqrt_mass, double inv_sqrt_inertia, double arm) {
    const double inv_m = inv_sqrt_mass * inv_sqrt_mass;
    const double turn = arm * inv_sqrt_inertia;
    return std::max(s.kn * inv_m,
                    s.ks * (inv_m + turn * turn) + s.kr * inv_sqrt_inertia * inv_sqrt_inertia);
  };
  std::vector<double> row(inv_sqrt_mass_.size(), 0.0);
  for (const Spring& s : springs_) {
    const double wi = one_end(s, inv_sqrt_mass_[s.i], inv_sqrt_inertia_[s.i], s.arm_i);
    if (s.j < 0) {
      row[s.i] += wi;
      continue;
    }
    const double wj = one_end(s, inv_sqrt_mass_[s.j], inv_sqrt_inertia_[s.j], s.arm_j);
    const double coupling = std::sqrt(wi * wj);
    row[s.i] += wi + coupling;
    row[s.j] += wj + coupling;
  }
  double bound = 0.0;
  for (double r : row) bound = std::max(bound, r);
  return bound;
}

NetworkStability NetworkStabilityLimit(const Engine& engine, int max_iterations,
                                       double relative_tolerance) {
  const NetworkStiffness a(engine);
  NetworkStability out;
  out.springs = a.springs();
  out.limit_s = out.undamped_limit_s = std::numeric_limits<double>::infinity();
  const long n = a.dimension();
  if (a.springs() == 0 || n == 0) return out;
  out.omega_bound_rad_s = std::sqrt(a.GershgorinBound());

  // A fixed pseudo-random start: it has a component along every mode (with probability one),
  // and the same state always gives the same answer.
  Rng rng(20261218);
  Eigen::VectorXd v(n), v_previous = Eigen::VectorXd::Zero(n), w(n);
  for (long k = 0; k < n; ++k) v[k] = rng.Uniform(-1.0, 1.0);
  v /= v.norm();

  // Plain Lanczos, no reorthogonalisation: lost orthogonality makes copies of converged Ritz
  // values, which does not disturb the largest one.
  std::vector<double> alpha, beta;
  double beta_last = 0.0;
  TopRitz top{0.0, 1.0};
  const long limit = std::min<long>(max_iterations, n);
  for (long k = 0; k < limit; ++k) {
    a.Apply(v, &w);
    const double alpha_k = w.dot(v);
    w -= alpha_k * v + beta_last * v_previous;
    alpha.push_back(alpha_k);
    beta_last = w.norm();
    out.iterations = static_cast<int>(k + 1);
    // The small eigenproblem costs O(k^3): solved every kCheckEvery iterations, at the end and
    // when the Krylov space is exhausted (beta 0: the Ritz values are then exact).
    const bool last = k + 1 == limit || beta_last == 0.0;
    if (last || (k + 1) % kCheckEvery == 0) {
      top = TopRitzPair(alpha, beta);
      out.residual = beta_last * std::fabs(top.last_component);
      if (last || out.residual <= relative_tolerance * top.value) break;
    }
    beta.push_back(beta_last);
    v_previous = v;
    v = w / beta_last;
  }
  out.omega_max_rad_s = std::sqrt(std::max(top.value, 0.0));
  if (out.omega_max_rad_s > 0.0) {
    out.undamped_limit_s = 2.0 / out.omega_max_rad_s;
    // Damping (the file comment): local damping first raises the frequency, then the dashpots
    // damp what it leaves.
    const double omega = out.omega_max_rad_s * std::sqrt(1.0 + engine.options().local_damping);
    const double zeta = 0.5 * a.damping_time() * omega;
    out.limit_s = 2.0 * (std::sqrt(1.0 + zeta * zeta) - zeta) / omega;
  }
  return out;
}

std::string UnstableStepMessage(const Engine& engine, const NetworkStability& network,
                                const std::string& stage) {
  const double dt = engine.time_step();
  const double accepted = AcceptedStepLimit(network);
  if (dt <= accepted) return "";
  const EngineOptions& options = engine.options();
  const std::string setting =
      options.time_step > 0.0
          ? "engine.time_step (now " + FormatValue(options.time_step) + " s; at most " +
                FormatValue(accepted) + " s for these contacts)"
          : "engine.time_step_safety (now " + FormatValue(options.time_step_safety) +
                "; at most about " + FormatValue(options.time_step_safety * accepted / dt) +
                " for these contacts; default 0.2)";
  return "time step " + FormatValue(dt) + " s above the stability limit " +
         FormatValue(network.limit_s) + " s (2 / omega_max of the contact network, " +
         std::to_string(network.springs) + " contact springs) x the margin " +
         FormatValue(kStabilityMargin) + " = " + FormatValue(accepted) + " s during " + stage +
         ": lower " + setting;
}

}  // namespace triaxcal::kernel
