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
  const int cells = cell_count();
  cell_start_.assign(cells + 1, 0);
  cell_of_particle_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& q = particles.position[i];
    const int c = CellOf(q.x, q.y, q.z);
    cell_of_particle_[i] = c;
    ++cell_start_[c + 1];
  }
  for (int c = 0; c < cells; ++c) cell_start_[c + 1] += cell_start_[c];
  items_.resize(n);
  std::vector<std::int32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) items_[fill[cell_of_particle_[i]]++] = static_cast<int>(i);
}

void CellGrid::ApplyOrder() {
  const std::vector<std::int32_t> order = items_;
  std::vector<std::int32_t> cells(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) {
    cells[k] = cell_of_particle_[order[k]];
    items_[k] = static_cast<std::int32_t>(k);
  }
  cell_of_particle_.swap(cells);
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
