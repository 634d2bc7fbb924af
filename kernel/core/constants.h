#pragma once

namespace triaxcal::kernel {

constexpr double kPi = 3.14159265358979323846;

}  // namespace triaxcal::kernel
