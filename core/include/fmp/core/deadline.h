// A wall-clock deadline for cooperative stops: long work looks at it between its steps (OMPL's
// termination condition, the policy's calls, the best-of-N candidates, Ipopt's iterations).
#pragma once

#include <algorithm>
#include <chrono>
#include <limits>

namespace fmp {

class Deadline {
 public:
  using Clock = std::chrono::steady_clock;

  /// Never passes.
  Deadline() = default;
  explicit Deadline(Clock::time_point at) : at_(at) {}
  /// `seconds` after `from`; 1e9 s or more (+inf included) never passes.
  static Deadline after(double seconds, Clock::time_point from = Clock::now()) {
    if (!(seconds < 1e9)) return Deadline();
    return Deadline(
        from + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds)));
  }

  bool set() const { return at_ != Clock::time_point::max(); }
  bool passed() const { return set() && Clock::now() >= at_; }
  /// Seconds left, never below 0; +inf when not set.
  double remainingS() const {
    if (!set()) return std::numeric_limits<double>::infinity();
    return std::max(0.0, std::chrono::duration<double>(at_ - Clock::now()).count());
  }
  /// The earlier of this deadline and `other`.
  Deadline earliest(const Deadline& other) const { return Deadline(std::min(at_, other.at_)); }
  Clock::time_point at() const { return at_; }

 private:
  Clock::time_point at_{Clock::time_point::max()};
};

}  // namespace fmp
