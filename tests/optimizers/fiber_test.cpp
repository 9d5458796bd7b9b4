#include <gtest/gtest.h>

#include <compctl/optimizers/fiber.hpp>
#include <stdexcept>
#include <thread>
#include <vector>

namespace compctl {
namespace {

// The body keeps its place (locals on its own stack) across suspensions, whichever thread resumes it.
TEST(Fiber, ResumesWhereItLeftOffFromAnyThread) {
  std::vector<int> seen;
  Fiber* self = nullptr;
  Fiber fiber([&] {
    for (int i = 0; i < 100; ++i) {
      volatile int on_own_stack = i * 3;
      self->suspend();
      seen.push_back(static_cast<int>(on_own_stack));
    }
  });
  self = &fiber;
  EXPECT_FALSE(fiber.started());
  for (int i = 0; i < 50; ++i) fiber.resume();
  std::thread([&] {
    for (int i = 0; i < 50; ++i) fiber.resume();
  }).join();
  EXPECT_FALSE(fiber.finished());
  fiber.resume();
  EXPECT_TRUE(fiber.finished());
  ASSERT_EQ(seen.size(), 100u);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(seen[static_cast<std::size_t>(i)], i * 3);
  EXPECT_THROW(fiber.resume(), std::logic_error);
}

// An exception the body lets out is caught on the fiber's stack and rethrown by resume(); a fiber never
// started is destroyed without running its body.
TEST(Fiber, CarriesTheBodysExceptionToTheCaller) {
  Fiber* self = nullptr;
  Fiber fiber([&] {
    self->suspend();
    throw std::runtime_error("from the fiber");
  });
  self = &fiber;
  fiber.resume();
  try {
    fiber.resume();
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "from the fiber");
  }
  EXPECT_TRUE(fiber.finished());
  bool ran = false;
  {
    Fiber unused([&] { ran = true; });
  }
  EXPECT_FALSE(ran);
}

}  // namespace
}  // namespace compctl
