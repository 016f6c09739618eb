// Plain parameters of the simulator (docs/model.md sections 1, 2 and 6). The simulator knows
// nothing of protobuf: common/config converts a RunConfig into this struct once.
#pragma once

#include <array>
#include <cstdint>

namespace uavmec::sim {

enum class StartPosition { kCentre, kUniform };
// How the Expert splits the capacity left after every served SD has its f_min (ExpertPolicy).
enum class ExpertAllocation { kProportionalToFmin, kRewardOptimal };
// How the Expert picks its flight (expert.route).
enum class ExpertRoute { kGreedy, kLookahead };

struct SimParams {
  // Scenario (section 1).
  double area_m = 1000;
  int grid_rows = 2;
  int grid_cols = 2;
  int num_uavs = 4;
  int num_sds = 100;
  int slots = 30;
  double slot_s = 5;
  double altitude_m = 120;
  double max_flight_m = 150;
  double uav_cpu_hz = 2e10;
  double sd_tx_power_w = 0.1;
  double task_bits_min = 1e6, task_bits_max = 5e6;
  double cycles_per_bit_min = 500, cycles_per_bit_max = 1500;
  double deadline_s_min = 1, deadline_s_max = 5;
  double coverage_radius_m = 120;
  int max_served = 4;     // S
  int observed_sds = 10;  // K
  int observed_uavs = 3;  // q, already resolved from -1
  StartPosition start = StartPosition::kCentre;
  std::uint64_t layout_seed = 1;
  bool free_flight = false;  // flights clipped to the area instead of the UAV's cell

  // Physics (section 2).
  double blade_power_w = 79.8563;
  double induced_power_w = 88.6279;
  double tip_speed_mps = 120;
  double hover_induced_velocity_mps = 4.03;
  double fuselage_drag_ratio = 0.6;
  double air_density = 1.225;
  double rotor_solidity = 0.05;
  double rotor_disc_area_m2 = 0.503;
  double los_c1 = 9.61;
  double los_c2 = 0.16;
  double carrier_hz = 2e9;
  double light_speed_mps = 3e8;
  double path_loss_exponent = 2;
  double mu_los_db = 1;
  double mu_nlos_db = 20;
  double bandwidth_hz = 1e6;
  double noise_w = 1e-13;
  double kappa = 1e-28;

  // Reward (sections 3 and 6).
  double fairness_lambda = 1;
  double gamma_ref = 10;
  std::array<double, 6> weights = {100, 5, 20, 20, 10, 1};  // off, num, res, move, comp, u2u

  // The Expert (expert.kind, expert.route, expert.lookahead_slots).
  ExpertAllocation expert_allocation = ExpertAllocation::kProportionalToFmin;
  ExpertRoute expert_route = ExpertRoute::kGreedy;
  int expert_lookahead_slots = 2;

  double SubAreaWidth() const { return area_m / grid_cols; }
  double SubAreaHeight() const { return area_m / grid_rows; }
  double MaxSpeed() const { return max_flight_m / slot_s; }
  int AllocDim() const { return max_served + 1; }  // S slots plus the idle component
  // docs/model.md section 5: 3 + 7K + 3q.
  int ObsDim() const { return 3 + 7 * observed_sds + 3 * observed_uavs; }
};

}  // namespace uavmec::sim
