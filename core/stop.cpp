#include "stop.hpp"

#include <algorithm>
#include <atomic>

namespace compctl {
namespace {

// -1: no request; otherwise the signal that asked (0: a call). Lock-free, so that a signal handler may store it.
std::atomic<int> requested{-1};
static_assert(std::atomic<int>::is_always_lock_free);

}  // namespace

void request_stop(int signal) noexcept { requested.store(signal, std::memory_order_relaxed); }
bool stop_requested() noexcept { return requested.load(std::memory_order_relaxed) >= 0; }
int stop_signal() noexcept { return std::max(requested.load(std::memory_order_relaxed), 0); }
void clear_stop_request() noexcept { requested.store(-1, std::memory_order_relaxed); }

}  // namespace compctl
