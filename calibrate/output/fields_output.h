// Writers for the mesoscale field snapshots (kernel/measure/fields.h; docs/paper_facts.md: velocity
// field and contact-force chains at 0, 5, 10, 15 % axial strain), as CSV for scripts/plot/ and as
// legacy ASCII VTK polydata that ParaView opens. Like run_outputs, these writers convert SI to the
// output units (mm, mm/s, N); nothing else does.
//
// Layout, in a run's folder (<run>/fields/), one set per snapshot strain <s> (the requested
// strain in %, written with up to 6 significant digits: 0, 5, 10, 15, 2.5):
//   particles_<s>pct.csv   id, x_mm, y_mm, z_mm, radius_mm, vx_mm_s, vy_mm_s, vz_mm_s,
//                          ux_mm, uy_mm, uz_mm
//                          (one row per particle in id order; u = displacement since the start
//                          of shearing; the sample axis is z, centred on x = y = 0, bottom
//                          platen at z = 0 at the start of shearing)
//   contacts_<s>pct.csv    id1, id2, x1_mm, y1_mm, z1_mm, x2_mm, y2_mm, z2_mm, normal_force_N,
//                          shear_force_N, bonded
//                          (one row per force-carrying particle-particle contact; normal force
//                          compression positive, a bond in tension negative; shear force a
//                          magnitude; bonded 0 or 1)
//   particles_<s>pct.vtk   POLYDATA: one point (and one vertex cell) per particle, in mm; point
//                          arrays id, radius_mm, velocity_mm_s (3), displacement_mm (3)
//   contacts_<s>pct.vtk    POLYDATA: one line per contact between the two centres, in mm; cell
//                          arrays id1, id2, normal_force_N, shear_force_N, bonded
//   walls_<s>pct.json      the walls at that moment (calibrate/output/packing_output.h, WallsJson):
//                          lateral_radius_mm, bottom_z_mm, top_z_mm, height_mm
//   snapshots.csv          snapshot_pct, axial_strain_pct (the strain actually reached when the
//                          snapshot was taken: the first step at or past the requested one),
//                          particles, contacts
// The VTK files are "# vtk DataFile Version 3.0" ASCII (readable by ParaView and every VTK
// since 4.x). In ParaView: open particles_*.vtk, apply Glyph (Sphere, scale by radius_mm, factor
// 2) and colour by velocity_mm_s; open contacts_*.vtk and colour or Tube-scale by normal_force_N.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "calibrate/job/field_formats.h"
#include "kernel/measure/fields.h"

namespace triaxcal::calibrate {

// The file-name stem of a snapshot strain (fraction): 0.05 -> "5pct", 0.025 -> "2.5pct".
std::string SnapshotStem(double requested_strain);

// File contents, "\n" line ends. Numbers have 10 significant digits (positions to 1e-9 mm at the
// paper's sample size).
std::string ParticlesCsv(const kernel::FieldSnapshot& snapshot);
std::string ContactsCsv(const kernel::FieldSnapshot& snapshot);
// `title` becomes the VTK header's title line (newlines replaced, cut to 255 characters).
std::string ParticlesVtk(const kernel::FieldSnapshot& snapshot, const std::string& title);
std::string ContactsVtk(const kernel::FieldSnapshot& snapshot, const std::string& title);

// An on_snapshot callback for kernel::TriaxialOptions that writes each snapshot into `dir`
// (created at the first snapshot): the snapshot's files and snapshots.csv with one row per
// snapshot so far, all in one WriteFilesAtomically. The kernel calls it once per entry of
// `snapshot_strains` (ascending), which is how it knows the requested strain of each call. Copies
// of the callback share that counter, so give each run its own callback. Throws
// std::runtime_error naming the file on an I/O failure (the run then ends with the exception).
std::function<void(const kernel::FieldSnapshot&)> FieldSnapshotWriter(
    const std::string& dir, std::vector<double> snapshot_strains, const FieldFormats& formats);

}  // namespace triaxcal::calibrate
