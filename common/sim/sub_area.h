// One UAV's sub-area, stepped for E replicas at once: the unit one rollout worker owns.
//
// A slot (docs/model.md section 3) is split where the other UAVs' positions are needed from
// outside:
//   Observe(all_positions)      o_t at p_t (needs the other UAVs' p_t)
//   Step(a1, a2)                connect, allocate, serve, fly: positions become p_{t+1}
//   FinishSlot(all_next)        U2U term and reward on p_{t+1}, then new tasks for slot t+1
// In one process a World exchanges positions between its sub-areas; across processes the rollout
// worker exchanges them over DDS. Positions of all N UAVs are passed as [uav][replica][x, y]
// doubles; this UAV's own entries are ignored.
//
// Everything is sized in the constructor: no step allocates. Randomness of replica r comes from a
// stream seeded by (run seed, episode id of r, uav), so an episode is the same whatever E is and
// wherever it runs.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "base/rng.h"
#include "sim/layout.h"
#include "sim/params.h"
#include "sim/physics.h"

namespace uavmec::sim {

// Indices of the normalised reward terms (docs/model.md section 6), also the order of
// SimParams::weights.
enum RewardTerm { kOff = 0, kNum, kRes, kMove, kComp, kU2u, kNumRewardTerms };

// The range of each observation component the simulator can produce (docs/model.md section 5):
// the position in the cell, the time, and each SD's and UAV's distance and counts in [0, 1]; the
// directions (cos, sin) in [-1, 1]. Receivers refuse an observation outside them.
struct ObservationRange {
  std::vector<float> lo, hi;  // SimParams::ObsDim() each
};
ObservationRange ObservationBounds(const SimParams& params);

// One connected SD in one slot, in allocation-slot order.
struct ConnectedSd {
  int sd = 0;  // global index into Layout::sds
  double bits = 0, cycles_per_bit = 0, deadline_s = 0;
  int b_before = 0;     // offloads of this SD earlier in the episode
  double f_hz = 0;      // allocated capacity a2_i f_max
  double f_min_hz = 0;  // +inf when infeasible
  double rate_bps = 0;
  bool served = false;
  double delay_s = 0;   // T_off, 0 when not served
  double e_comp_j = 0;  // 0 when not served
};

// What one replica's UAV did in the last slot: everything a trace shows.
struct SlotRecord {
  Point pos{}, next_pos{};
  std::array<float, 2> a1_raw{};
  double theta = 0, d_cmd = 0, distance = 0;
  std::vector<float> alloc;  // S + 1 fractions as given
  int num_connected = 0;
  std::vector<ConnectedSd> connected;  // capacity S; the first num_connected are valid
  double e_move = 0;
  std::array<double, kNumRewardTerms> terms{};
  double reward = 0;
};

// Per-episode objective figures of one UAV in one replica (docs/model.md section 4).
struct EpisodeStats {
  int offloads = 0, violations = 0;
  double fairness_total = 0;  // F_total
  double delay_total = 0;     // T_total
  double e_move = 0, e_comp = 0;
  double extrinsic_return = 0;
  double EnergyTotal() const { return e_move + e_comp; }
  // Average delay T_total / offloads; 0 for an episode without offloads.
  double AverageDelay() const { return offloads > 0 ? delay_total / offloads : 0.0; }
  EpisodeStats& operator+=(const EpisodeStats& o) {
    offloads += o.offloads;
    violations += o.violations;
    fairness_total += o.fairness_total;
    delay_total += o.delay_total;
    e_move += o.e_move;
    e_comp += o.e_comp;
    extrinsic_return += o.extrinsic_return;
    return *this;
  }
};

class SubAreaBatch {
 public:
  SubAreaBatch(const SimParams& params, const Layout& layout, int uav, int replicas);

  int uav() const { return uav_; }
  int replicas() const { return replicas_; }
  int obs_dim() const { return params_.ObsDim(); }
  int slot() const { return slot_; }
  bool Done() const { return slot_ >= params_.slots; }
  const SimParams& params() const { return params_; }
  const Bounds& bounds() const { return bounds_; }

  // Starts an episode in every replica. episode_ids[r] names replica r's episode.
  void Reset(std::uint64_t run_seed, const std::int64_t* episode_ids);

  // p_t of replica r (p_{t+1} once Step has run).
  const Point& position(int r) const { return pos_[r]; }

  // o_t of every replica into obs: obs_dim x E floats, column-major.
  void Observe(const double* all_positions, float* obs);

  // a1: 2 x E raw flight samples (clipped here), a2: (S+1) x E allocations; column-major.
  void Step(const float* a1, const float* a2);

  // Finishes the slot: reward (E) and normalised terms (6 x E, column-major) on p_{t+1}.
  void FinishSlot(const double* all_next_positions, float* reward, float* terms);

  const SlotRecord& record(int r) const { return records_[r]; }
  const EpisodeStats& stats(int r) const { return stats_[r]; }

  // What the heuristic expert reads: this sub-area's SDs (local index i is global sd_ids()[i]),
  // the current tasks and offload counts of replica r, and the slot's connected set.
  const std::vector<int>& sd_ids() const { return sd_ids_; }
  int num_sds() const { return static_cast<int>(sd_ids_.size()); }
  const Point& sd_position(int i) const { return sd_pos_[i]; }
  double task_bits(int r, int i) const { return bits_[r * num_sds() + i]; }
  double task_cycles_per_bit(int r, int i) const { return cpb_[r * num_sds() + i]; }
  double task_deadline(int r, int i) const { return deadline_[r * num_sds() + i]; }
  int offloads(int r, int i) const { return b_[r * num_sds() + i]; }
  // Connected SDs of replica r at p_t (local indices, nearest first) and their f_min.
  int NumConnected(int r);
  int ConnectedLocal(int r, int k);
  double ConnectedMinFrequency(int r, int k);

 private:
  // Distances, nearest-first order, rates and f_min at p_t; computed once per slot.
  void PrepareSlot();
  void DrawTasks(int r);

  SimParams params_;
  Channel channel_;
  int uav_, replicas_;
  Bounds bounds_;
  Bounds flight_bounds_;  // where a flight may end: bounds_, or the area with free_flight
  std::vector<int> sd_ids_;
  std::vector<Point> sd_pos_;
  int ranked_;  // how many nearest SDs get rates: max(K, S)

  // Derived constants of the normalisers.
  double p_max_speed_, comp_norm_, u2u_norm_, diag_, uav_dist_norm_;

  int slot_ = 0;
  bool prepared_ = false;
  std::vector<Rng> rng_;
  std::vector<Point> pos_;
  std::vector<double> bits_, cpb_, deadline_;  // [r][i]
  std::vector<int> b_;                         // [r][i]
  std::vector<double> dist_;                   // [r][i]
  std::vector<int> order_;                     // [r][i], nearest first
  std::vector<double> rate_, fmin_;            // [r][rank], first ranked_ ranks
  std::vector<int> num_connected_;             // [r]
  std::vector<int> other_order_;               // scratch for the q nearest UAVs
  std::vector<double> other_dist_;
  std::vector<SlotRecord> records_;
  std::vector<EpisodeStats> stats_;
};

}  // namespace uavmec::sim
