// Sine and cosine together, and the arctangent, for the kinematics' inner loops (fk.cpp, opw_ik.cpp,
// ur_ik.cpp, closed_form_ik.cpp): glibc's, one sincos call where both are needed. A port of fdlibm's
// kernels inlined here saved about a tenth of an IK's instructions, but copying a maths library
// into the project is not worth that.
#pragma once

#include <cmath>

namespace sensorplan::detail {

// s = sin(x), c = cos(x).
inline void sincos(double x, double& s, double& c) { ::sincos(x, &s, &c); }

inline double atan2(double y, double x) { return std::atan2(y, x); }

}  // namespace sensorplan::detail
