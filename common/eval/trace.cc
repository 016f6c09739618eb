#include "eval/trace.h"

#include <stdexcept>

namespace uavmec::eval {

TraceWriter::TraceWriter(const std::string& path)
    : file_(std::fopen(path.c_str(), "w")), path_(path) {
  if (!file_) throw std::runtime_error("cannot open trace file " + path);
}

TraceWriter::~TraceWriter() {
  if (file_) std::fclose(file_);
}

void TraceWriter::Emit() {
  const std::string& s = json_.str();
  if (std::fwrite(s.data(), 1, s.size(), file_) != s.size() || std::fputc('\n', file_) == EOF) {
    throw std::runtime_error("cannot write trace file " + path_);
  }
  json_.Clear();
}

void TraceWriter::WriteLayout(const config::RunConfig& config, const sim::SimParams& p,
                              const sim::Layout& layout, const sim::World& world) {
  Json& j = json_;
  j.BeginObject().Key("type").Str("layout");
  j.Key("area").Number(p.area_m).Key("rows").Int(p.grid_rows).Key("cols").Int(p.grid_cols);
  j.Key("T").Int(p.slots).Key("tau").Number(p.slot_s).Key("H").Number(p.altitude_m);
  j.Key("d_max").Number(p.max_flight_m).Key("f_max").Number(p.uav_cpu_hz);
  j.Key("P_t").Number(p.sd_tx_power_w);
  j.Key("D_min").Number(p.task_bits_min).Key("D_max").Number(p.task_bits_max);
  j.Key("C_min").Number(p.cycles_per_bit_min).Key("C_max").Number(p.cycles_per_bit_max);
  j.Key("deadline_min").Number(p.deadline_s_min).Key("deadline_max").Number(p.deadline_s_max);
  j.Key("R").Number(p.coverage_radius_m).Key("S").Int(p.max_served);
  j.Key("P_B").Number(p.blade_power_w).Key("P_I").Number(p.induced_power_w);
  j.Key("U_tip").Number(p.tip_speed_mps).Key("v0").Number(p.hover_induced_velocity_mps);
  j.Key("d0").Number(p.fuselage_drag_ratio).Key("rho").Number(p.air_density);
  j.Key("s").Number(p.rotor_solidity).Key("A").Number(p.rotor_disc_area_m2);
  j.Key("c1").Number(p.los_c1).Key("c2").Number(p.los_c2);
  j.Key("f_c").Number(p.carrier_hz).Key("c").Number(p.light_speed_mps);
  j.Key("alpha").Number(p.path_loss_exponent);
  j.Key("mu_los_db").Number(p.mu_los_db).Key("mu_nlos_db").Number(p.mu_nlos_db);
  j.Key("W").Number(p.bandwidth_hz).Key("sigma2").Number(p.noise_w).Key("kappa").Number(p.kappa);
  j.Key("lambda").Number(p.fairness_lambda).Key("gamma_ref").Number(p.gamma_ref);
  j.Key("weights").Numbers(p.weights.begin(), p.weights.end());
  j.Key("sds").BeginArray();
  for (const auto& sd : layout.sds) j.Point(sd[0], sd[1]);
  j.EndArray();
  j.Key("uav_start").BeginArray();
  for (int u = 0; u < world.num_uavs(); ++u) {
    const auto& pos = world.sub(u).position(0);
    j.Point(pos[0], pos[1]);
  }
  j.EndArray();
  j.Key("config").Raw(config::ConfigToJson(config));
  j.EndObject();
  Emit();
}

void TraceWriter::WriteSlot(std::int64_t episode, int slot, const sim::World& world, int r) {
  const int n = world.num_uavs();
  const double* next = world.positions();
  for (int u = 0; u < n; ++u) {
    const sim::SubAreaBatch& sub = world.sub(u);
    const sim::SlotRecord& rec = sub.record(r);
    const sim::Bounds& b = sub.bounds();
    Json& j = json_;
    j.BeginObject().Key("type").Str("step").Key("episode").Int(episode).Key("slot").Int(slot);
    j.Key("uav").Int(u);
    j.Key("pos").Point(rec.pos[0], rec.pos[1]);
    j.Key("next_pos").Point(rec.next_pos[0], rec.next_pos[1]);
    j.Key("sub_area").BeginArray().Number(b.x0).Number(b.y0).Number(b.x1).Number(b.y1).EndArray();
    j.Key("a1_raw").Numbers(rec.a1_raw.begin(), rec.a1_raw.end());
    j.Key("theta").Number(rec.theta).Key("d_cmd").Number(rec.d_cmd);
    j.Key("distance").Number(rec.distance);
    j.Key("alloc").Numbers(rec.alloc.begin(), rec.alloc.end());
    j.Key("connected").BeginArray();
    for (int k = 0; k < rec.num_connected; ++k) {
      const sim::ConnectedSd& c = rec.connected[k];
      j.BeginObject().Key("sd").Int(c.sd).Key("D").Number(c.bits).Key("C").Number(c.cycles_per_bit);
      j.Key("deadline").Number(c.deadline_s).Key("b_before").Int(c.b_before);
      j.Key("f").Number(c.f_hz).Key("f_min").Number(c.f_min_hz);  // null when infeasible
      j.Key("rate").Number(c.rate_bps).Key("served").Bool(c.served);
      j.Key("delay");
      if (c.served) {
        j.Number(c.delay_s);
      } else {
        j.Null();
      }
      j.Key("e_comp").Number(c.e_comp_j).EndObject();
    }
    j.EndArray();
    j.Key("e_move").Number(rec.e_move);
    j.Key("others_next_pos").BeginArray();
    for (int o = 0; o < n; ++o) {
      if (o == u) continue;
      const double* op = next + (static_cast<std::ptrdiff_t>(o) * world.replicas() + r) * 2;
      j.Point(op[0], op[1]);
    }
    j.EndArray();
    j.Key("reward").Number(rec.reward);
    j.Key("terms").BeginObject();
    static const char* kNames[] = {"off", "num", "res", "move", "comp", "u2u"};
    for (int t = 0; t < sim::kNumRewardTerms; ++t) j.Key(kNames[t]).Number(rec.terms[t]);
    j.EndObject().EndObject();
    Emit();
  }
}

void TraceWriter::WriteEpisode(std::int64_t episode,
                               const std::vector<sim::EpisodeStats>& per_uav) {
  sim::EpisodeStats total;
  for (const auto& s : per_uav) total += s;
  Json& j = json_;
  j.BeginObject().Key("type").Str("episode").Key("episode").Int(episode);
  j.Key("offloads").Int(total.offloads).Key("violations").Int(total.violations);
  j.Key("F_total").Number(total.fairness_total).Key("T_total").Number(total.delay_total);
  j.Key("E_total").Number(total.EnergyTotal()).Key("E_move").Number(total.e_move);
  j.Key("E_comp").Number(total.e_comp).EndObject();
  Emit();
}

}  // namespace uavmec::eval
