// A uniform grid of cubic cells over the particles' bounding box, used to find candidate contact
// pairs in O(N). A cell is at least as wide as the largest possible contact distance
// (2 r_max + skin), so every candidate of a particle is in its own or one of the 26 neighbouring
// cells.
#pragma once

#include <cstdint>
#include <vector>

#include "kernel/state/particles.h"

namespace triaxcal::kernel {

class CellGrid {
 public:
  // Bins the particles into cells no narrower than `min_cell_size` (m). Cells are enlarged where
  // needed so the grid never has more than a few cells per particle.
  void Build(const Particles& particles, double min_cell_size);

  // After the particles were permuted into the order items() lists them in (cell order), makes
  // the grid describe the permuted particles without binning again.
  void ApplyOrder();

  int nx() const { return nx_; }
  int ny() const { return ny_; }
  int nz() const { return nz_; }
  int cell_count() const { return nx_ * ny_ * nz_; }
  // Cell of a position; positions outside the binned box are clamped to the border cells.
  int CellOf(double x, double y, double z) const;
  void CellCoords(int cell, int* ix, int* iy, int* iz) const;
  // Particles in cell c are items()[cell_start()[c] .. cell_start()[c + 1]), in index order.
  const std::vector<std::int32_t>& cell_start() const { return cell_start_; }
  const std::vector<std::int32_t>& items() const { return items_; }
  const std::vector<std::int32_t>& cell_of_particle() const { return cell_of_particle_; }

 private:
  double origin_[3] = {0, 0, 0};
  double inv_cell_size_ = 1.0;
  int nx_ = 1, ny_ = 1, nz_ = 1;
  std::vector<std::int32_t> cell_start_, items_, cell_of_particle_;
  std::vector<std::int32_t> fill_;  // scratch of Build and ApplyOrder
};

}  // namespace triaxcal::kernel
