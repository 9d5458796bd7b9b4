// glibc's _FORTIFY_SOURCE turns siglongjmp into __longjmp_chk, which aborts a jump to another stack; hence
// the #undef before any include, and this file is kept out of the unity build and the precompiled headers
// (optimizers/CMakeLists.txt), where a header could come first.
#undef _FORTIFY_SOURCE
#include "fiber.hpp"

#include <setjmp.h>
#include <sys/mman.h>
#include <ucontext.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <exception>
#include <stdexcept>
#include <system_error>
#include <utility>

#if defined(__SANITIZE_ADDRESS__)
#define COMPCTL_FIBER_ASAN 1
#endif
#if defined(__SANITIZE_THREAD__)
#define COMPCTL_FIBER_TSAN 1
#endif
#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define COMPCTL_FIBER_ASAN 1
#endif
#if __has_feature(thread_sanitizer)
#define COMPCTL_FIBER_TSAN 1
#endif
#endif
#ifdef COMPCTL_FIBER_ASAN
#include <sanitizer/asan_interface.h>
#include <sanitizer/common_interface_defs.h>
#endif
#ifdef COMPCTL_FIBER_TSAN
#include <sanitizer/tsan_interface.h>
#endif

namespace compctl {

/// 256 KiB of stack under a PROT_NONE guard page (an overflow faults instead of corrupting memory): the most any
/// run of the NLopt tests used was 4.4 KiB, 6.4 KiB under ASan (every algorithm); only touched pages are committed.
constexpr std::size_t kStackBytes = 256 * 1024;

// The switches are sigsetjmp(buf, 0) / siglongjmp, which save and restore registers only: swapcontext() also
// saves and sets the signal mask, a system call each way (measured here: 15.5 us per round trip, against
// 0.2 us). The ucontext functions are used once per fiber, to enter the body on its stack.
struct Fiber::State {
  std::function<void()> body;
  void* mapping = nullptr;  // guard page + stack
  std::size_t mapping_bytes = 0;
  char* stack = nullptr;  // lowest address of the usable stack
  sigjmp_buf caller;      // where resume() was called
  sigjmp_buf fiber;       // where suspend() was called
  bool started = false;
  bool finished = false;
  std::exception_ptr error;  // what the body let out, for resume() to rethrow
  // ASan: the stack resume() was last called from (the fiber switches back to it); TSan: both fibers.
  const void* caller_stack = nullptr;
  std::size_t caller_stack_bytes = 0;
  void* tsan_fiber = nullptr;
  void* tsan_caller = nullptr;
};

namespace {

// The sanitizers must be told of every switch, or ASan reports the other stack's frames as overflows and
// TSan mixes the two call stacks. Before leaving a stack: fake_stack (ASan's stack-use-after-return frames
// of the side that leaves, kept until it is resumed; nullptr when it leaves for good), the stack entered and
// TSan's fiber of that side. After arriving: the fake stack saved when this side left, and where ASan puts
// the stack just left. Always inlined: TSan counts function entries and exits, and an exit after the switch
// would be counted on the other side.
[[gnu::always_inline]] inline void start_switch([[maybe_unused]] void** fake_stack, [[maybe_unused]] const void* bottom,
                                                [[maybe_unused]] std::size_t bytes, [[maybe_unused]] void* tsan_to) {
#ifdef COMPCTL_FIBER_ASAN
  __sanitizer_start_switch_fiber(fake_stack, bottom, bytes);
#endif
#ifdef COMPCTL_FIBER_TSAN
  __tsan_switch_to_fiber(tsan_to, 0);  // 0: the switch orders the two sides (happens-before)
#endif
}

[[gnu::always_inline]] inline void finish_switch([[maybe_unused]] void* fake_stack,
                                                 [[maybe_unused]] const void** from_bottom,
                                                 [[maybe_unused]] std::size_t* from_bytes) {
#ifdef COMPCTL_FIBER_ASAN
  __sanitizer_finish_switch_fiber(fake_stack, from_bottom, from_bytes);
#endif
}

// makecontext() passes int arguments only; the state of the fiber being started is handed over here instead,
// read by the body's first instruction on the same thread.
thread_local Fiber::State* starting = nullptr;

[[noreturn]] void trampoline() {
  Fiber::State& s = *starting;
  finish_switch(nullptr, &s.caller_stack, &s.caller_stack_bytes);
  try {
    s.body();
  } catch (...) {
    s.error = std::current_exception();  // nothing unwinds past this frame: it is the stack's first
  }
  s.finished = true;
  start_switch(nullptr, s.caller_stack, s.caller_stack_bytes, s.tsan_caller);
  siglongjmp(s.caller, 1);
}

}  // namespace

Fiber::Fiber(std::function<void()> body) : state_(std::make_unique<State>()) {
  const auto page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  State& s = *state_;
  s.body = std::move(body);
  s.mapping_bytes = page + kStackBytes;
  s.mapping = mmap(nullptr, s.mapping_bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_STACK, -1, 0);
  if (s.mapping == MAP_FAILED) throw std::system_error(errno, std::generic_category(), "Fiber: mmap of its stack");
  if (mprotect(s.mapping, page, PROT_NONE) != 0) {
    const int error = errno;
    munmap(s.mapping, s.mapping_bytes);
    throw std::system_error(error, std::generic_category(), "Fiber: guard page");
  }
  s.stack = static_cast<char*>(s.mapping) + page;
#ifdef COMPCTL_FIBER_TSAN
  s.tsan_fiber = __tsan_create_fiber(0);
#endif
}

Fiber::~Fiber() {
  State& s = *state_;
  if (s.started && !s.finished) std::terminate();
#ifdef COMPCTL_FIBER_TSAN
  __tsan_destroy_fiber(s.tsan_fiber);
#endif
#ifdef COMPCTL_FIBER_ASAN
  // Frames left by a jump may keep their redzones poisoned; memory mapped here later must not inherit them.
  ASAN_UNPOISON_MEMORY_REGION(s.stack, kStackBytes);
#endif
  munmap(s.mapping, s.mapping_bytes);
}

// The first resume() enters the body with setcontext(), from this frame: the fiber always comes back by
// siglongjmp() to s.caller, here, so no frame of ours is left behind on the caller's stack (ASan would keep its
// redzones poisoned).
void Fiber::resume() {
  State& s = *state_;
  if (s.finished) throw std::logic_error("Fiber::resume() after the body returned");
  ucontext_t entry;
  if (!s.started) {
    if (getcontext(&entry) != 0) std::abort();
    entry.uc_stack.ss_sp = s.stack;
    entry.uc_stack.ss_size = kStackBytes;
    entry.uc_link = nullptr;
    makecontext(&entry, &trampoline, 0);
  }
  void* fake_stack = nullptr;
#ifdef COMPCTL_FIBER_TSAN
  s.tsan_caller = __tsan_get_current_fiber();
#endif
  if (sigsetjmp(s.caller, 0) == 0) {
    start_switch(&fake_stack, s.stack, kStackBytes, s.tsan_fiber);
    if (!s.started) {
      s.started = true;
      starting = &s;
      setcontext(&entry);
      std::abort();  // setcontext() returns only on failure
    }
    siglongjmp(s.fiber, 1);
  }
  finish_switch(fake_stack, nullptr, nullptr);
  if (s.error) std::rethrow_exception(std::exchange(s.error, nullptr));
}

void Fiber::suspend() {
  State& s = *state_;
  void* fake_stack = nullptr;
  if (sigsetjmp(s.fiber, 0) == 0) {
    start_switch(&fake_stack, s.caller_stack, s.caller_stack_bytes, s.tsan_caller);
    siglongjmp(s.caller, 1);
  }
  finish_switch(fake_stack, &s.caller_stack, &s.caller_stack_bytes);
}

bool Fiber::finished() const { return state_->finished; }

bool Fiber::started() const { return state_->started; }

}  // namespace compctl
