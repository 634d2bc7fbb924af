// Tests of calibrate/fields_output: the CSV files have the columns scripts/plot/ reads and the
// values in mm, mm/s and N; the VTK files parse with a small reader of the legacy format (the
// subset ParaView's reader needs: header, POINTS, VERTICES / LINES, POINT_DATA / CELL_DATA with
// SCALARS and VECTORS) with counts and values consistent; a tiny triaxial test writes one set of
// files per requested strain; the run job's snapshot keys are validated.
#include "calibrate/output/fields_output.h"

#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "calibrate/job/config.h"
#include "kernel/core/error.h"
#include "kernel/protocol/triaxial_test.h"

namespace triaxcal::calibrate {
namespace {

namespace fs = std::filesystem;

// The writers print 10 significant digits.
constexpr double kPrintTolerance = 1e-9;

kernel::FieldSnapshot TwoParticles() {
  kernel::FieldSnapshot s;
  s.axial_strain = 0.0501;
  kernel::ParticleField a, b;
  a.id = 0;
  a.position = {0.001, -0.002, 0.0105};
  a.radius = 0.00085;
  a.velocity = {0.01, 0.0, -0.02};
  a.displacement = {1e-5, 2e-5, -3e-4};
  b.id = 1;
  b.position = {0.0025, -0.002, 0.0105};
  b.radius = 0.00141;
  s.particles = {a, b};
  kernel::ContactField c;
  c.id1 = 0;
  c.id2 = 1;
  c.center1 = a.position;
  c.center2 = b.position;
  c.normal_force = 0.52;
  c.shear_force = 0.125;
  c.bonded = true;
  s.contacts = {c};
  return s;
}

std::vector<std::vector<std::string>> ReadCsv(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::string cell;
    std::istringstream cells_in(line);
    while (std::getline(cells_in, cell, ',')) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.push_back("");
    rows.push_back(cells);
  }
  return rows;
}

// A reader of the legacy VTK POLYDATA subset the writers use; REQUIREs the structure as it goes.
struct VtkPolyData {
  std::string title;
  std::vector<double> points;                                        // x, y, z, ...
  std::vector<std::vector<long>> vertices, lines;                    // cells: point indices
  std::map<std::string, std::vector<double>> point_data, cell_data;  // by array name
};

VtkPolyData ParseVtk(const std::string& text) {
  std::istringstream in(text);
  VtkPolyData vtk;
  std::string line;
  REQUIRE(std::getline(in, line));
  REQUIRE(line == "# vtk DataFile Version 3.0");
  REQUIRE(std::getline(in, vtk.title));
  REQUIRE(vtk.title.size() <= 255);
  REQUIRE(std::getline(in, line));
  REQUIRE(line == "ASCII");
  REQUIRE(std::getline(in, line));
  REQUIRE(line == "DATASET POLYDATA");
  std::string keyword;
  std::map<std::string, std::vector<double>>* data = nullptr;
  long data_count = 0;
  while (in >> keyword) {
    if (keyword == "POINTS") {
      long n = 0;
      std::string type;
      REQUIRE(in >> n >> type);
      REQUIRE(type == "double");
      vtk.points.resize(3 * n);
      for (double& v : vtk.points) REQUIRE(in >> v);
    } else if (keyword == "VERTICES" || keyword == "LINES") {
      long cells = 0, size = 0;
      REQUIRE(in >> cells >> size);
      auto& out = keyword == "VERTICES" ? vtk.vertices : vtk.lines;
      long read = 0;
      for (long c = 0; c < cells; ++c) {
        long count = 0;
        REQUIRE(in >> count);
        std::vector<long> cell(count);
        for (long& index : cell) {
          REQUIRE(in >> index);
          REQUIRE(index >= 0);
          REQUIRE(index < static_cast<long>(vtk.points.size() / 3));
        }
        read += 1 + count;
        out.push_back(cell);
      }
      REQUIRE(read == size);  // the size field counts every integer of the cell list
    } else if (keyword == "POINT_DATA" || keyword == "CELL_DATA") {
      REQUIRE(in >> data_count);
      data = keyword == "POINT_DATA" ? &vtk.point_data : &vtk.cell_data;
    } else if (keyword == "SCALARS" || keyword == "VECTORS") {
      REQUIRE(data != nullptr);
      std::string name, type;
      REQUIRE(in >> name >> type);
      REQUIRE((type == "double" || type == "int"));
      long components = 3;
      if (keyword == "SCALARS") {
        std::string lookup, table;
        REQUIRE(in >> components >> lookup >> table);
        REQUIRE(components == 1);
        REQUIRE(lookup == "LOOKUP_TABLE");
      }
      std::vector<double>& values = (*data)[name];
      values.resize(components * data_count);
      for (double& v : values) REQUIRE(in >> v);
    } else {
      FAIL("unexpected VTK keyword " << keyword);
    }
  }
  return vtk;
}

class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_(fs::temp_directory_path() /
              ("triaxcal_fields_test_" + std::to_string(::getpid()) + "_" + name)) {
    fs::remove_all(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::string ReadText(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

std::string ConfigErrorOf(const std::string& text) {
  try {
    ParseRunConfig(nlohmann::json::parse(text));
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

}  // namespace

TEST_CASE("field CSVs have scripts/plot's columns, in mm, mm/s and N", "[calibrate][fields]") {
  const kernel::FieldSnapshot s = TwoParticles();
  const auto particles = ReadCsv(ParticlesCsv(s));
  REQUIRE(particles.size() == 3);
  CHECK(particles[0] == std::vector<std::string>{"id", "x_mm", "y_mm", "z_mm", "radius_mm",
                                                 "vx_mm_s", "vy_mm_s", "vz_mm_s", "ux_mm", "uy_mm",
                                                 "uz_mm"});
  CHECK(particles[1] == std::vector<std::string>{"0", "1", "-2", "10.5", "0.85", "10", "0", "-20",
                                                 "0.01", "0.02", "-0.3"});
  CHECK(particles[2][4] == "1.41");
  const auto contacts = ReadCsv(ContactsCsv(s));
  REQUIRE(contacts.size() == 2);
  CHECK(contacts[0] == std::vector<std::string>{"id1", "id2", "x1_mm", "y1_mm", "z1_mm", "x2_mm",
                                                "y2_mm", "z2_mm", "normal_force_N", "shear_force_N",
                                                "bonded"});
  CHECK(contacts[1] == std::vector<std::string>{"0", "1", "1", "-2", "10.5", "2.5", "-2", "10.5",
                                                "0.52", "0.125", "1"});
  CHECK(SnapshotStem(0.05) == "5pct");
  CHECK(SnapshotStem(0.0) == "0pct");
  CHECK(SnapshotStem(0.025) == "2.5pct");
  CHECK(SnapshotStem(0.07) == "7pct");  // 0.07 * 100 = 7.000000000000001
}

TEST_CASE("field VTK files parse: particles as points with arrays, contacts as lines",
          "[calibrate][fields]") {
  const kernel::FieldSnapshot s = TwoParticles();
  const VtkPolyData particles = ParseVtk(ParticlesVtk(s, "title\nwith a line break"));
  CHECK(particles.title == "title with a line break");
  REQUIRE(particles.points.size() == 6);
  CHECK(particles.points[3] == Approx(2.5).epsilon(kPrintTolerance));
  CHECK(particles.vertices.size() == 2);
  CHECK(particles.vertices[1] == std::vector<long>{1});
  CHECK(particles.point_data.at("id") == std::vector<double>{0, 1});
  CHECK(particles.point_data.at("radius_mm")[1] == Approx(1.41).epsilon(kPrintTolerance));
  REQUIRE(particles.point_data.at("velocity_mm_s").size() == 6);
  CHECK(particles.point_data.at("velocity_mm_s")[2] == Approx(-20).epsilon(kPrintTolerance));
  CHECK(particles.point_data.at("displacement_mm")[2] == Approx(-0.3).epsilon(kPrintTolerance));

  const VtkPolyData contacts = ParseVtk(ContactsVtk(s, "contacts"));
  REQUIRE(contacts.points.size() == 6);
  REQUIRE(contacts.lines.size() == 1);
  CHECK(contacts.lines[0] == std::vector<long>{0, 1});
  CHECK(contacts.points[3] == Approx(2.5).epsilon(kPrintTolerance));
  CHECK(contacts.cell_data.at("normal_force_N") == std::vector<double>{0.52});
  CHECK(contacts.cell_data.at("shear_force_N") == std::vector<double>{0.125});
  CHECK(contacts.cell_data.at("bonded") == std::vector<double>{1});
  CHECK(contacts.cell_data.at("id2") == std::vector<double>{1});

  // An empty contact set is still a valid file.
  kernel::FieldSnapshot none = s;
  none.contacts.clear();
  const VtkPolyData empty = ParseVtk(ContactsVtk(none, "none"));
  CHECK(empty.lines.empty());
}

TEST_CASE("a tiny triaxial test writes one CSV and VTK set per requested strain",
          "[calibrate][fields]") {
  TempDir dir("run");
  // A tiny sample (10 x 20 mm, ~140 spheres) to 1 % strain: a fraction of a second.
  RunConfig config = ParseRunConfig(nlohmann::json::parse(R"({
    "sample": {"diameter_mm": 10, "height_mm": 20, "porosity": 0.45, "generation_friction": 0.3},
    "test": {"confining_kPa": 100, "axial_strain_end_pct": 1, "measurement_radius_mm": 4,
             "snapshot_strains_pct": [0, 0.5, 1]},
    "engine": {"threads": 1}})"));
  kernel::TriaxialOptions options = OptionsForConfining(config, 0);
  REQUIRE(options.snapshot_strains == std::vector<double>{0.0, 0.005, 0.01});
  const fs::path fields = dir.path() / "fields";
  options.on_snapshot =
      FieldSnapshotWriter(fields.string(), options.snapshot_strains, config.field_formats);
  const kernel::TriaxialResult result = kernel::RunTriaxialTest(options);
  REQUIRE(result.status == kernel::TriaxialStatus::kCompleted);
  for (const char* stem : {"0pct", "0.5pct", "1pct"}) {
    INFO(stem);
    for (const char* kind : {"particles_", "contacts_"}) {
      for (const char* ext : {".csv", ".vtk"}) {
        CHECK(fs::is_regular_file(fields / (std::string(kind) + stem + ext)));
      }
    }
    const std::string name = std::string("particles_") + stem;
    const VtkPolyData vtk = ParseVtk(ReadText(fields / (name + ".vtk")));
    const auto csv = ReadCsv(ReadText(fields / (name + ".csv")));
    CHECK(static_cast<long>(vtk.points.size() / 3) == result.particles);
    CHECK(static_cast<long>(csv.size()) == result.particles + 1);
    const VtkPolyData contacts =
        ParseVtk(ReadText(fields / (std::string("contacts_") + stem + ".vtk")));
    CHECK(contacts.lines.size() ==
          ReadCsv(ReadText(fields / (std::string("contacts_") + stem + ".csv"))).size() - 1);
    CHECK_FALSE(contacts.lines.empty());
  }
  // Displacements count from the start of shearing: zero in the first snapshot.
  const auto first = ReadCsv(ReadText(fields / "particles_0pct.csv"));
  CHECK(first[1][8] == "0");
  const auto index = ReadCsv(ReadText(fields / "snapshots.csv"));
  REQUIRE(index.size() == 4);
  CHECK(index[0] ==
        std::vector<std::string>{"snapshot_pct", "axial_strain_pct", "particles", "contacts"});
  CHECK(index[2][0] == "0.5");
  CHECK(std::stod(index[2][1]) >= 0.5 - 1e-9);  // taken at the first step at or past 0.5 %
}

TEST_CASE("the run job's snapshot keys: defaults up to the end strain, validated",
          "[calibrate][fields]") {
  const RunConfig full = ParseRunConfig(nlohmann::json::parse("{}"));
  CHECK(full.base.snapshot_strains == std::vector<double>{0.0, 0.05, 0.10, 0.15});
  CHECK(full.field_formats.csv);
  CHECK(full.field_formats.vtk);
  const RunConfig short_test =
      ParseRunConfig(nlohmann::json::parse(R"({"test": {"axial_strain_end_pct": 6}})"));
  CHECK(short_test.base.snapshot_strains == std::vector<double>{0.0, 0.05});
  const RunConfig off = ParseRunConfig(
      nlohmann::json::parse(R"({"test": {"snapshot_strains_pct": [], "field_formats": ["vtk"]}})"));
  CHECK(off.base.snapshot_strains.empty());
  CHECK_FALSE(off.field_formats.csv);
  // The resolved job keeps them.
  const nlohmann::json resolved = ResolvedJson(off);
  CHECK(resolved["test"]["snapshot_strains_pct"] == nlohmann::json::array());
  CHECK(resolved["test"]["field_formats"] == nlohmann::json::parse(R"(["vtk"])"));
  CHECK(ResolvedJson(ParseRunConfig(ResolvedJson(full))) == ResolvedJson(full));

  CHECK(ConfigErrorOf(R"({"test": {"snapshot_strains_pct": [0, 20]}})") ==
        "test.snapshot_strains_pct[1] = 20: must be in [0, test.axial_strain_end_pct = 15]");
  CHECK(ConfigErrorOf(R"({"test": {"snapshot_strains_pct": [5, 5]}})") ==
        "test.snapshot_strains_pct[1] = 5: must be > test.snapshot_strains_pct[0] = 5 "
        "(ascending, no repeats)");
  CHECK(ConfigErrorOf(R"({"test": {"snapshot_strains_pct": 5}})") ==
        "test.snapshot_strains_pct = 5: must be a list of at most 1000 axial strains in % ([] = "
        "no snapshots)");
  CHECK(ConfigErrorOf(R"({"test": {"field_formats": ["csv", "vtp"]}})") ==
        "test.field_formats = [\"csv\",\"vtp\"]: must be a non-empty list of \"csv\" and \"vtk\", "
        "each at most once");
  CHECK(ConfigErrorOf(R"({"test": {"field_formats": []}})") ==
        "test.field_formats = []: must be a non-empty list of \"csv\" and \"vtk\", each at most "
        "once");
}

}  // namespace triaxcal::calibrate
