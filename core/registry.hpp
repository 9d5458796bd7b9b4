#pragma once
/// Registry<Info>: named things (optimisers, tasks, sub-controllers, task families) that research code can add
/// to at run time; every member is safe to call from any thread.
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace compctl {

/// Infos by their key member (Info::name or Info::kind), each with a factory member `make`.
template <typename Info>
class Registry {
 public:
  /// key: the member that names an info; what: "register_task" and "a task", for the error messages.
  Registry(std::string Info::*key, std::string function, std::string noun, std::vector<Info> builtins = {})
      : key_(key), function_(std::move(function)), noun_(std::move(noun)) {
    for (Info& info : builtins) add(std::move(info));
  }

  /// Throws std::invalid_argument when the key is empty or taken or the factory missing.
  void add(Info info) {
    const std::string key = info.*key_;
    if (key.empty() || !info.make) throw std::invalid_argument(function_ + ": a name and a factory are required");
    std::lock_guard lock(mutex_);
    if (!by_key_.emplace(key, std::move(info)).second)
      throw std::invalid_argument(function_ + ": " + noun_ + " named '" + key + "' exists already");
  }

  /// Sorted by key.
  std::vector<Info> all() const {
    std::lock_guard lock(mutex_);
    std::vector<Info> infos;
    for (const auto& entry : by_key_) infos.push_back(entry.second);
    return infos;
  }

  /// The keys, sorted (for "did you mean" in errors).
  std::vector<std::string> keys() const {
    std::lock_guard lock(mutex_);
    std::vector<std::string> keys;
    for (const auto& entry : by_key_) keys.push_back(entry.first);
    return keys;
  }

  /// A copy of the info (so that its factory runs outside the lock), or nothing.
  std::optional<Info> find(const std::string& key) const {
    std::lock_guard lock(mutex_);
    const auto it = by_key_.find(key);
    if (it == by_key_.end()) return std::nullopt;
    return it->second;
  }

 private:
  std::string Info::*key_;
  std::string function_, noun_;
  mutable std::mutex mutex_;
  std::map<std::string, Info> by_key_;
};

}  // namespace compctl
