// The bytes a rank sends for a run it made (calibrate/distributed/result_codec.h): decoded, they
// must give every output the run gives, bit for bit. Checked on a real run's result, whose
// summary.json and curve.csv cover the fields the outputs read, and on a packing with springs.
#include "calibrate/distributed/result_codec.h"

#include <catch2/catch.hpp>
#include <cstring>
#include <stdexcept>

#include "calibrate/distributed/byte_archive.h"
#include "calibrate/output/run_outputs.h"
#include "tests/kernel/test_helpers.h"

using namespace triaxcal;
using namespace triaxcal::calibrate;

namespace {

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

TEST_CASE("A decoded run result writes the run's very summary and curve",
          "[calibrate][distributed]") {
  const kernel::TriaxialOptions o = kernel::testing::SmallCompletingTest(0.01);
  const kernel::TriaxialResult made = kernel::RunTriaxialTest(o);
  REQUIRE(made.status == kernel::TriaxialStatus::kCompleted);
  REQUIRE(made.curve.size() > 3);

  const std::string bytes = distributed::EncodeResult(made);
  const kernel::TriaxialResult copy = distributed::DecodeResult(bytes);
  CHECK(SummaryJson(copy, kernel::Drainage::kDrained, o.confining_stress).dump() ==
        SummaryJson(made, kernel::Drainage::kDrained, o.confining_stress).dump());
  CHECK(CurveCsv(copy.curve) == CurveCsv(made.curve));
  // Bits, not only the printed digits.
  CHECK(SameBits(copy.curve.back().deviator, made.curve.back().deviator));
  CHECK(SameBits(copy.structure.fabric[8], made.structure.fabric[8]));
  CHECK(copy.warnings == made.warnings);
  CHECK(distributed::EncodeResult(copy) == bytes);

  SECTION("bytes cut short or left over are refused") {
    CHECK_THROWS_AS(distributed::DecodeResult(bytes.substr(0, bytes.size() - 1)),
                    std::runtime_error);
    CHECK_THROWS_AS(distributed::DecodeResult(bytes + "x"), std::runtime_error);
  }
}

TEST_CASE("A decoded packing keeps its spheres and shear springs bit for bit",
          "[calibrate][distributed]") {
  kernel::Packing p;
  p.positions = {{1e-3, 2e-3, 3e-3}, {0.1 / 3.0, -4e-3, 5e-3}};
  p.radii = {0.85e-3, 1.41e-3};
  p.cylinder_radius = 19.55e-3;
  p.bottom_z = -1e-9;
  p.top_z = 80e-3;
  p.method = "compaction";
  p.generation_friction = 0.123456789;
  p.porosity = 0.4;
  p.generation_steps = 12345;
  p.shear_springs = {{0, 1, {1e-3, -2e-3, 3e-3}, {4e-9, 0.0, -5e-9}}};
  const kernel::Packing copy = distributed::DecodePacking(distributed::EncodePacking(p));
  REQUIRE(copy.positions.size() == 2);
  CHECK(SameBits(copy.positions[1].x, p.positions[1].x));
  CHECK(copy.radii == p.radii);
  CHECK(copy.method == p.method);
  CHECK(SameBits(copy.generation_friction, p.generation_friction));
  CHECK(copy.generation_steps == p.generation_steps);
  REQUIRE(copy.shear_springs.size() == 1);
  CHECK(copy.shear_springs[0].second == 1);
  CHECK(SameBits(copy.shear_springs[0].rolling_moment.z, p.shear_springs[0].rolling_moment.z));
}

TEST_CASE("Byte archives carry strings, vectors and numbers in order", "[calibrate][distributed]") {
  distributed::ByteWriter w;
  const std::vector<std::string> words = {"", "a,b", std::string("\0z", 2)};
  w(std::int64_t{-7}, words, 0.1, std::vector<bool>{true, false, true});
  const std::string bytes = w.Take();
  std::int64_t n = 0;
  std::vector<std::string> read_words;
  double x = 0.0;
  std::vector<bool> flags;
  distributed::ByteReader r(bytes);
  r(n, read_words, x, flags);
  r.ExpectEnd();
  CHECK(n == -7);
  CHECK(read_words == words);
  CHECK(SameBits(x, 0.1));
  CHECK(flags == std::vector<bool>{true, false, true});
}
