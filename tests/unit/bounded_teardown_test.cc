// A process whose run is done must end even when the DDS teardown after it hangs (Fast DDS
// 2.9.1's secured teardown deadlock): service::bounded_teardown (services/common/cli.h).
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <thread>

#include "aero/service/lifecycle.h"

namespace aero::service {
namespace {

TEST(BoundedTeardown, AHungTeardownEndsTheProcessWithTheRunsExitCode) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        run_main([] {
          const int code = bounded_teardown(7, 0.05);
          std::this_thread::sleep_for(std::chrono::seconds(30));  // a teardown that never ends
          return code;
        });
        std::exit(0);
      },
      testing::ExitedWithCode(7), "");  // the log line goes to stdout, not stderr
}

TEST(BoundedTeardown, ATeardownThatEndsInTimeLeavesTheExitToTheProcess) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        const int rc = run_main([] { return bounded_teardown(3, 0.05); });
        std::this_thread::sleep_for(std::chrono::milliseconds(300));  // past the limit
        std::exit(rc + 10);
      },
      testing::ExitedWithCode(13), "");
}

}  // namespace
}  // namespace aero::service
