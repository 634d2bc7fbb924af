// Writing result files so that a killed job never leaves a half-written one: every output of
// run, sweep, calibrate, predict and batch goes through these. No symbolic link is ever followed
// out of an output folder.
#pragma once

#include <string>
#include <vector>

namespace triaxcal::calibrate {

// A CSV cell of free text (RFC 4180): line breaks flattened to spaces, quoted when it holds a
// comma or a quote, quotes doubled.
std::string CsvTextCell(const std::string& text);

struct OutputFile {
  std::string path;
  std::string contents;
};

// Writes every file to "<path>.tmp", flushes and fsyncs it, then renames each onto its path. If
// any write fails, the .tmp files written so far are removed, no target is touched, and
// std::runtime_error names the file and the reason. No symbolic link is followed: a link in the
// place of a .tmp file is replaced, not written through (nor is one at the path: rename replaces
// the link itself).
void WriteFilesAtomically(const std::vector<OutputFile>& files);

// Writes `file` as WriteFilesAtomically does, but only if nothing has its path yet, decided
// atomically: returns false, writing nothing, when the path exists (a file, a folder or a link).
// Two processes that race to claim a folder by its first file cannot both win.
bool WriteNewFileAtomically(const OutputFile& file);

// Refuses (ConfigError "<command> --out <out>: <path> is a symbolic link ...") a folder to be
// resumed that holds a symbolic link anywhere below it: a link planted in place of an output
// (journal.jsonl, a log, a .tmp file) or of a folder (fit/, points/) would have the outputs
// written, appended or created outside --out. --out itself may be a link: the user chose it.
void RefuseSymbolicLinksInside(const std::string& command, const std::string& out);

}  // namespace triaxcal::calibrate
