#include "calibrate/output/fields_output.h"

#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <system_error>
#include <utility>

#include "calibrate/output/packing_output.h"
#include "calibrate/output/run_outputs.h"
#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

// --- Output unit conversions (SI -> the files' units). ------------------------------------------
double ToMillimetres(double metres) { return metres * 1000.0; }
double ToPercent(double fraction) { return fraction * 100.0; }

// 10 significant digits: 1e-9 mm at the paper's 40 mm, well below any displacement of interest.
void AppendNumber(std::string* out, double value) {
  char text[40];
  std::snprintf(text, sizeof text, "%.10g", value);
  *out += text;
}

void AppendMillimetres(std::string* out, const kernel::Vec3& v, char separator) {
  AppendNumber(out, ToMillimetres(v.x));
  *out += separator;
  AppendNumber(out, ToMillimetres(v.y));
  *out += separator;
  AppendNumber(out, ToMillimetres(v.z));
}

std::string VtkHeader(const std::string& title) {
  std::string line = title.substr(0, 255);
  for (char& c : line) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  return "# vtk DataFile Version 3.0\n" + line + "\nASCII\nDATASET POLYDATA\n";
}

// One scalar array of a POINT_DATA or CELL_DATA block.
template <typename Items, typename Get>
void AppendScalars(std::string* out, const char* name, const char* type, const Items& items,
                   Get get) {
  *out += std::string("SCALARS ") + name + " " + type + " 1\nLOOKUP_TABLE default\n";
  for (const auto& item : items) {
    AppendNumber(out, get(item));
    *out += '\n';
  }
}

template <typename Get>
void AppendVectors(std::string* out, const char* name, const std::vector<kernel::ParticleField>& p,
                   Get get) {
  *out += std::string("VECTORS ") + name + " double\n";
  for (const kernel::ParticleField& f : p) {
    AppendMillimetres(out, get(f), ' ');
    *out += '\n';
  }
}

}  // namespace

std::string SnapshotStem(double requested_strain) {
  char text[40];
  std::snprintf(text, sizeof text, "%.6gpct", ToPercent(requested_strain));
  return text;
}

std::string ParticlesCsv(const kernel::FieldSnapshot& snapshot) {
  std::string out = "id,x_mm,y_mm,z_mm,radius_mm,vx_mm_s,vy_mm_s,vz_mm_s,ux_mm,uy_mm,uz_mm\n";
  for (const kernel::ParticleField& p : snapshot.particles) {
    out += std::to_string(p.id) + ',';
    AppendMillimetres(&out, p.position, ',');
    out += ',';
    AppendNumber(&out, ToMillimetres(p.radius));
    out += ',';
    AppendMillimetres(&out, p.velocity, ',');  // m/s -> mm/s: the same factor
    out += ',';
    AppendMillimetres(&out, p.displacement, ',');
    out += '\n';
  }
  return out;
}

std::string ContactsCsv(const kernel::FieldSnapshot& snapshot) {
  std::string out =
      "id1,id2,x1_mm,y1_mm,z1_mm,x2_mm,y2_mm,z2_mm,normal_force_N,shear_force_N,bonded\n";
  for (const kernel::ContactField& c : snapshot.contacts) {
    out += std::to_string(c.id1) + ',' + std::to_string(c.id2) + ',';
    AppendMillimetres(&out, c.center1, ',');
    out += ',';
    AppendMillimetres(&out, c.center2, ',');
    out += ',';
    AppendNumber(&out, c.normal_force);
    out += ',';
    AppendNumber(&out, c.shear_force);
    out += c.bonded ? ",1\n" : ",0\n";
  }
  return out;
}

std::string ParticlesVtk(const kernel::FieldSnapshot& snapshot, const std::string& title) {
  const std::vector<kernel::ParticleField>& p = snapshot.particles;
  const std::string n = std::to_string(p.size());
  std::string out = VtkHeader(title);
  out += "POINTS " + n + " double\n";
  for (const kernel::ParticleField& f : p) {
    AppendMillimetres(&out, f.position, ' ');
    out += '\n';
  }
  // One vertex cell per point, so that ParaView draws the points before any filter.
  out += "VERTICES " + n + " " + std::to_string(2 * p.size()) + "\n";
  for (std::size_t i = 0; i < p.size(); ++i) out += "1 " + std::to_string(i) + "\n";
  out += "POINT_DATA " + n + "\n";
  AppendScalars(&out, "id", "int", p, [](const kernel::ParticleField& f) { return f.id; });
  AppendScalars(&out, "radius_mm", "double", p,
                [](const kernel::ParticleField& f) { return ToMillimetres(f.radius); });
  AppendVectors(&out, "velocity_mm_s", p,
                [](const kernel::ParticleField& f) { return f.velocity; });
  AppendVectors(&out, "displacement_mm", p,
                [](const kernel::ParticleField& f) { return f.displacement; });
  return out;
}

