// The job's choice of file formats for field snapshots (test.field_formats); the writers are
// calibrate/output/fields_output.h.
#pragma once

namespace triaxcal::calibrate {

// Which files a snapshot is written as.
struct FieldFormats {
  bool csv = true;
  bool vtk = true;
};

}  // namespace triaxcal::calibrate
