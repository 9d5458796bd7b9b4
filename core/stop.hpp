#pragma once
/// A request to stop every run at its next generation boundary: compctl makes one on SIGINT / SIGTERM, a library
/// user by calling request_stop(). run() then throws Interrupted, after its state callbacks saw the generation.
#include <stdexcept>

namespace compctl {

/// Asks every run loop of the process to stop at its next generation boundary. Async-signal-safe (one lock-free
/// atomic store). signal: the signal that asked (0: a plain call).
void request_stop(int signal = 0) noexcept;
/// true once request_stop() was called (and not withdrawn).
bool stop_requested() noexcept;
/// The signal given to request_stop(), 0 for a plain call or none.
int stop_signal() noexcept;
/// Withdraws the request: for a library user that goes on after an interruption, and for tests.
void clear_stop_request() noexcept;

/// Thrown by run() at the generation boundary after a stop request; a command adds what it wrote.
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace compctl
