#pragma once
/// Fiber: a function run on a stack of its own, entered and left by the caller without a thread or a system
/// call per switch (NloptRun's hand-over, docs/nlopt.md). Not thread-safe; any thread may resume it, one at a time.
#include <cstddef>
#include <functional>
#include <memory>

namespace compctl {

class Fiber {
 public:
  /// The body runs on the fiber's stack from the first resume() on and hands control back with suspend().
  /// Throws std::system_error when the stack cannot be mapped.
  explicit Fiber(std::function<void()> body);
  /// Frees the stack. The body must have returned or never started (a suspended body cannot be unwound
  /// from outside: std::terminate).
  ~Fiber();
  Fiber(const Fiber&) = delete;
  Fiber& operator=(const Fiber&) = delete;

  /// Runs the body until it calls suspend() or returns. An exception the body lets out is caught on the
  /// fiber's stack and rethrown here (the body has then returned). Throws std::logic_error once finished().
  void resume();
  /// Only from inside the body: back to the caller of resume(), until the next resume(), which may come from
  /// another thread (so the body must not keep the address of a thread_local across this call).
  void suspend();
  /// True once the body has returned.
  bool finished() const;
  /// True once resume() has been called.
  bool started() const;

  /// The stack, the two jump buffers and the sanitizers' bookkeeping (fiber.cpp).
  struct State;

 private:
  std::unique_ptr<State> state_;
};

}  // namespace compctl
