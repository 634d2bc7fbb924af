// `triaxcal bench [--threads N] [--steps N] [--seed N] [--bonds] [--model linear|hertz]
//                 [--normal-exponent X] [--rolling-friction X] [--reference-loop] [--json]`:
// the kernel timed on the paper-size sample (kernel/bench/kernel_bench.h), or the plain reference
// loop (kernel/bench/reference_loop.h).
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "calibrate/commands/commands.h"
#include "kernel/bench/kernel_bench.h"
#include "kernel/bench/reference_loop.h"
#include "kernel/core/error.h"

namespace triaxcal::calibrate {

namespace {

// `--reference-loop`: the plain loop of kernel/bench/reference_loop.h on the same sample.
int PrintReferenceLoop(const kernel::KernelBenchOptions& options, bool json) {
  const kernel::ReferenceLoopResult r = kernel::RunReferenceLoop(options);
  if (json) {
    const nlohmann::json out = {{"loop", "reference"},
                                {"particles", r.particles},
                                {"threads", 1},
                                {"steps", r.steps},
                                {"listed_pairs", r.listed_pairs},
                                {"touching_per_particle", r.touching_per_particle},
                                {"touching_per_particle_end", r.touching_per_particle_end},
                                {"rebuilds", r.rebuilds},
                                {"wall_time_s", r.wall_time_s},
                                {"particle_steps_per_s", r.particle_steps_per_s},
                                {"top_platen_force_N", r.top_platen_force_n},
                                {"engine_top_platen_force_N", r.engine_top_platen_force_n}};
    std::printf("%s\n", out.dump(2).c_str());
  } else {
    std::printf("triaxcal bench --reference-loop: %ld particles, 1 thread, %ld steps\n",
                r.particles, r.steps);
    std::printf("  plain scalar loop, forces added straight into both particles, no bonds\n");
    std::printf(
        "  touching contacts per particle %.2f (end %.2f), listed pairs %ld, %ld rebuilds\n",
        r.touching_per_particle, r.touching_per_particle_end, r.listed_pairs, r.rebuilds);
    std::printf("  particle-steps per second: %.3e  (%.2f s wall)\n", r.particle_steps_per_s,
                r.wall_time_s);
    std::printf("  top platen force at the end: %.1f N (the engine from the same start: %.1f N)\n",
                r.top_platen_force_n, r.engine_top_platen_force_n);
  }
  return 0;
}

struct BenchArguments {
  kernel::KernelBenchOptions options;
  std::string model = "linear";
  bool bonds = false;
  bool json = false;
  bool reference_loop = false;
};

int Bench(const BenchArguments& arguments) {
  kernel::KernelBenchOptions options = arguments.options;
  const bool json = arguments.json;
  const bool reference_loop = arguments.reference_loop;
  if (arguments.bonds) options.bond_strength = 5e3;  // Table 2's printed strength: no breaks
  if (arguments.model != "linear" && arguments.model != "hertz") {
    throw ConfigError("--model " + arguments.model + ": must be linear or hertz");
  }
  options.model = arguments.model == "hertz" ? kernel::ContactModelKind::kHertz
                                             : kernel::ContactModelKind::kLinear;
  if (options.normal_exponent != kernel::kHertzExponent &&
      options.model != kernel::ContactModelKind::kHertz) {
    throw ConfigError("--normal-exponent " + FormatValue(options.normal_exponent) +
                      ": only the hertz law reads it (add --model hertz)");
  }
  if (!(options.rolling_friction >= 0.0)) {
    throw ConfigError("--rolling-friction " + FormatValue(options.rolling_friction) +
                      ": must be >= 0");
  }
  if (reference_loop &&
      (options.threads != 1 || options.bond_strength > 0.0 ||
       options.model != kernel::ContactModelKind::kLinear || options.rolling_friction > 0.0)) {
    throw ConfigError(
        "--reference-loop: the reference loop is single-threaded, unbonded and linear; "
        "leave out --threads, --bonds, --model and --rolling-friction");
  }
  if (reference_loop) return PrintReferenceLoop(options, json);
  const kernel::KernelBenchResult r = kernel::RunKernelBench(options);
  const kernel::StepTiming& t = r.timing;
  const double timed = t.neighbor_s + t.contact_s + t.integrate_s + t.other_s;
  auto share = [&](double s) { return timed > 0 ? 100.0 * s / timed : 0.0; };
  if (json) {
    nlohmann::json out = {
        {"particles", r.particles},
        {"model", options.model == kernel::ContactModelKind::kHertz ? "hertz" : "linear"},
        {"rolling_friction", options.rolling_friction},
        {"normal_exponent", options.normal_exponent},
        {"threads", r.threads},
        {"steps", r.steps},
        {"porosity", r.porosity},
        {"contacts_per_particle", r.contacts_per_particle},
        {"contacts_per_particle_end", r.contacts_per_particle_end},
        {"listed_pairs", r.listed_pairs},
        {"bonds_installed", r.bonds_installed},
        {"bonds_broken", r.bonds_broken},
        {"time_step_s", r.time_step_s},
        {"wall_time_s", r.wall_time_s},
        {"cpu_time_s", r.cpu_time_s},
        {"particle_steps_per_cpu_s", r.particles * static_cast<double>(r.steps) / r.cpu_time_s},
        {"particle_steps_per_s", r.particle_steps_per_s},
        {"generation_time_s", r.generation_time_s},
        {"rebuilds", t.rebuilds},
        {"time_split_pct",
         {{"neighbor_search", share(t.neighbor_s)},
          {"contact_forces", share(t.contact_s)},
          {"integration", share(t.integrate_s)},
          {"walls_other", share(t.other_s)}}}};
    std::printf("%s\n", out.dump(2).c_str());
  } else {
    std::printf(
        "triaxcal bench: %ld particles, %d thread(s), %ld steps, %s law (exponent %g), rolling "
        "friction %g\n",
        r.particles, r.threads, r.steps,
        options.model == kernel::ContactModelKind::kHertz ? "hertz" : "linear",
        options.model == kernel::ContactModelKind::kHertz ? options.normal_exponent : 1.0,
        options.rolling_friction);
    std::printf("  porosity %.4f, contacts per particle %.2f (end %.2f), listed pairs %ld\n",
                r.porosity, r.contacts_per_particle, r.contacts_per_particle_end, r.listed_pairs);
    std::printf("  time step %.3e s, sample generation %.1f s\n", r.time_step_s,
                r.generation_time_s);
    if (r.bonds_installed > 0) {
      std::printf("  contact bonds: %ld installed, %ld broken in the timed steps\n",
                  r.bonds_installed, r.bonds_broken);
    }
    std::printf(
        "  particle-steps per second: %.3e  (%.2f s wall, %.2f s CPU for the timed steps)\n",
        r.particle_steps_per_s, r.wall_time_s, r.cpu_time_s);
    std::printf(
        "  time split: neighbour search %.1f %% (%ld rebuilds), contact forces %.1f %%,\n"
        "              integration %.1f %%, wall tallies %.1f %%\n",
        share(t.neighbor_s), t.rebuilds, share(t.contact_s), share(t.integrate_s),
        share(t.other_s));
  }
  return 0;
}

}  // namespace

CommandAction DeclareBenchCommand(CLI::App* app) {
  auto arguments = std::make_shared<BenchArguments>();
  kernel::KernelBenchOptions& options = arguments->options;
  DescribeCommand(app, "time the DEM kernel on the paper-size sample",
                  "triaxcal bench --threads 2 --steps 2000 --model hertz");
  app->add_option("--threads", options.threads, "threads, 1 to 1024 (default 1)")
      ->type_name("N")
      ->check(IntegerIn(1, 1024));
  app->add_option("--steps", options.steps,
                  "steps timed, 1 to 1000000000 (default " + std::to_string(options.steps) + ")")
      ->type_name("N")
      ->check(IntegerIn(1, 1000000000));
  app->add_option("--seed", options.sample.seed,
                  "the packing's seed, 0 to 1000000000 (default " +
                      std::to_string(options.sample.seed) + ")")
      ->type_name("N")
      ->check(IntegerIn(0, 1000000000));
  app->add_flag("--bonds", arguments->bonds, "contact bonds on every contact (5 kN, unbroken)");
  app->add_option("--model", arguments->model,
                  "contact law: linear (default) or hertz (Hertz-Mindlin)")
      ->type_name("M");
  app->add_option("--normal-exponent", options.normal_exponent,
                  "the hertz law's exponent alpha, Fn ~ delta^alpha, 1 to 3 (default 1.5: "
                  "Hertz-Mindlin; another value: its power-law form)")
      ->type_name("X")
      ->check(CLI::Range(kernel::kMinNormalExponent, kernel::kMaxNormalExponent));
  app->add_option("--rolling-friction", options.rolling_friction,
                  "rolling resistance mu_r, >= 0 (default 0)")
      ->type_name("X");
  app->add_flag("--reference-loop", arguments->reference_loop,
                "the plain scalar reference loop instead of the kernel");
  app->add_flag("--json", arguments->json, "one JSON object instead of the table");
  return [arguments] { return Bench(*arguments); };
}

}  // namespace triaxcal::calibrate
