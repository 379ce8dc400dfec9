#pragma once
// Two arrays of doubles with the same bits, element for element (the step backends' tests: a
// device's or its emulation's result against the CPU's).
#include <gtest/gtest.h>

#include <cstring>
#include <span>
#include <string>

namespace cascade::test {

inline void expect_same_bits(std::span<const double> a, std::span<const double> b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i)
    ASSERT_EQ(std::memcmp(&a[i], &b[i], sizeof(double)), 0) << what << " [" << i << "]: " << a[i] << " against " << b[i];
}

}  // namespace cascade::test
