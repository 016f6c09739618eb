// Validation of inbound samples (docs/architecture.md "Validation"): lengths consistent
// with the declared dimensions and with the run's RunInfo, indices in range, no NaN/Inf. A sample
// that fails is dropped and counted by cause; these helpers say which cause and why, and never
// throw.
//
// What they do not know: policy versions (staleness is the learner's), the number of groups, and
// the nn library's parameter layout (they check the weights' shapes' ends, not the parameter
// count).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "sim/sub_area.h"
#include "transport/sequence.h"
#include "uavmec.h"

namespace uavmec::transport {

// Why a sample was rejected; one LearnerStatus counter per cause.
enum class RejectCause {
  kNone = 0,
  kDims,       // a dimension or sequence length disagrees with RunInfo or with the sample itself
  kRange,      // an index or flag outside its range (uav >= N, done not 0/1, ...)
  kNonFinite,  // NaN or Inf
};

// "ok", "dims", "range", "non_finite".
const char* RejectCauseName(RejectCause cause);

// Collects checks on one sample; the first failure wins and later checks are skipped, so a chain
// costs nothing after a failure and the message names the first problem.
//
//   SampleCheck check;
//   check.Equal("obs_dim", t.obs_dim, dims.obs_dim).Length("obs", t.obs, t.steps * t.obs_dim);
//   if (!check.ok()) drop(check.cause(), check.message());
class SampleCheck {
 public:
  bool ok() const { return cause_ == RejectCause::kNone; }
  RejectCause cause() const { return cause_; }
  // Empty when ok(), else e.g. "obs: length 100, expected 120".
  const std::string& message() const { return message_; }

  // Records `cause` with message "field: detail" unless a failure is already recorded.
  SampleCheck& Fail(RejectCause cause, std::string_view field, std::string_view detail);

  // kDims unless value == expected.
  SampleCheck& Equal(std::string_view field, uint64_t value, uint64_t expected);
  // kDims unless 1 <= value <= max (a dimension that must be positive and within its IDL bound).
  SampleCheck& Dim(std::string_view field, uint64_t value, uint64_t max);
  // kRange unless value < limit.
  SampleCheck& Below(std::string_view field, uint64_t value, uint64_t limit);

  // kDims unless the sequence has exactly `expected` elements and a buffer if it has any.
  template <typename Seq>
  SampleCheck& Length(std::string_view field, const Seq& seq, uint64_t expected) {
    if (!ok()) return *this;
    if (seq._length > 0 && seq._buffer == nullptr) return Fail(RejectCause::kDims, field, "null");
    if (seq._length != expected) {
      return Fail(
          RejectCause::kDims, field,
          "length " + std::to_string(seq._length) + ", expected " + std::to_string(expected));
    }
    return *this;
  }

  // kNonFinite if any element is NaN or +-Inf (floating-point sequences).
  template <typename Seq>
  SampleCheck& Finite(std::string_view field, const Seq& seq) {
    if (!ok()) return *this;
    const auto view = View(seq);
    for (size_t i = 0; i < view.size; ++i) {
      if (!std::isfinite(view[i])) {
        return Fail(RejectCause::kNonFinite, field, "element " + std::to_string(i) + " not finite");
      }
    }
    return *this;
  }

