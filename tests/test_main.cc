// main() of every test executable: initialise glog once (Ceres logs through
// it; docs/dependencies.md), then run the tests.
#include <glog/logging.h>
#include <gtest/gtest.h>

int main(int argc, char** argv) {
  google::InitGoogleLogging(argv[0]);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
