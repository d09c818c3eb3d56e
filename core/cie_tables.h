#pragma once
// Raw CIE tables compiled into the binary (see core/cie_tables.cpp); use core/spectrum.h for
// band-averaged versions.
namespace smokevis::cie {
extern const int kCmfCount;
extern const double kCmfNm[], kCmfX[], kCmfY[], kCmfZ[];
extern const int kD65Count;
extern const double kD65Nm[], kD65[];
}  // namespace smokevis::cie