std::string ContactsVtk(const kernel::FieldSnapshot& snapshot, const std::string& title) {
  const std::vector<kernel::ContactField>& c = snapshot.contacts;
  std::string out = VtkHeader(title);
  out += "POINTS " + std::to_string(2 * c.size()) + " double\n";
  for (const kernel::ContactField& f : c) {
    AppendMillimetres(&out, f.center1, ' ');
    out += '\n';
    AppendMillimetres(&out, f.center2, ' ');
    out += '\n';
  }
  out += "LINES " + std::to_string(c.size()) + " " + std::to_string(3 * c.size()) + "\n";
  for (std::size_t k = 0; k < c.size(); ++k) {
    out += "2 " + std::to_string(2 * k) + " " + std::to_string(2 * k + 1) + "\n";
  }
  out += "CELL_DATA " + std::to_string(c.size()) + "\n";
  AppendScalars(&out, "id1", "int", c, [](const kernel::ContactField& f) { return f.id1; });
  AppendScalars(&out, "id2", "int", c, [](const kernel::ContactField& f) { return f.id2; });
  AppendScalars(&out, "normal_force_N", "double", c,
                [](const kernel::ContactField& f) { return f.normal_force; });
  AppendScalars(&out, "shear_force_N", "double", c,
                [](const kernel::ContactField& f) { return f.shear_force; });
  AppendScalars(&out, "bonded", "int", c,
                [](const kernel::ContactField& f) { return f.bonded ? 1 : 0; });
  return out;
}

std::function<void(const kernel::FieldSnapshot&)> FieldSnapshotWriter(
    const std::string& dir, std::vector<double> snapshot_strains, const FieldFormats& formats) {
  struct State {
    std::string dir;
    std::vector<double> strains;
    FieldFormats formats;
    std::size_t next = 0;
    std::string index = "snapshot_pct,axial_strain_pct,particles,contacts\n";
  };
  auto state = std::make_shared<State>();
  state->dir = dir;
  state->strains = std::move(snapshot_strains);
  state->formats = formats;
  return [state](const kernel::FieldSnapshot& snapshot) {
    // The kernel takes exactly one snapshot per requested strain.
    TRIAXCAL_CHECK(state->next < state->strains.size());
    const double requested = state->strains[state->next++];
    std::error_code error;
    std::filesystem::create_directories(state->dir, error);
    if (error) throw std::runtime_error("cannot create " + state->dir + ": " + error.message());
    const std::filesystem::path folder(state->dir);
    const std::string stem = SnapshotStem(requested);
    char strains[96];
    std::snprintf(strains, sizeof strains, " at %.6g %% axial strain (reached %.6g %%)",
                  ToPercent(requested), ToPercent(snapshot.axial_strain));
    auto titled = [&](const char* what) {
      return std::string("triaxcal ") + what + strains + "; lengths mm, velocities mm/s, forces N";
    };
    std::vector<OutputFile> files;
    if (state->formats.csv) {
      files.push_back({(folder / ("particles_" + stem + ".csv")).string(), ParticlesCsv(snapshot)});
      files.push_back({(folder / ("contacts_" + stem + ".csv")).string(), ContactsCsv(snapshot)});
    }
    if (state->formats.vtk) {
      files.push_back({(folder / ("particles_" + stem + ".vtk")).string(),
                       ParticlesVtk(snapshot, titled("particles"))});
      files.push_back({(folder / ("contacts_" + stem + ".vtk")).string(),
                       ContactsVtk(snapshot, titled("contacts"))});
    }
    char row[160];
    std::snprintf(row, sizeof row, "%.6g,%.10g,%zu,%zu\n", ToPercent(requested),
                  ToPercent(snapshot.axial_strain), snapshot.particles.size(),
                  snapshot.contacts.size());
    state->index += row;
    files.push_back(
        {(folder / ("walls_" + stem + ".json")).string(),
         WallsJson(snapshot.lateral_radius, snapshot.bottom_z, snapshot.top_z).dump(2) + "\n"});
    files.push_back({(folder / "snapshots.csv").string(), state->index});
    WriteFilesAtomically(files);
  };
}

}  // namespace triaxcal::calibrate
