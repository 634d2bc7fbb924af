// Tests of calibrate/commands/arguments: options as "--name value" and "--name=value", the
// options every long-running command shares, and errors that name the command and option.
#include "calibrate/commands/arguments.h"

#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

TEST_CASE("arguments: --out DIR and --out=DIR alike, --threads checked, positionals kept",
          "[calibrate][arguments]") {
  ArgumentReader reader("run", {"job.json", "--out=results/a", "--threads", "2", "--quiet"});
  std::string out, positional;
  int threads = 0;
  bool quiet = false;
  REQUIRE(reader.Positional(&positional));
  CHECK(positional == "job.json");
  while (reader.More()) REQUIRE(reader.OutThreadsQuiet(&out, &threads, &quiet));
  CHECK(out == "results/a");
  CHECK(threads == 2);
  CHECK(quiet);

  // "--threads=0" is checked like "--threads 0"; "--outdir" is not "--out".
  ArgumentReader zero("sweep", {"--threads=0"});
  CHECK_THROWS_WITH(zero.OutThreadsQuiet(&out, &threads, &quiet),
                    "sweep --threads = 0: must be an integer in [1, 1024]");
  ArgumentReader other("batch", {"--outdir", "x"});
  CHECK_FALSE(other.OutThreadsQuiet(&out, nullptr, &quiet));
  CHECK_THROWS_WITH(other.Unknown(), "batch: unknown argument '--outdir'");
  // Without a threads slot (batch) --threads is not one of them.
  ArgumentReader batch("batch", {"--threads", "2"});
  CHECK_FALSE(batch.OutThreadsQuiet(&out, nullptr, &quiet));
  ArgumentReader missing("run", {"--out"});
  CHECK_THROWS_WITH(missing.OutThreadsQuiet(&out, &threads, &quiet), "run --out: needs a value");
}

}  // namespace
}  // namespace triaxcal::calibrate
