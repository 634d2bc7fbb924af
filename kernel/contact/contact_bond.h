// The linear contact bond of PFC 5 ("linearcbond"): a bonded contact carries tension (Fn < 0)
// and never slides. Tension above the tensile strength breaks it and zeroes both forces; a shear
// force above the shear strength breaks it and the contact goes on as frictional if it still
// overlaps (contact_law.h applies that). The bond's state is a flag in the contact history.
#pragma once

#include <cstdint>

namespace triaxcal::kernel {

// Strength of contact bonds, N. Used only for contacts whose history says "bonded".
struct BondStrength {
  double tensile = 0.0;
  double shear = 0.0;
};

// Bond breaks, by mode.
struct BondBreaks {
  long tensile = 0;
  long shear = 0;
};

enum class ContactEvent : std::uint8_t { kNone, kBondBrokeInTension, kBondBrokeInShear };

// One step of a bond's state, as doubles 0 or 1 combined by arithmetic: GCC vectorizes the SIMD
// pass's loop with these and not with the same logic written with bools.
struct BondStep {
  double bonded = 0.0;            // the bond holds after this step
  double broke_in_tension = 0.0;  // it broke in tension in this step
  double broke_in_shear = 0.0;    // it broke in shear in this step
};

struct LinearContactBond {
  double tensile_strength = 0.0;  // N
  double shear_strength2 = 0.0;   // the shear strength squared, N^2

  // `was_bonded` 0 or 1; `normal_force` the spring's, N (compressive positive); `shear2` the
  // squared trial shear force, N^2. Tension is checked first: a bond pulled apart does not also
  // break in shear.
  BondStep Step(double was_bonded, double normal_force, double shear2) const {
    BondStep s;
    s.broke_in_tension = -normal_force > tensile_strength ? was_bonded : 0.0;
    s.broke_in_shear = shear2 > shear_strength2 ? was_bonded - s.broke_in_tension : 0.0;
    s.bonded = was_bonded - s.broke_in_tension - s.broke_in_shear;
    return s;
  }
};

}  // namespace triaxcal::kernel
