#include "kernel/state/packing_formats.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <numeric>
#include <unordered_map>

#include "kernel/core/constants.h"
#include "kernel/core/error.h"
#include "kernel/state/packing_io.h"

namespace triaxcal::kernel {
namespace {

constexpr const char* kCsvHeader = "x_mm,y_mm,z_mm,radius_mm";

// One line of a text file: its number (1-based) and its text without the line end.
struct Line {
  long number = 0;
  std::string text;
};

std::string Where(const std::string& path, long line) {
  return path + " line " + std::to_string(line) + ": ";
}

[[noreturn]] void FailAt(const std::string& path, long line, const std::string& problem) {
  throw ConfigError(Where(path, line) + problem);
}

// The file's lines. A file whose last line has no newline was cut off while being written (every
// writer we read ends its lines), so that is refused: a number cut short would still parse.
std::vector<Line> ReadLines(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot read the packing file: " + std::strerror(errno));
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (text.empty()) throw ConfigError(path + " line 1: the packing file is empty");
  std::vector<Line> lines;
  std::size_t start = 0;
  long number = 1;
  while (start < text.size()) {
    const std::size_t end = text.find('\n', start);
    if (end == std::string::npos) {
      FailAt(path, number,
             "the file ends inside this line, without a newline (truncated?): \"" +
                 text.substr(start, 60) + "\"");
    }
    std::string line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back({number, line});
    start = end + 1;
    ++number;
  }
  return lines;
}

std::string Trim(const std::string& s) {
  const std::size_t a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return "";
  const std::size_t b = s.find_last_not_of(" \t");
  return s.substr(a, b - a + 1);
}

std::vector<std::string> SplitWhitespace(const std::string& s) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    if (i >= s.size()) break;
    std::size_t j = i;
    while (j < s.size() && s[j] != ' ' && s[j] != '\t') ++j;
    out.push_back(s.substr(i, j - i));
    i = j;
  }
  return out;
}

