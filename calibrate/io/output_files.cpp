#include "calibrate/io/output_files.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "calibrate/distributed/output_role.h"
#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

std::string ErrnoText() { return std::strerror(errno); }

// Writes `contents` to the temporary file `path`, a new file, flushed to disk. Throws on any
// failure. Whatever had the name before (a temporary left by a killed run, or a symbolic link
// planted there to redirect the write) is unlinked first, which removes a link, never its
// target, and the file is created with O_EXCL | O_NOFOLLOW: a link that appears between the two
// makes the open fail instead of being followed out of the output folder.
void WriteAndSync(const std::string& path, const std::string& contents) {
  if (::unlink(path.c_str()) != 0 && errno != ENOENT) {
    throw std::runtime_error("cannot replace " + path + ": " + ErrnoText());
  }
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot create " + path + ": " + ErrnoText());
  const char* data = contents.data();
  std::size_t left = contents.size();
  while (left > 0) {
    const ssize_t written = ::write(fd, data, left);
    if (written < 0 && errno == EINTR) continue;
    if (written <= 0) {
      const std::string reason = ErrnoText();
      ::close(fd);
      throw std::runtime_error("cannot write " + path + ": " + reason);
    }
    data += written;
    left -= static_cast<std::size_t>(written);
  }
  if (::fsync(fd) != 0) {
    const std::string reason = ErrnoText();
    ::close(fd);
    throw std::runtime_error("cannot flush " + path + ": " + reason);
  }
  if (::close(fd) != 0) throw std::runtime_error("cannot close " + path + ": " + ErrnoText());
}

}  // namespace

std::string CsvTextCell(const std::string& text) {
  std::string flat = text;
  for (char& c : flat) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  if (flat.find_first_of(",\"") == std::string::npos) return flat;
  std::string out = "\"";
  for (const char c : flat) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

void WriteFilesAtomically(const std::vector<OutputFile>& files) {
  // In an MPI job the other ranks compute the same outputs; rank 0 writes them.
  if (!distributed::ThisThreadWritesOutputs()) return;
  std::vector<std::string> temporaries;
  auto remove_temporaries = [&]() {
    for (const std::string& t : temporaries) ::unlink(t.c_str());
  };
  try {
    for (const OutputFile& file : files) {
      temporaries.push_back(file.path + ".tmp");
      WriteAndSync(temporaries.back(), file.contents);
    }
  } catch (...) {
    remove_temporaries();
    throw;
  }
  for (std::size_t i = 0; i < files.size(); ++i) {
    if (std::rename(temporaries[i].c_str(), files[i].path.c_str()) != 0) {
      const std::string reason = ErrnoText();
      for (std::size_t j = i; j < files.size(); ++j) ::unlink(temporaries[j].c_str());
      throw std::runtime_error("cannot rename " + temporaries[i] + " to " + files[i].path + ": " +
                               reason);
    }
  }
}

void RefuseSymbolicLinksInside(const std::string& command, const std::string& out) {
  std::error_code error;
  // The iterator does not descend into a linked folder; it lists the link, which is refused.
  for (auto it = std::filesystem::recursive_directory_iterator(out, error);
       !error && it != std::filesystem::recursive_directory_iterator(); it.increment(error)) {
    if (it->is_symlink(error)) {
      throw ConfigError(command + " --out " + out + ": " + it->path().string() +
                        " is a symbolic link; outputs are never written through one (remove it, "
                        "or choose a new --out)");
    }
  }
  if (error) {
    throw ConfigError(command + " --out " + out + ": cannot list: " + error.message());
  }
}

bool WriteNewFileAtomically(const OutputFile& file) {
  // Rank 0 claims the folder for the job; should it fail, it ends the job (AbortJob).
  if (!distributed::ThisThreadWritesOutputs()) return true;
  // A temporary name of this process, linked onto the target: link() fails with EEXIST when the
  // target exists (a file or a link), which rename() would silently replace.
  const std::string temporary = file.path + "." + std::to_string(::getpid()) + ".tmp";
  WriteAndSync(temporary, file.contents);
  const int linked = ::link(temporary.c_str(), file.path.c_str());
  const int link_errno = errno;
  ::unlink(temporary.c_str());
  if (linked == 0) return true;
  if (link_errno == EEXIST) return false;
  throw std::runtime_error("cannot create " + file.path + ": " + std::strerror(link_errno));
}

}  // namespace triaxcal::calibrate
