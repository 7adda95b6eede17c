// Sine, cosine and arctangent for the kinematics' inner loops (fk.cpp, opw_ik.cpp, ur_ik.cpp,
// closed_form_ik.cpp), inline: glibc's sincos and atan2 are out-of-line calls of ~150-200
// instructions each (correctly rounded paths), and a forward-kinematics pass or an IK branch is
// mostly those. These are the classic fdlibm algorithms (FreeBSD msun: k_sin.c, k_cos.c, s_atan.c,
// e_atan2.c, with their minimax coefficients; the medium-range Cody-Waite reduction of
// e_rem_pio2.c), accurate to about 1 ulp: tests/cpp/test_fk.cpp compares them with libm. Arguments
// beyond |x| >= 1e5 rad, and non-finite ones, go to libm.
//
// The method and coefficients come from fdlibm: Copyright (C) 1993 by Sun Microsystems, Inc. All
// rights reserved. Developed at SunPro, a Sun Microsystems, Inc. business. Permission to use, copy,
// modify, and distribute this software is freely granted, provided that this notice is preserved.
#pragma once

#include <cmath>

namespace sensorplan::detail {

namespace trig_kernel {

// sin on [-pi/4, pi/4] (k_sin.c), |error| < 1 ulp.
inline double sin_small(double x) {
  constexpr double S1 = -1.66666666666666324348e-01, S2 = 8.33333333332248946124e-03, S3 = -1.98412698298579493134e-04,
                   S4 = 2.75573137070700676789e-06, S5 = -2.50507602534068634195e-08, S6 = 1.58969099521155010221e-10;
  if (std::abs(x) < 7.450580596923828125e-9) return x;  // 2^-27: sin x = x to rounding (and -0 stays -0)
  const double z = x * x;
  const double r = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
  return x + z * x * (S1 + z * r);
}

// cos on [-pi/4, pi/4] (k_cos.c, with the w + ((1 - w) - z/2) split of 1 - z/2), |error| < 1 ulp.
inline double cos_small(double x) {
  constexpr double C1 = 4.16666666666666019037e-02, C2 = -1.38888888888741095749e-03, C3 = 2.48015872894767294178e-05,
                   C4 = -2.75573143513906633035e-07, C5 = 2.08757232129817482790e-09, C6 = -1.13596475577881948265e-11;
  const double z = x * x;
  const double r = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
  const double hz = 0.5 * z, w = 1.0 - hz;
  return w + (((1.0 - w) - hz) + z * r);
}

// atan on [0, inf] (s_atan.c): reduced to |t| < 7/16 about atan(1/2), atan(1), atan(3/2) or pi/2.
inline double atan_nonnegative(double x) {
  constexpr double atanhi[] = {4.63647609000806093515e-01, 7.85398163397448278999e-01, 9.82793723247329054082e-01,
                               1.57079632679489655800e+00};
  constexpr double atanlo[] = {2.26987774529616870924e-17, 3.06161699786838301793e-17, 1.39033110312309984516e-17,
                               6.12323399573676603587e-17};
  constexpr double aT[] = {3.33333333333329318027e-01,  -1.99999999998764832476e-01, 1.42857142725034663711e-01,
                           -1.11111104054623557880e-01, 9.09088713343650656196e-02,  -7.69187620504482999495e-02,
                           6.66107313738753120669e-02,  -5.83357013379057348645e-02, 4.97687799461593236017e-02,
                           -3.65315727442169155270e-02, 1.62858201153657823623e-02};
  if (x >= 7.378697629483820646e19) return atanhi[3] + atanlo[3];  // 2^66
  int id;
  if (x < 0.4375) {
    if (x < 7.450580596923828125e-9) return x;  // 2^-27
    id = -1;
  } else if (x < 1.1875) {
    if (x < 0.6875) {
      id = 0;
      x = (2.0 * x - 1.0) / (2.0 + x);
    } else {
      id = 1;
      x = (x - 1.0) / (x + 1.0);
    }
  } else if (x < 2.4375) {
    id = 2;
    x = (x - 1.5) / (1.0 + 1.5 * x);
  } else {
    id = 3;
    x = -1.0 / x;
  }
  const double z = x * x, w = z * z;
  const double s1 = z * (aT[0] + w * (aT[2] + w * (aT[4] + w * (aT[6] + w * (aT[8] + w * aT[10])))));
  const double s2 = w * (aT[1] + w * (aT[3] + w * (aT[5] + w * (aT[7] + w * aT[9]))));
  if (id < 0) return x - x * (s1 + s2);
  return atanhi[id] - ((x * (s1 + s2) - atanlo[id]) - x);
}

}  // namespace trig_kernel

// s = sin(x), c = cos(x).
inline void sincos(double x, double& s, double& c) {
  const double ax = std::abs(x);
  if (ax <= 0.785398163397448279) {
    s = trig_kernel::sin_small(x);
    c = trig_kernel::cos_small(x);
    return;
  }
  if (!(ax < 1e5)) {  // and NaN, inf
    s = std::sin(x);
    c = std::cos(x);
    return;
  }
  // x = k pi/2 + r, |r| <= pi/4 (to rounding): pi/2 in three parts of 33 bits, so k * part is exact
  // for |k| < 2^20 (e_rem_pio2.c).
  constexpr double invpio2 = 6.36619772367581382433e-01, pio2_1 = 1.57079632673412561417e+00,
                   pio2_2 = 6.07710050630396597660e-11, pio2_3 = 2.02226624871116645580e-21;
  const long long n = static_cast<long long>(x * invpio2 + (x >= 0.0 ? 0.5 : -0.5));
  const double k = static_cast<double>(n);
  const double r = ((x - k * pio2_1) - k * pio2_2) - k * pio2_3;
  const double sr = trig_kernel::sin_small(r), cr = trig_kernel::cos_small(r);
  switch (n & 3) {
    case 0:
      s = sr;
      c = cr;
      break;
    case 1:
      s = cr;
      c = -sr;
      break;
    case 2:
      s = -sr;
      c = -cr;
      break;
    default:
      s = -cr;
      c = sr;
      break;
  }
}

// atan2(y, x) (e_atan2.c's quadrants); zeros, infinities and NaN go to libm.
inline double atan2(double y, double x) {
  constexpr double pi = 3.1415926535897931160e+00, pi_lo = 1.2246467991473531772e-16;
  if (y == 0.0 || x == 0.0 || !std::isfinite(x) || !std::isfinite(y)) return std::atan2(y, x);
  const double z = trig_kernel::atan_nonnegative(std::abs(y) / std::abs(x));
  if (x > 0.0) return y > 0.0 ? z : -z;
  return y > 0.0 ? pi - (z - pi_lo) : (z - pi_lo) - pi;
}

}  // namespace sensorplan::detail
