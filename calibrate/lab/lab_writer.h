// Writing a lab test in the triaxcal-lab-test/1 format (data/lab/README.md): the inverse of
// LoadLabTest, for tests that come from elsewhere (`triaxcal import-lab`).
#pragma once

#include <string>

#include "calibrate/lab/lab_data.h"

namespace triaxcal::calibrate {

struct LabTestTexts {
  std::string metadata_json;  // <test_id>.json
  std::string curve_csv;      // <test_id>.csv
};

// The two files of `test`: the metadata with every key (in the order of data/lab/README.md, so
// that a reader sees what was stated and what was not), curve_file "<test_id>.csv"; the curve
// with the columns the test has (its non-empty vectors, in format order), numbers to 12
// significant digits. `test.columns` must describe exactly those columns.
LabTestTexts FormatLabTest(const LabTest& test);

// Writes <dir>/<test_id>.json and <dir>/<test_id>.csv and returns the metadata's path. Before
// anything is written the texts are read back by ParseLabTest (so what is written is what
// `calibrate` and `predict` accept), and existing files are refused unless `replace`: both
// ConfigError, with nothing written. Then `dir` is created if needed and both files are written
// atomically (each to .tmp, then renamed; the curve first, so that the metadata, which names it,
// never appears without it).
std::string WriteLabTest(const LabTest& test, const std::string& dir, bool replace);

}  // namespace triaxcal::calibrate
