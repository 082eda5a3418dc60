// Test main: resets every source of randomness before each test so that test
// order and filtering never change results.
#include <gtest/gtest.h>

#include <cstdlib>

namespace {

class SeedResetListener : public ::testing::EmptyTestEventListener {
  void OnTestStart(const ::testing::TestInfo& /*info*/) override { std::srand(0); }
};

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ::testing::UnitTest::GetInstance()->listeners().Append(new SeedResetListener);
  return RUN_ALL_TESTS();
}
