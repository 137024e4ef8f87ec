#pragma once

// Degrees and radians. Angles are radians inside handbench; options, reports
// and exported files that speak degrees say so in their names (`_deg`) or
// headers (docs/conventions.md). This is the one conversion.

namespace hb {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kRadiansPerDegree = kPi / 180;
inline constexpr double kDegreesPerRadian = 180 / kPi;

constexpr double DegToRad(double degrees) { return degrees * kRadiansPerDegree; }
constexpr double RadToDeg(double radians) { return radians * kDegreesPerRadian; }

}  // namespace hb
