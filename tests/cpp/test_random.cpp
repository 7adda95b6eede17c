#include <gtest/gtest.h>

#include <vector>

#include "sensorplan/random.hpp"

using namespace sensorplan;

TEST(RandomGenerator, UniformAndBelowAreInRangeAndUnbiased) {
  Random random(1);
  std::vector<int> counts(7, 0);
  double sum = 0;
  for (int i = 0; i < 70000; ++i) {
    const double u = random.uniform();
    ASSERT_TRUE(u >= 0.0 && u < 1.0);
    sum += u;
    ++counts[random.below(7)];
  }
  EXPECT_NEAR(sum / 70000, 0.5, 0.005);
  for (int c : counts) EXPECT_NEAR(c, 10000, 400);
}
