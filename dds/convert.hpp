#pragma once
// Conversions every node needs at its edge: a 12-entry wire array (DofVec) to an Eigen vector,
// and a configuration time in seconds to the nanoseconds the dds/ waits take.

#include <chrono>
#include <cstddef>

#include <Eigen/Core>

namespace uvms::dds {

template <class A>
Eigen::Matrix<double, 12, 1> vec12(const A& a) {
  Eigen::Matrix<double, 12, 1> v;
  for (int i = 0; i < 12; ++i) v(i) = a[static_cast<std::size_t>(i)];
  return v;
}

inline std::chrono::nanoseconds seconds(double s) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(s));
}

}  // namespace uvms::dds
