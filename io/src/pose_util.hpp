// Internal: building validated poses from text numbers (matrices and quaternions).
#pragma once

#include <voxfuse/core/types.hpp>

#include <filesystem>
#include <string>

namespace voxfuse::io::detail {

/// Pose from the top 3x4 of a row-major matrix `m` (12 or 16 values). Checks finiteness, that the rotation is
/// orthonormal with det +1 (tolerance `kRotationTolerance`, then re-orthonormalised) and, for 16 values, that
/// the last row is 0 0 0 1. @throw voxfuse::Error "<file>: <where>: ..." otherwise.
Pose PoseFromRowMajor(const double* m, int count, const std::filesystem::path& file, const std::string& where);

/// Pose from translation and quaternion (any norm > 1e-9, normalised). @throw voxfuse::Error when degenerate.
Pose PoseFromTranslationQuaternion(double tx, double ty, double tz, double qx, double qy, double qz, double qw,
                                   const std::filesystem::path& file, const std::string& where);

/// Max |R^T R - I| accepted for a text rotation matrix (7-Scenes and KITTI files carry ~1e-7 rounding).
constexpr double kRotationTolerance = 1e-3;

/// "%.17g" formatting so written numbers read back bit-exactly.
std::string FormatExact(double value);

}  // namespace voxfuse::io::detail