std::vector<std::string> SplitCommas(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = s.find(',', start);
    out.push_back(Trim(s.substr(start, comma == std::string::npos ? comma : comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

// A finite number filling the whole field `what`, or ConfigError naming the line.
double Number(const std::string& path, long line, const std::string& field,
              const std::string& what) {
  const char* begin = field.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(begin, &end);
  if (field.empty() || end != begin + field.size()) {
    FailAt(path, line, what + " = \"" + field + "\" is not a number");
  }
  if (!std::isfinite(v) || errno == ERANGE) {
    FailAt(path, line, what + " = \"" + field + "\" is not a finite number");
  }
  return v;
}

void AddSphere(const std::string& path, long line, const Vec3& x, double radius,
               PackingFileContents* out) {
  if (!(radius > 0.0)) FailAt(path, line, "radius " + FormatValue(radius) + " m: must be > 0");
  out->positions.push_back(x);
  out->radii.push_back(radius);
  out->locations.push_back(line);
}

bool IsBlank(const std::string& s) { return Trim(s).empty(); }

// Text before a '#' comment.
std::string StripComment(const std::string& s) { return s.substr(0, s.find('#')); }

PackingFileContents ReadCsv(const std::string& path) {
  const std::vector<Line> lines = ReadLines(path);
  PackingFileContents out;
  std::size_t k = 0;
  while (k < lines.size() && IsBlank(lines[k].text)) ++k;
  if (k == lines.size()) throw ConfigError(path + " line 1: the packing file is empty");
  if (Trim(lines[k].text) != kCsvHeader) {
    FailAt(path, lines[k].number,
           "header \"" + lines[k].text + "\": must be \"" + kCsvHeader + "\"");
  }
  const char* names[] = {"x_mm", "y_mm", "z_mm", "radius_mm"};
  for (++k; k < lines.size(); ++k) {
    const Line& line = lines[k];
    if (IsBlank(line.text)) continue;
    const std::vector<std::string> fields = SplitCommas(line.text);
    if (fields.size() != 4) {
      FailAt(path, line.number,
             std::to_string(fields.size()) + " fields: must be 4 (" + kCsvHeader + ")");
    }
    double v[4];
    for (int c = 0; c < 4; ++c) v[c] = Number(path, line.number, fields[c], names[c]);
    AddSphere(path, line.number, Vec3(v[0] / 1000.0, v[1] / 1000.0, v[2] / 1000.0), v[3] / 1000.0,
              &out);
  }
  if (out.radii.empty()) FailAt(path, lines.back().number, "no spheres after the header");
  return out;
}

PackingFileContents ReadYade(const std::string& path) {
  const std::vector<Line> lines = ReadLines(path);
  PackingFileContents out;
  const char* names[] = {"x", "y", "z", "r"};
  for (const Line& line : lines) {
    const std::string text = Trim(line.text);
    if (text.empty() || text[0] == '#') continue;
    const std::vector<std::string> fields = SplitWhitespace(text);
    if (fields.size() != 4) {
      FailAt(path, line.number,
             std::to_string(fields.size()) + " fields: must be 4 (x y z r, metres)");
    }
    double v[4];
    for (int c = 0; c < 4; ++c) v[c] = Number(path, line.number, fields[c], names[c]);
    AddSphere(path, line.number, Vec3(v[0], v[1], v[2]), v[3], &out);
  }
  if (out.radii.empty()) {
    FailAt(path, lines.empty() ? 1 : lines.back().number, "no spheres in the file");
  }
  return out;
}

// A LAMMPS section keyword line ("Atoms", "Atoms # granular", "Velocities", ...): starts with a
// capital letter; header lines start with a number.
bool IsSectionLine(const std::string& text) {
  const std::string t = Trim(text);
  return !t.empty() && std::isupper(static_cast<unsigned char>(t[0]));
}

PackingFileContents ReadLiggghts(const std::string& path) {
  const std::vector<Line> lines = ReadLines(path);
  PackingFileContents out;
  // Line 1 is the title. Header lines follow until the first section keyword.
  long atoms = -1, atoms_line = 0;
  std::size_t k = 1;
  for (; k < lines.size() && !IsSectionLine(lines[k].text); ++k) {
    const std::vector<std::string> fields = SplitWhitespace(StripComment(lines[k].text));
    if (fields.size() == 2 && fields[1] == "atoms") {
      const double n = Number(path, lines[k].number, fields[0], "the atom count");
      if (n < 1 || n != std::floor(n) || n > 1e9) {
        FailAt(path, lines[k].number, "atom count " + fields[0] + ": must be an integer >= 1");
      }
      atoms = static_cast<long>(n);
      atoms_line = lines[k].number;
    }
  }
  if (atoms < 0) {
    FailAt(path, k < lines.size() ? lines[k].number : lines.back().number,
           "the header has no \"N atoms\" line before the first section");
  }
  // Sections: find "Atoms", read exactly `atoms` lines of it; skip every other section.
  struct Atom {
    long id;
    long line;
    Vec3 x;
    double radius;
    double density;
  };
  std::vector<Atom> read;
  bool found = false;
  for (; k < lines.size(); ++k) {
    const std::vector<std::string> keyword = SplitWhitespace(StripComment(lines[k].text));
    if (keyword.empty() || keyword[0] != "Atoms") continue;
    if (found) FailAt(path, lines[k].number, "a second Atoms section");
    found = true;
    const long section_line = lines[k].number;
    std::size_t j = k + 1;
    while (j < lines.size() && IsBlank(lines[j].text)) ++j;
    for (; j < lines.size() && static_cast<long>(read.size()) < atoms; ++j) {
      const Line& line = lines[j];
      const std::string text = StripComment(line.text);
      if (IsBlank(text) || IsSectionLine(text)) break;
      const std::vector<std::string> f = SplitWhitespace(text);
      if (f.size() != 7 && f.size() != 10) {
        FailAt(path, line.number,
               std::to_string(f.size()) +
                   " fields: an atom_style granular Atoms line has 7 or 10 (id type diameter "
                   "density x y z [ix iy iz])");
      }
      Atom a;
      a.line = line.number;
      const double id = Number(path, line.number, f[0], "id");
      if (id < 1 || id != std::floor(id))
        FailAt(path, line.number, "id " + f[0] + ": must be >= 1");
      a.id = static_cast<long>(id);
      Number(path, line.number, f[1], "type");
      a.radius = 0.5 * Number(path, line.number, f[2], "diameter");
      a.density = Number(path, line.number, f[3], "density");
      a.x = Vec3(Number(path, line.number, f[4], "x"), Number(path, line.number, f[5], "y"),
                 Number(path, line.number, f[6], "z"));
      if (f.size() == 10) {
        for (int c = 7; c < 10; ++c) {
          if (Number(path, line.number, f[c], "image flag") != 0.0) {
            FailAt(path, line.number,
                   "image flag " + f[c] + ": must be 0 (a periodic box is not a triaxial sample)");
          }
        }
      }
      if (!(a.density > 0.0)) FailAt(path, line.number, "density " + f[3] + ": must be > 0");
      read.push_back(a);
    }
    const long next_line = j < lines.size() ? lines[j].number : lines.back().number;
    if (static_cast<long>(read.size()) < atoms) {
      FailAt(path, next_line,
             "the Atoms section (line " + std::to_string(section_line) + ") ends after " +
                 std::to_string(read.size()) + " atoms; line " + std::to_string(atoms_line) +
                 " says " + std::to_string(atoms) + " atoms");
    }
    if (j < lines.size() && !IsBlank(StripComment(lines[j].text)) &&
        !IsSectionLine(lines[j].text)) {
      FailAt(path, lines[j].number,
             "more Atoms lines than the " + std::to_string(atoms) + " atoms line " +
                 std::to_string(atoms_line) + " gives");
    }
    k = j - 1;
  }
  if (!found) FailAt(path, lines.back().number, "no Atoms section");
  // One density for the sample (the kernel's Packing has one), checked in file order against the
  // first line's; writers print 2700 as 2700.0000000000005 now and then, hence the tolerance.
  constexpr double kDensityTolerance = 1e-9;
  out.density = read.front().density;
  for (const Atom& a : read) {
    if (std::fabs(a.density - out.density) > kDensityTolerance * out.density) {
      FailAt(path, a.line,
             "density " + FormatValue(a.density) + " kg/m3 differs from " +
                 FormatValue(out.density) + " on line " + std::to_string(read.front().line) +
                 " (triaxcal uses one particle density per sample)");
    }
  }
  std::sort(read.begin(), read.end(), [](const Atom& a, const Atom& b) { return a.id < b.id; });
  for (std::size_t i = 1; i < read.size(); ++i) {
    if (read[i].id == read[i - 1].id) {
      FailAt(path, std::max(read[i].line, read[i - 1].line),
             "id " + std::to_string(read[i].id) + " also on line " +
                 std::to_string(std::min(read[i].line, read[i - 1].line)));
    }
  }
  for (const Atom& a : read) AddSphere(path, a.line, a.x, a.radius, &out);
  return out;
}

PackingFileContents ReadTriaxcal(const std::string& path) {
  Packing p;
  try {
    p = LoadPacking(path);
  } catch (const std::runtime_error& error) {
    throw ConfigError(error.what());
  }
  PackingFileContents out;
  out.location_word = "particle";
  for (std::size_t k = 0; k < p.radii.size(); ++k) {
    const long index = static_cast<long>(k);
    const Vec3& x = p.positions[k];
    if (!std::isfinite(x.x) || !std::isfinite(x.y) || !std::isfinite(x.z) ||
        !std::isfinite(p.radii[k])) {
      throw ConfigError(path + " particle " + std::to_string(index) + ": non-finite value");
    }
    if (!(p.radii[k] > 0.0)) {
      throw ConfigError(path + " particle " + std::to_string(index) + ": radius must be > 0");
    }
    out.positions.push_back(x);
    out.radii.push_back(p.radii[k]);
    out.locations.push_back(index);
  }
  if (out.radii.empty()) throw ConfigError(path + " particle 0: the packing holds no spheres");
  out.density = p.particle_density;
  out.has_walls = true;
  out.cylinder_radius = p.cylinder_radius;
  out.bottom_z = p.bottom_z;
  out.top_z = p.top_z;
  return out;
}

std::string Format17(double v) {
  char text[40];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

// Where sphere k was read, for messages: "<path> line 12: ".
std::string SphereAt(const std::string& path, const PackingFileContents& c, std::size_t k) {
  return path + " " + c.location_word + " " + std::to_string(c.locations[k]) + ": ";
}

// Pairs closer than the overlap limit, found on a grid of cells of the largest diameter.
void CheckOverlaps(const std::string& path, const PackingFileContents& c, double limit) {
  const std::size_t n = c.radii.size();
  const double cell = 2.0 * *std::max_element(c.radii.begin(), c.radii.end());
  Vec3 lo = c.positions[0];
  for (const Vec3& x : c.positions) {
    lo = Vec3(std::min(lo.x, x.x), std::min(lo.y, x.y), std::min(lo.z, x.z));
  }
  auto index = [&](double v, double origin) {
    return static_cast<long long>(std::floor((v - origin) / cell));
  };
  auto key = [](long long i, long long j, long long l) {
    return (i * 1000003LL + j) * 1000033LL + l;  // spread; collisions only cost extra checks
  };
  std::unordered_map<long long, std::vector<std::size_t>> cells;
  for (std::size_t k = 0; k < n; ++k) {
    const Vec3& x = c.positions[k];
    cells[key(index(x.x, lo.x), index(x.y, lo.y), index(x.z, lo.z))].push_back(k);
  }
  for (std::size_t a = 0; a < n; ++a) {
    const Vec3& xa = c.positions[a];
    const long long i = index(xa.x, lo.x), j = index(xa.y, lo.y), l = index(xa.z, lo.z);
    for (long long di = -1; di <= 1; ++di) {
      for (long long dj = -1; dj <= 1; ++dj) {
        for (long long dl = -1; dl <= 1; ++dl) {
          const auto it = cells.find(key(i + di, j + dj, l + dl));
          if (it == cells.end()) continue;
          for (const std::size_t b : it->second) {
            if (b <= a) continue;
            const Vec3 d = c.positions[b] - xa;
            const double distance = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
            const double overlap = c.radii[a] + c.radii[b] - distance;
            const double smaller = std::min(c.radii[a], c.radii[b]);
            if (overlap > limit * smaller) {
              const std::size_t later = c.locations[a] > c.locations[b] ? a : b;
              const std::size_t other = later == a ? b : a;
              throw ConfigError(SphereAt(path, c, later) + "overlaps the sphere of " +
                                c.location_word + " " + std::to_string(c.locations[other]) +
                                " by " + FormatValue(overlap / smaller * 100.0) +
                                " % of the smaller radius (at most " + FormatValue(limit * 100.0) +
                                " %)");
            }
          }
        }
      }
    }
  }
}

}  // namespace

std::string PackingFormatName(PackingFormat format) {
  switch (format) {
    case PackingFormat::kLiggghtsData:
      return "liggghts_data";
    case PackingFormat::kCsv:
      return "csv";
    case PackingFormat::kYadeText:
      return "yade_text";
    case PackingFormat::kTriaxcal:
      return "triaxcal";
  }
  return "unknown";
}

bool PackingFormatFromName(const std::string& name, PackingFormat* format) {
  for (PackingFormat f : {PackingFormat::kLiggghtsData, PackingFormat::kCsv,
                          PackingFormat::kYadeText, PackingFormat::kTriaxcal}) {
    if (PackingFormatName(f) == name) {
      *format = f;
      return true;
    }
  }
  return false;
}

std::string PackingFormatNames() { return "liggghts_data, csv, yade_text, triaxcal"; }

PackingFileContents ReadPackingFile(const std::string& path, PackingFormat format) {
  switch (format) {
    case PackingFormat::kLiggghtsData:
      return ReadLiggghts(path);
    case PackingFormat::kCsv:
      return ReadCsv(path);
    case PackingFormat::kYadeText:
      return ReadYade(path);
    case PackingFormat::kTriaxcal:
      return ReadTriaxcal(path);
  }
  TRIAXCAL_CHECK(false);
  return {};
}

PackingWalls WallsAtExtent(const std::vector<Vec3>& positions, const std::vector<double>& radii) {
  TRIAXCAL_CHECK(!positions.empty() && positions.size() == radii.size());
  PackingWalls w;
  w.bottom_z = positions[0].z - radii[0];
  w.top_z = positions[0].z + radii[0];
  for (std::size_t k = 0; k < radii.size(); ++k) {
    const Vec3& x = positions[k];
    w.lateral_radius = std::max(w.lateral_radius, std::hypot(x.x, x.y) + radii[k]);
    w.bottom_z = std::min(w.bottom_z, x.z - radii[k]);
    w.top_z = std::max(w.top_z, x.z + radii[k]);
  }
  return w;
}

double PackingPorosity(const Packing& p) {
  double solid = 0.0;
  for (const double r : p.radii) solid += 4.0 / 3.0 * kPi * r * r * r;
  const double volume = kPi * p.cylinder_radius * p.cylinder_radius * (p.top_z - p.bottom_z);
  return 1.0 - solid / volume;
}

Packing ReadPackingForTest(const std::string& path, PackingFormat format,
                           const PackingChecks& checks, const PackingPlacement& placement,
                           double density, PackingFileContents* contents_out) {
  PackingFileContents c = ReadPackingFile(path, format);
  const std::size_t n = c.radii.size();
  if (placement.recentre) {
    double x_lo = c.positions[0].x, x_hi = x_lo, y_lo = c.positions[0].y, y_hi = y_lo;
    for (std::size_t k = 0; k < n; ++k) {
      x_lo = std::min(x_lo, c.positions[k].x - c.radii[k]);
      x_hi = std::max(x_hi, c.positions[k].x + c.radii[k]);
      y_lo = std::min(y_lo, c.positions[k].y - c.radii[k]);
      y_hi = std::max(y_hi, c.positions[k].y + c.radii[k]);
    }
    const Vec3 shift(-0.5 * (x_lo + x_hi), -0.5 * (y_lo + y_hi), 0.0);
    for (Vec3& x : c.positions) x = x + shift;
  }
  PackingWalls walls;
  if (placement.walls_given) {
    walls = placement.walls;
  } else if (c.has_walls) {
    walls = {c.cylinder_radius, c.bottom_z, c.top_z};
  } else {
    walls = WallsAtExtent(c.positions, c.radii);
  }
  if (!(walls.lateral_radius > 0.0) || !(walls.top_z > walls.bottom_z)) {
    throw ConfigError(path + ": walls with lateral radius " + FormatValue(walls.lateral_radius) +
                      " m, platens at " + FormatValue(walls.bottom_z) + " and " +
                      FormatValue(walls.top_z) + " m: need radius > 0 and top above bottom");
  }

  const double r_lo = checks.radius_min * (1.0 - checks.radius_tolerance);
  const double r_hi = checks.radius_max * (1.0 + checks.radius_tolerance);
  for (std::size_t k = 0; k < n; ++k) {
    const double r = c.radii[k];
    if (r < r_lo || r > r_hi) {
      throw ConfigError(SphereAt(path, c, k) + "radius " + FormatValue(r) +
                        " m is outside the sample's radius bounds [" +
                        FormatValue(checks.radius_min) + ", " + FormatValue(checks.radius_max) +
                        "] m (+/- " + FormatValue(checks.radius_tolerance * 100.0) + " %)");
    }
    const Vec3& x = c.positions[k];
    const double allowed = checks.overlap_limit * r;
    const double lateral = std::hypot(x.x, x.y) + r - walls.lateral_radius;
    const double below = walls.bottom_z - (x.z - r);
    const double above = (x.z + r) - walls.top_z;
    const double worst = std::max(lateral, std::max(below, above));
    if (worst > allowed) {
      const char* wall = worst == lateral ? "the lateral wall (radius "
                         : worst == below ? "the bottom platen (z "
                                          : "the top platen (z ";
      const double at = worst == lateral ? walls.lateral_radius
                        : worst == below ? walls.bottom_z
                                         : walls.top_z;
      throw ConfigError(SphereAt(path, c, k) + "the sphere at (" + FormatValue(x.x) + ", " +
                        FormatValue(x.y) + ", " + FormatValue(x.z) + ") m, radius " +
                        FormatValue(r) + " m, reaches " + FormatValue(worst) + " m past " + wall +
                        FormatValue(at) + " m); at most " +
                        FormatValue(checks.overlap_limit * 100.0) + " % of its radius");
    }
  }
  CheckOverlaps(path, c, checks.overlap_limit);

  Packing p;
  p.positions = c.positions;
  p.radii = c.radii;
  for (Vec3& x : p.positions) x.z -= walls.bottom_z;
  p.particle_density = density;
  p.cylinder_radius = walls.lateral_radius;
  p.bottom_z = 0.0;
  p.top_z = walls.top_z - walls.bottom_z;
  p.porosity = PackingPorosity(p);
  p.porosity_generated = p.porosity;
  p.method = "file:" + PackingFormatName(format);
  if (contents_out != nullptr) *contents_out = std::move(c);
  return p;
}

std::string LiggghtsDataText(const Packing& p) {
  const double margin = 2.0 * *std::max_element(p.radii.begin(), p.radii.end());
  const double side = p.cylinder_radius + margin;
  std::string out =
      "LAMMPS data file written by triaxcal (atom_style granular: id type diameter density x y "
      "z ix iy iz, SI)\n\n";
  out += std::to_string(p.radii.size()) + " atoms\n1 atom types\n\n";
  out += Format17(-side) + " " + Format17(side) + " xlo xhi\n";
  out += Format17(-side) + " " + Format17(side) + " ylo yhi\n";
  out += Format17(p.bottom_z - margin) + " " + Format17(p.top_z + margin) + " zlo zhi\n\n";
  out += "Atoms # granular\n\n";
  for (std::size_t k = 0; k < p.radii.size(); ++k) {
    const Vec3& x = p.positions[k];
    out += std::to_string(k + 1) + " 1 " + Format17(2.0 * p.radii[k]) + " " +
           Format17(p.particle_density) + " " + Format17(x.x) + " " + Format17(x.y) + " " +
           Format17(x.z) + " 0 0 0\n";
  }
  return out;
}

std::string PackingCsvText(const Packing& p) {
  std::string out = std::string(kCsvHeader) + "\n";
  for (std::size_t k = 0; k < p.radii.size(); ++k) {
    const Vec3& x = p.positions[k];
    out += Format17(x.x * 1000.0) + "," + Format17(x.y * 1000.0) + "," + Format17(x.z * 1000.0) +
           "," + Format17(p.radii[k] * 1000.0) + "\n";
  }
  return out;
}

std::string YadeText(const Packing& p) {
  std::string out = "#format x_y_z_r\n";
  for (std::size_t k = 0; k < p.radii.size(); ++k) {
    const Vec3& x = p.positions[k];
    out += Format17(x.x) + " " + Format17(x.y) + " " + Format17(x.z) + " " + Format17(p.radii[k]) +
           "\n";
  }
  return out;
}

}  // namespace triaxcal::kernel
