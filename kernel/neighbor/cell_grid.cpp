#include "kernel/neighbor/cell_grid.h"

#include <algorithm>
#include <cmath>

#include "kernel/core/error.h"

namespace triaxcal::kernel {

void CellGrid::Build(const Particles& particles, double min_cell_size) {
  TRIAXCAL_CHECK(min_cell_size > 0.0);
  const std::size_t n = particles.size();
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  if (n > 0) {
    const Vec3& p0 = particles.position[0];
    lo[0] = hi[0] = p0.x;
    lo[1] = hi[1] = p0.y;
    lo[2] = hi[2] = p0.z;
  }
  for (std::size_t i = 1; i < n; ++i) {
    const Vec3& q = particles.position[i];
    const double p[3] = {q.x, q.y, q.z};
    for (int d = 0; d < 3; ++d) {
      lo[d] = std::min(lo[d], p[d]);
      hi[d] = std::max(hi[d], p[d]);
    }
  }
  // Grow cells until there are at most ~4 per particle, so a sparse cloud cannot exhaust memory.
  double cell = min_cell_size;
  const double max_cells = 4.0 * static_cast<double>(std::max<std::size_t>(n, 1)) + 64.0;
  int dims[3];
  for (;;) {
    for (int d = 0; d < 3; ++d) dims[d] = static_cast<int>((hi[d] - lo[d]) / cell) + 1;
    if (static_cast<double>(dims[0]) * dims[1] * dims[2] <= max_cells) break;
    cell *= 1.25;
  }
  for (int d = 0; d < 3; ++d) origin_[d] = lo[d];
  inv_cell_size_ = 1.0 / cell;
  nx_ = dims[0];
  ny_ = dims[1];
  nz_ = dims[2];

  // Counting sort of particles by cell: stable, so each cell lists its particles in index order.
  // The loops go through raw pointers: through the member vectors GCC reloads their data
  // pointers after every int store (which it cannot tell from them), several times slower.
  const int cells = cell_count();
  cell_start_.assign(cells + 1, 0);
  cell_of_particle_.resize(n);
  items_.resize(n);
  fill_.resize(cells);
  std::int32_t* __restrict start = cell_start_.data();
  std::int32_t* __restrict cell_of = cell_of_particle_.data();
  std::int32_t* __restrict items = items_.data();
  std::int32_t* __restrict fill = fill_.data();
  const Vec3* __restrict position = particles.position.data();
  for (std::size_t i = 0; i < n; ++i) {
    const int c = CellOf(position[i].x, position[i].y, position[i].z);
    cell_of[i] = c;
    ++start[c + 1];
  }
  for (int c = 0; c < cells; ++c) start[c + 1] += start[c];
  std::copy(start, start + cells, fill);
  for (std::size_t i = 0; i < n; ++i) items[fill[cell_of[i]]++] = static_cast<std::int32_t>(i);
}

void CellGrid::ApplyOrder() {
  const std::size_t n = items_.size();
  fill_.resize(std::max(fill_.size(), n));
  std::int32_t* __restrict cells = fill_.data();  // the reordered cell of each particle
  std::int32_t* __restrict items = items_.data();
  const std::int32_t* __restrict cell_of = cell_of_particle_.data();
  for (std::size_t k = 0; k < n; ++k) {
    cells[k] = cell_of[items[k]];
    items[k] = static_cast<std::int32_t>(k);
  }
  std::copy(cells, cells + n, cell_of_particle_.begin());
}

int CellGrid::CellOf(double x, double y, double z) const {
  const double p[3] = {x, y, z};
  const int dims[3] = {nx_, ny_, nz_};
  int ix[3];
  for (int d = 0; d < 3; ++d) {
    const int k = static_cast<int>(std::floor((p[d] - origin_[d]) * inv_cell_size_));
    ix[d] = std::clamp(k, 0, dims[d] - 1);
  }
  return (ix[2] * ny_ + ix[1]) * nx_ + ix[0];
}

void CellGrid::CellCoords(int cell, int* ix, int* iy, int* iz) const {
  *ix = cell % nx_;
  *iy = (cell / nx_) % ny_;
  *iz = cell / (nx_ * ny_);
}

}  // namespace triaxcal::kernel
