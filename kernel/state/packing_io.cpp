#include "kernel/state/packing_io.h"

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <vector>

namespace triaxcal::kernel {
namespace {

constexpr char kMagic[8] = {'T', 'X', 'C', 'P', 'A', 'C', 'K', '1'};
constexpr std::uint32_t kVersion = 1;

template <typename T>
void Put(std::ofstream& out, const T& v) {
  out.write(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <typename T>
bool Get(std::ifstream& in, T* v) {
  return static_cast<bool>(in.read(reinterpret_cast<char*>(v), sizeof(T)));
}

}  // namespace

void SavePacking(const std::string& path, const Packing& p) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(path + ": cannot write packing");
    out.write(kMagic, sizeof(kMagic));
    Put(out, kVersion);
    const std::uint64_t n = p.radii.size();
    Put(out, n);
    for (double v : {p.particle_density, p.cylinder_radius, p.bottom_z, p.top_z,
                     p.generation_friction, p.confining_stress, p.porosity, p.porosity_generated}) {
      Put(out, v);
    }
    Put(out, static_cast<std::int64_t>(p.generation_steps));
    Put(out, static_cast<std::int64_t>(p.consolidation_steps));
    for (std::uint64_t k = 0; k < n; ++k) {
      Put(out, p.positions[k].x);
      Put(out, p.positions[k].y);
      Put(out, p.positions[k].z);
      Put(out, p.radii[k]);
    }
    out.flush();
    if (!out) throw std::runtime_error(path + ": error while writing packing");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    throw std::runtime_error(path + ": cannot rename " + tmp);
  }
}

Packing LoadPacking(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": no such packing file");
  char magic[sizeof(kMagic)];
  std::uint32_t version = 0;
  std::uint64_t n = 0;
  if (!in.read(magic, sizeof(magic)) || std::string(magic, sizeof(magic)) !=
                                            std::string(kMagic, sizeof(kMagic))) {
    throw std::runtime_error(path + ": not a triaxcal packing file");
  }
  if (!Get(in, &version) || version != kVersion) {
    throw std::runtime_error(path + ": unsupported packing format version " +
                             std::to_string(version));
  }
  if (!Get(in, &n) || n > 100000000) throw std::runtime_error(path + ": bad particle count");
  Packing p;
  double* fields[] = {&p.particle_density, &p.cylinder_radius, &p.bottom_z, &p.top_z,
                      &p.generation_friction, &p.confining_stress, &p.porosity,
                      &p.porosity_generated};
  for (double* f : fields) {
    if (!Get(in, f)) throw std::runtime_error(path + ": truncated packing header");
  }
  std::int64_t steps[2];
  if (!Get(in, &steps[0]) || !Get(in, &steps[1])) {
    throw std::runtime_error(path + ": truncated packing header");
  }
  p.generation_steps = steps[0];
  p.consolidation_steps = steps[1];
  p.positions.resize(n);
  p.radii.resize(n);
  for (std::uint64_t k = 0; k < n; ++k) {
    if (!Get(in, &p.positions[k].x) || !Get(in, &p.positions[k].y) ||
        !Get(in, &p.positions[k].z) || !Get(in, &p.radii[k])) {
      throw std::runtime_error(path + ": truncated packing (particle " + std::to_string(k) +
                               " of " + std::to_string(n) + ")");
    }
  }
  char extra;
  if (in.read(&extra, 1)) throw std::runtime_error(path + ": trailing bytes after the packing");
  return p;
}

}  // namespace triaxcal::kernel
