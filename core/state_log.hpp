#pragma once
/// StateLog: implemented beside Optimizer by an optimiser whose state grows with every evaluation (NLopt's replay),
/// so that a checkpoint keeps that part in an append-only file and writes only what is new (linear overall).
#include <cstddef>
#include <string>
#include <vector>

namespace compctl {

class StateLog {
 public:
  virtual ~StateLog() = default;
  /// The entries so far.
  virtual std::size_t log_length() const = 0;
  /// Entry i (i < log_length()) as one line of compact JSON, without a newline.
  virtual std::string log_entry(std::size_t i) const = 0;
  /// From now on save_state() records only the entries' count ("log_length"), not the entries, and a later
  /// load_state() of such a state takes them from `entries` (it must hold that many, e.g. read back from the
  /// file). States with the entries inline still load.
  virtual void keep_log_outside(std::vector<std::string> entries) = 0;
};

}  // namespace compctl