  // kRange if any element is outside {0, 1} (flag sequences such as done).
  // Each consecutive group of `width` elements is a point strictly inside the simplex: every
  // component > 0 and the sum within `tolerance` of 1 (a Dirichlet sample; a zero component
  // would make its log-prob -inf and poison the update).
  template <typename Seq>
  SampleCheck& Simplex(std::string_view field, const Seq& seq, uint64_t width, double tolerance) {
    if (!ok() || width == 0) return *this;
    const auto view = View(seq);
    for (size_t i = 0; i + width <= view.size; i += width) {
      double sum = 0;
      for (size_t k = 0; k < width; ++k) {
        if (!(view[i + k] > 0)) {
          return Fail(RejectCause::kRange, field, "element " + std::to_string(i + k) + " not > 0");
        }
        sum += view[i + k];
      }
      if (std::abs(sum - 1.0) > tolerance) {
        return Fail(RejectCause::kRange, field,
                    "point " + std::to_string(i / width) + " sums to " + std::to_string(sum));
      }
    }
    return *this;
  }
  // Every element in [lo, hi].
  template <typename Seq>
  SampleCheck& Within(std::string_view field, const Seq& seq, double lo, double hi) {
    if (!ok()) return *this;
    const auto view = View(seq);
    for (size_t i = 0; i < view.size; ++i) {
      if (!(view[i] >= lo && view[i] <= hi)) {
        return Fail(RejectCause::kRange, field,
                    "element " + std::to_string(i) + " outside [" + std::to_string(lo) + ", " +
                        std::to_string(hi) + "]");
      }
    }
    return *this;
  }
  // Rows of `lo.size()` elements, element k of each row in [lo[k] - tolerance, hi[k] + tolerance].
  template <typename Seq>
  SampleCheck& WithinRows(std::string_view field, const Seq& seq, const std::vector<float>& lo,
                          const std::vector<float>& hi, double tolerance) {
    if (!ok() || lo.empty()) return *this;
    const auto view = View(seq);
    const size_t width = lo.size();
    for (size_t i = 0; i < view.size; ++i) {
      const size_t k = i % width;
      if (!(view[i] >= lo[k] - tolerance && view[i] <= hi[k] + tolerance)) {
        return Fail(RejectCause::kRange, field,
                    "row " + std::to_string(i / width) + " component " + std::to_string(k) +
                        " is " + std::to_string(view[i]) + ", outside [" + std::to_string(lo[k]) +
                        ", " + std::to_string(hi[k]) + "]");
      }
    }
    return *this;
  }
  template <typename Seq>
  SampleCheck& Flags(std::string_view field, const Seq& seq) {
    if (!ok()) return *this;
    const auto view = View(seq);
    for (size_t i = 0; i < view.size; ++i) {
      if (view[i] != 0 && view[i] != 1) {
        return Fail(RejectCause::kRange, field, "element " + std::to_string(i) + " not 0/1");
      }
    }
    return *this;
  }

 private:
  RejectCause cause_ = RejectCause::kNone;
  std::string message_;
};

// The run's dimensions as the learner published them in RunInfo; every sample is checked against
// them.
struct RunDims {
  uint32_t num_uavs = 0;
  uint32_t obs_dim = 0;
  uint32_t flight_dim = 0;
  uint32_t alloc_dim = 0;
  uint32_t slots = 0;
  uint32_t replicas = 0;
  uint32_t actor_kind = 0;
  uint32_t flight_params = 0;  // of one actor, as every PolicyWeights must have
  uint32_t alloc_params = 0;

  static RunDims FromRunInfo(const uavmec_RunInfo& info);
  uint32_t steps() const { return slots * replicas; }
};

// RunInfo itself: protocol version equal to this build's, dimensions within the IDL bounds
// (kMaxUavs, kMaxObsDim, ..., slots x replicas <= kMaxSteps).
SampleCheck CheckRunInfo(const uavmec_RunInfo& info);

// What the simulator can produce in each observation component (sim::ObservationBounds, the
// model's section 5); empty: not checked. An observation a sender could not have made is refused
// with RejectCause::kRange.
using ObservationBounds = sim::ObservationRange;
// Float32 rounding of a feature computed in double stays inside its bound; this much more leaves
// room for another build's arithmetic and still refuses what the model cannot produce.
inline constexpr double kObservationTolerance = 1e-4;

// Trajectory: uav < num_uavs; replicas, dims and steps = replicas x slots as in `dims`; every
// sequence of the length its dims imply; floats finite; done flags 0/1; each observation inside
// `bounds`.
SampleCheck CheckTrajectory(const uavmec_Trajectory& t, const RunDims& dims,
                            const ObservationBounds& bounds = {});

// PolicyWeights: uav < num_uavs; actor_kind as RunInfo's; each shape has >= 2 widths, starts at
// obs_dim and ends at flight_dim / alloc_dim; exactly RunInfo's parameter counts, finite;
// obs_mean / obs_var of obs_dim, finite, var >= 0. All of it before a worker lets go of the
// weights it holds.
SampleCheck CheckPolicyWeights(const uavmec_PolicyWeights& w, const RunDims& dims);

// ExpertSamples: uav < num_uavs; dims as in `dims`; 1 <= count <= kMaxSteps; lengths count x dim;
// finite; each observation inside `bounds`.
SampleCheck CheckExpertSamples(const uavmec_ExpertSamples& e, const RunDims& dims,
                               const ObservationBounds& bounds = {});

// UavState: uav < num_uavs; replicas as in `dims`; slot <= slots; positions 2 x replicas, finite.
SampleCheck CheckUavState(const uavmec_UavState& s, const RunDims& dims);
// The rectangle a UAV's positions must lie in (its sub-area: the simulator never leaves it).
struct Box {
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;
};
// CheckUavState, then every (x, y) inside `box` (kRange otherwise).
SampleCheck CheckUavState(const uavmec_UavState& s, const RunDims& dims, const Box& box);

}  // namespace uavmec::transport
