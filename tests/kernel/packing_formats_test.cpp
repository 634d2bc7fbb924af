// The packing readers and writers of kernel/state/packing_formats.h: every writer's file reads
// back to the same spheres, hand-written files of each format read as their authors meant, and
// every kind of broken file is refused with a message naming the file and the line.
#include "kernel/state/packing_formats.h"

#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "kernel/core/error.h"
#include "kernel/state/packing_io.h"

namespace triaxcal::kernel {
namespace {

namespace fs = std::filesystem;

// A fresh directory for one test's files, removed at scope exit.
class Scratch {
 public:
  explicit Scratch(const std::string& name)
      : path_(fs::temp_directory_path() /
              ("triaxcal_packing_" + std::to_string(::getpid()) + "_" + name)) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~Scratch() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  std::string Write(const std::string& name, const std::string& text) const {
    std::ofstream(path_ / name, std::ios::binary) << text;
    return (path_ / name).string();
  }
  std::string Path(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

// 27 spheres, radii 0.9-1.3 mm with irrational-looking digits, on a 3 x 3 x 3 grid 3 mm apart
// (no contacts), walls 1 mm beyond the extent.
Packing GridPacking() {
  Packing p;
  int k = 0;
  for (int i = -1; i <= 1; ++i) {
    for (int j = -1; j <= 1; ++j) {
      for (int l = 0; l < 3; ++l, ++k) {
        p.positions.push_back(Vec3(3e-3 * i + 1e-7 * k, 3e-3 * j - 3e-8 * k, 2e-3 + 3e-3 * l));
        p.radii.push_back(0.9e-3 + 0.4e-3 * std::fmod(0.61803398875 * (k + 1), 1.0));
      }
    }
  }
  p.particle_density = 2650.0;
  p.cylinder_radius = 7e-3;
  p.bottom_z = 0.0;
  p.top_z = 10e-3;
  return p;
}

PackingChecks Bounds() {
  PackingChecks c;
  c.radius_min = 0.85e-3;
  c.radius_max = 1.41e-3;
  return c;
}

// The message ReadPackingForTest throws, or "" if it reads.
std::string ReadError(const std::string& path, PackingFormat format,
                      const PackingPlacement& placement = PackingPlacement()) {
  try {
    ReadPackingForTest(path, format, Bounds(), placement, 2700.0);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

const char* const kLiggghtsHead =
    "LAMMPS data file via write_data, version LIGGGHTS-PUBLIC 3.8.0\n"
    "\n"
    "3 atoms\n"
    "1 atom types\n"
    "\n"
    "-1e-2 1e-2 xlo xhi\n"
    "-1e-2 1e-2 ylo yhi\n"
    "0 2e-2 zlo zhi\n"
    "\n"
    "Atoms\n"
    "\n";
// Lines 12-14, ids out of order as LIGGGHTS writes them.
const char* const kLiggghtsAtoms =
    "3 1 2.0e-3 2700 0.0 0.0 7.0e-3 0 0 0\n"
    "1 1 2.0e-3 2700 0.0 0.0 1.0e-3 0 0 0\n"
    "2 1 2.2e-3 2.7000000000000005e+03 0.0 0.0 4.05e-3 0 0 0\n";
const char* const kLiggghtsVelocities =
    "\n"
    "Velocities\n"
    "\n"
    "3 0 0 0 0 0 0\n"
    "1 0 0 0 0 0 0\n"
    "2 0 0 0 0 0 0\n";

}  // namespace

TEST_CASE("every writer's file reads back to the same spheres", "[kernel][packing_io]") {
  Scratch dir("roundtrip");
  const Packing p = GridPacking();
  struct Case {
    PackingFormat format;
    std::string path;
    // The csv holds millimetres: x * 1000 printed exactly, read and divided by 1000, is within an
    // ulp or two of x (two correctly rounded operations); the SI formats give the same bits.
    double tolerance;
  };
  const Case cases[] = {
      {PackingFormat::kLiggghtsData, dir.Write("p.data", LiggghtsDataText(p)), 0.0},
      {PackingFormat::kCsv, dir.Write("p.csv", PackingCsvText(p)), 4e-16},
      {PackingFormat::kYadeText, dir.Write("p.txt", YadeText(p)), 0.0},
  };
  SavePacking(dir.Path("p.triaxcal"), p);
  for (const Case& c : cases) {
    INFO(PackingFormatName(c.format));
    const PackingFileContents read = ReadPackingFile(c.path, c.format);
    REQUIRE(read.radii.size() == p.radii.size());
    for (std::size_t k = 0; k < p.radii.size(); ++k) {
      CHECK(std::fabs(read.radii[k] - p.radii[k]) <= c.tolerance * p.radii[k]);
      CHECK(std::fabs(read.positions[k].x - p.positions[k].x) <= c.tolerance * 1e-2);
      CHECK(std::fabs(read.positions[k].y - p.positions[k].y) <= c.tolerance * 1e-2);
      CHECK(std::fabs(read.positions[k].z - p.positions[k].z) <= c.tolerance * 1e-2);
    }
    CHECK(read.density == (c.format == PackingFormat::kLiggghtsData ? 2650.0 : 0.0));
  }
  const PackingFileContents binary =
      ReadPackingFile(dir.Path("p.triaxcal"), PackingFormat::kTriaxcal);
  CHECK(binary.radii == p.radii);
  CHECK(binary.has_walls);
  CHECK(binary.cylinder_radius == p.cylinder_radius);
  CHECK(binary.top_z == p.top_z);
  CHECK(binary.density == 2650.0);
}

TEST_CASE("a LIGGGHTS write_data file reads in id order, skipping Velocities",
          "[kernel][packing_io]") {
  Scratch dir("liggghts");
  const std::string path =
      dir.Write("ok.data", std::string(kLiggghtsHead) + kLiggghtsAtoms + kLiggghtsVelocities);
  PackingFileContents contents;
  const Packing p = ReadPackingForTest(path, PackingFormat::kLiggghtsData, Bounds(),
                                       PackingPlacement(), 1000.0, &contents);
  REQUIRE(p.radii.size() == 3);
  CHECK(p.radii[0] == 1.0e-3);
  CHECK(p.radii[1] == 1.1e-3);
  CHECK(contents.locations == std::vector<long>{13, 14, 12});
  CHECK(contents.density == 2700.0);
  // Walls at the extent, then shifted so that the bottom platen is at z = 0.
  CHECK(p.bottom_z == 0.0);
  CHECK(p.top_z == Approx(8e-3).epsilon(1e-12));
  CHECK(p.cylinder_radius == Approx(1.1e-3).epsilon(1e-12));
  CHECK(p.positions[0].z == Approx(1e-3).epsilon(1e-12));
  CHECK(p.particle_density == 1000.0);  // the caller's choice
}

TEST_CASE("csv and yade_text read as written, and re-centring and given walls place the spheres",
          "[kernel][packing_io]") {
  Scratch dir("text");
  const std::string csv = dir.Write("ok.csv",
                                    "x_mm,y_mm,z_mm,radius_mm\n"
                                    "1.5, 0, 1, 1\n"
                                    "3.5,0,1,1\n");
  const std::string yade = dir.Write("ok.txt",
                                     "#format x_y_z_r\n"
                                     "0.0015 0 0.001 0.001\n"
                                     "# a comment line\n"
                                     "0.0035 0 0.001 0.001\n");
  for (const auto& [path, format] :
       {std::pair{csv, PackingFormat::kCsv}, std::pair{yade, PackingFormat::kYadeText}}) {
    INFO(path);
    PackingPlacement placement;
    placement.recentre = true;
    const Packing p = ReadPackingForTest(path, format, Bounds(), placement, 2700.0);
    REQUIRE(p.radii.size() == 2);
    CHECK(p.positions[0].x == Approx(-1e-3).epsilon(1e-12));
    CHECK(p.positions[1].x == Approx(1e-3).epsilon(1e-12));
    CHECK(p.cylinder_radius == Approx(2e-3).epsilon(1e-12));
    // Not re-centred, with walls given: the spheres keep their x.
    placement.recentre = false;
    placement.walls_given = true;
    placement.walls = {5e-3, -1e-3, 3e-3};
    const Packing q = ReadPackingForTest(path, format, Bounds(), placement, 2700.0);
    CHECK(q.positions[0].x == Approx(1.5e-3).epsilon(1e-12));
    CHECK(q.positions[0].z == Approx(2e-3).epsilon(1e-12));
    CHECK(q.top_z == Approx(4e-3).epsilon(1e-12));
    CHECK(q.porosity == Approx(1.0 - 2 * (4.0 / 3.0) / (25.0 * 4.0)).epsilon(1e-9));
  }
}

TEST_CASE("broken packing files are refused with the file and the line", "[kernel][packing_io]") {
  Scratch dir("bad");
  const std::string head = kLiggghtsHead;
  struct Case {
    const char* name;
    PackingFormat format;
    std::string text;
    const char* expected;  // after "<path> line "
  };
  const Case cases[] = {
      {"empty.csv", PackingFormat::kCsv, "", "1: the packing file is empty"},
      {"header_only.csv", PackingFormat::kCsv, "x_mm,y_mm,z_mm,radius_mm\n",
       "1: no spheres after the header"},
      {"wrong_header.csv", PackingFormat::kCsv, "x,y,z,r\n1,1,1,1\n", "1: header \"x,y,z,r\""},
      {"truncated.csv", PackingFormat::kCsv, "x_mm,y_mm,z_mm,radius_mm\n0,0,1,1\n3,0,1,1.",
       "3: the file ends inside this line"},
      {"short_row.csv", PackingFormat::kCsv, "x_mm,y_mm,z_mm,radius_mm\n0,0,1,1\n3,0,1\n",
       "3: 3 fields: must be 4"},
      {"nan.csv", PackingFormat::kCsv, "x_mm,y_mm,z_mm,radius_mm\n0,nan,1,1\n",
       "2: y_mm = \"nan\" is not a finite number"},
      {"inf.csv", PackingFormat::kCsv, "x_mm,y_mm,z_mm,radius_mm\n0,0,inf,1\n",
       "2: z_mm = \"inf\" is not a finite number"},
      {"text.csv", PackingFormat::kCsv, "x_mm,y_mm,z_mm,radius_mm\n0,0,1,1\n0,0,4,1mm\n",
       "3: radius_mm = \"1mm\" is not a number"},
      {"big.csv", PackingFormat::kCsv, "x_mm,y_mm,z_mm,radius_mm\n0,0,1,1\n0,0,4,1.5\n",
       "3: radius 0.0015 m is outside the sample's radius bounds [0.00085, 0.00141] m"},
      {"small.txt", PackingFormat::kYadeText, "#format x_y_z_r\n0 0 0.001 0.0008\n",
       "2: radius 0.0008 m is outside"},
      {"overlap.txt", PackingFormat::kYadeText,
       "0 0 0.001 0.001\n0.0015 0 0.001 0.001\n0.005 0 0.001 0.001\n",
       "2: overlaps the sphere of line 1 by 50 % of the smaller radius (at most 5 %)"},
      {"empty.txt", PackingFormat::kYadeText, "# nothing\n", "1: no spheres in the file"},
      {"five.txt", PackingFormat::kYadeText, "0 0 0.001 0.001 7\n", "1: 5 fields: must be 4"},
      {"empty.data", PackingFormat::kLiggghtsData, "", "1: the packing file is empty"},
      {"count.data", PackingFormat::kLiggghtsData,
       head + "1 1 2.0e-3 2700 0.0 0.0 1.0e-3 0 0 0\n2 1 2.0e-3 2700 0.0 0.0 4.0e-3 0 0 0\n" +
           kLiggghtsVelocities,
       "14: the Atoms section (line 10) ends after 2 atoms; line 3 says 3 atoms"},
      {"extra.data", PackingFormat::kLiggghtsData,
       head + kLiggghtsAtoms + "4 1 2.0e-3 2700 0.0 0.0 1.0e-2 0 0 0\n",
       "15: more Atoms lines than the 3 atoms line 3 gives"},
      {"truncated.data", PackingFormat::kLiggghtsData,
       head + "3 1 2.0e-3 2700 0.0 0.0 7.0e-3 0 0 0\n1 1 2.0e-3 2700 0.0 0.",
       "13: the file ends inside this line"},
      {"nan.data", PackingFormat::kLiggghtsData,
       head + "3 1 2.0e-3 2700 0.0 0.0 7.0e-3 0 0 0\n1 1 nan 2700 0.0 0.0 1.0e-3 0 0 0\n",
       "13: diameter = \"nan\" is not a finite number"},
      {"noatoms.data", PackingFormat::kLiggghtsData, "title\n\n1 atom types\n\nAtoms\n\n",
       "5: the header has no \"N atoms\" line"},
      {"dup.data", PackingFormat::kLiggghtsData,
       head + "1 1 2.0e-3 2700 0.0 0.0 7.0e-3 0 0 0\n1 1 2.0e-3 2700 0.0 0.0 1.0e-3 0 0 0\n"
              "2 1 2.2e-3 2700 0.0 0.0 4.05e-3 0 0 0\n",
       "13: id 1 also on line 12"},
      {"image.data", PackingFormat::kLiggghtsData, head + "1 1 2.0e-3 2700 0.0 0.0 7.0e-3 0 1 0\n",
       "12: image flag 1: must be 0"},
      {"density.data", PackingFormat::kLiggghtsData,
       head + "3 1 2.0e-3 2700 0.0 0.0 7.0e-3 0 0 0\n1 1 2.0e-3 2500 0.0 0.0 1.0e-3 0 0 0\n"
              "2 1 2.2e-3 2700 0.0 0.0 4.05e-3 0 0 0\n",
       "13: density 2500 kg/m3 differs from 2700 on line 12"},
  };
  for (const Case& c : cases) {
    INFO(c.name);
    const std::string path = dir.Write(c.name, c.text);
    const std::string message = ReadError(path, c.format);
    CHECK_THAT(message, Catch::StartsWith(path + " line " + c.expected));
  }
}

TEST_CASE("a sphere outside the given walls is refused with its line", "[kernel][packing_io]") {
  Scratch dir("walls");
  const std::string path = dir.Write("ok.csv",
                                     "x_mm,y_mm,z_mm,radius_mm\n"
                                     "0,0,1,1\n"
                                     "3,0,1,1\n");
  PackingPlacement placement;
  placement.walls_given = true;
  placement.walls = {5e-3, 0.0, 3e-3};
  CHECK(ReadError(path, PackingFormat::kCsv, placement).empty());
  // Within 5 % of a radius past the wall: a consolidated packing's overlap; beyond: refused.
  placement.walls = {3.96e-3, 0.0, 3e-3};
  CHECK(ReadError(path, PackingFormat::kCsv, placement).empty());
  placement.walls = {3.9e-3, 0.0, 3e-3};
  CHECK_THAT(ReadError(path, PackingFormat::kCsv, placement),
             Catch::StartsWith(path + " line 3: the sphere at (0.003, 0, 0.001) m") &&
                 Catch::Contains("past the lateral wall (radius 0.0039 m)"));
  placement.walls = {5e-3, 0.1e-3, 3e-3};
  CHECK_THAT(ReadError(path, PackingFormat::kCsv, placement),
             Catch::StartsWith(path + " line 2: ") && Catch::Contains("the bottom platen"));
}

TEST_CASE("a truncated or foreign triaxcal packing is refused", "[kernel][packing_io]") {
  Scratch dir("binary");
  SavePacking(dir.Path("p.triaxcal"), GridPacking());
  std::string bytes;
  {
    std::ifstream in(dir.Path("p.triaxcal"), std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::string cut = dir.Write("cut.triaxcal", bytes.substr(0, bytes.size() - 5));
  CHECK_THAT(ReadError(cut, PackingFormat::kTriaxcal),
             Catch::StartsWith(cut + ": truncated packing (particle 26 of 27)"));
  const std::string csv = dir.Write("not.triaxcal", "x_mm,y_mm,z_mm,radius_mm\n");
  CHECK_THAT(ReadError(csv, PackingFormat::kTriaxcal),
             Catch::StartsWith(csv + ": not a triaxcal packing file"));
}

}  // namespace triaxcal::kernel
