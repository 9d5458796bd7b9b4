#pragma once
/// The message layer under compctl's MPI work (MpiEvaluator, MpiUnitExecutor): the tags, byte buffers and the
/// polite wait of ranks that have nothing to do. Internal to core's MPI library; not installed.
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace compctl::mpi_protocol {

// Rank 0 -> worker: kTask (serial + description), kWork (a chunk of candidates), kUnit (a study's unit),
// kStop (exit code). Worker -> rank 0: kResult (the chunk's fitnesses, or the failure), kUnitResult. Between
// two ranks MPI keeps the order of messages, so a worker always holds the task of a chunk before the chunk.
enum Tag : int { kTask = 7101, kWork = 7102, kStop = 7103, kResult = 7104, kUnit = 7105, kUnitResult = 7106 };
// kUnit: the unit's index and its JSON description; kUnitResult: the index, a UnitStatus, then the result's
// JSON (kUnitOk) or the message.
enum UnitStatus : std::uint64_t { kUnitOk = 0, kUnitFailed = 1, kUnitInterrupted = 2 };

// Waiting: a short spin of probes and yields (cheap when another process wants the core), then sleeps
// doubling up to a limit, so that idle ranks of an oversubscribed node leave the cores to the busy ones.
// Every probe drives MPI's progress engine (a few microseconds of CPU), so the spin is short and rank 0
// sleeps longer when chunks are long: up to an eighth of a chunk's expected time, which delays only the
// last results of a batch (the workers hold the next chunk already).
inline constexpr auto kSpin = std::chrono::microseconds(100);
inline constexpr int kRankZeroMinSleepMicroseconds = 100;
inline constexpr int kRankZeroMaxSleepMicroseconds = 1000;
inline constexpr int kWorkerMaxSleepMicroseconds = 200;

using Clock = std::chrono::steady_clock;

class Backoff {
 public:
  explicit Backoff(int max_sleep_us) : max_sleep_us_(max_sleep_us) {}
  void reset() { sleeps_ = -1; }
  void wait() {
    if (sleeps_ < 0) {
      spin_end_ = Clock::now() + kSpin;
      sleeps_ = 0;
    }
    if (sleeps_ == 0 && Clock::now() < spin_end_) {
      std::this_thread::yield();
      return;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(std::min(max_sleep_us_, 1 << std::min(sleeps_, 20))));
    ++sleeps_;
  }

 private:
  int max_sleep_us_;
  int sleeps_ = -1;  // -1: the wait has not started
  Clock::time_point spin_end_;
};

// Byte buffers: fixed-size values copied in and out, so that a message is one MPI_BYTE transfer.
class Writer {
 public:
  template <class T>
  void put(const T& value) {
    const auto* p = reinterpret_cast<const char*>(&value);
    bytes_.insert(bytes_.end(), p, p + sizeof(T));
  }
  void put_doubles(const double* values, std::size_t n) {
    const auto* p = reinterpret_cast<const char*>(values);
    bytes_.insert(bytes_.end(), p, p + n * sizeof(double));
  }
  void put_text(const std::string& text) { bytes_.insert(bytes_.end(), text.begin(), text.end()); }
  std::vector<char>& bytes() { return bytes_; }

 private:
  std::vector<char> bytes_;
};

class Reader {
 public:
  explicit Reader(const std::vector<char>& bytes) : bytes_(bytes) {}
  template <class T>
  T get() {
    T value;
    need(sizeof(T));
    std::memcpy(&value, bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return value;
  }
  void get_doubles(double* out, std::size_t n) {
    need(n * sizeof(double));
    std::memcpy(out, bytes_.data() + at_, n * sizeof(double));
    at_ += n * sizeof(double);
  }
  std::string rest() {
    std::string text(bytes_.begin() + static_cast<std::ptrdiff_t>(at_), bytes_.end());
    at_ = bytes_.size();
    return text;
  }

 private:
  void need(std::size_t n) const {
    if (at_ + n > bytes_.size()) throw std::runtime_error("MPI: truncated message");
  }
  const std::vector<char>& bytes_;
  std::size_t at_ = 0;
};

inline std::string mpi_error_text(int code) {
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  MPI_Error_string(code, text, &length);
  return std::string(text, static_cast<std::size_t>(length));
}

inline std::string seconds_text(double seconds) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", seconds);
  return text;
}

}  // namespace compctl::mpi_protocol
