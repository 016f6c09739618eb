#include "config/config.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace uavmec::config {
namespace {

using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using google::protobuf::Reflection;

class CollectErrors : public google::protobuf::io::ErrorCollector {
 public:
  explicit CollectErrors(std::string source) : source_(std::move(source)) {}
  void AddError(int line, int column, const std::string& message) override {
    if (!first_.empty()) return;
    std::ostringstream os;
    os << source_ << ":" << line + 1 << ":" << column + 1 << ": " << message;
    first_ = os.str();
  }
  const std::string& first() const { return first_; }

 private:
  std::string source_;
  std::string first_;
};

double NumericValue(const Message& m, const FieldDescriptor* f) {
  const Reflection* r = m.GetReflection();
  switch (f->cpp_type()) {
    case FieldDescriptor::CPPTYPE_DOUBLE:
      return r->GetDouble(m, f);
    case FieldDescriptor::CPPTYPE_FLOAT:
      return r->GetFloat(m, f);
    case FieldDescriptor::CPPTYPE_INT32:
      return r->GetInt32(m, f);
    case FieldDescriptor::CPPTYPE_INT64:
      return static_cast<double>(r->GetInt64(m, f));
    case FieldDescriptor::CPPTYPE_UINT32:
      return r->GetUInt32(m, f);
    case FieldDescriptor::CPPTYPE_UINT64:
      return static_cast<double>(r->GetUInt64(m, f));
    default:
      return 0;
  }
}

bool IsNumeric(const FieldDescriptor* f) {
  switch (f->cpp_type()) {
    case FieldDescriptor::CPPTYPE_DOUBLE:
    case FieldDescriptor::CPPTYPE_FLOAT:
    case FieldDescriptor::CPPTYPE_INT32:
    case FieldDescriptor::CPPTYPE_INT64:
    case FieldDescriptor::CPPTYPE_UINT32:
    case FieldDescriptor::CPPTYPE_UINT64:
      return true;
    default:
      return false;
  }
}

std::string Fail(const std::string& path, const std::string& what, double value) {
  std::ostringstream os;
  os.precision(17);
  os << "config: " << path << " " << what << " (got " << value << ")";
  return os.str();
}

// Walks the schema: the per-field options declared in config.proto and the X_min/X_max intervals.
void ValidateMessage(const Message& m, const std::string& prefix) {
  const Descriptor* d = m.GetDescriptor();
  for (int i = 0; i < d->field_count(); ++i) {
    const FieldDescriptor* f = d->field(i);
    const std::string path = prefix + f->name();
    if (f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
      ValidateMessage(m.GetReflection()->GetMessage(m, f), path + ".");
      continue;
    }
    if (!IsNumeric(f)) continue;
    const double v = NumericValue(m, f);
    if (!std::isfinite(v)) throw ConfigError(Fail(path, "must be finite", v));
    const auto& opts = f->options();
    if (opts.GetExtension(positive) && !(v > 0)) throw ConfigError(Fail(path, "must be > 0", v));
    if (opts.GetExtension(non_negative) && !(v >= 0)) {
      throw ConfigError(Fail(path, "must be >= 0", v));
    }
    if (opts.GetExtension(unit_interval) && !(v >= 0 && v <= 1)) {
      throw ConfigError(Fail(path, "must lie in [0, 1]", v));
    }
    const std::string& name = f->name();
    if (name.size() > 4 && name.compare(name.size() - 4, 4, "_min") == 0) {
      const std::string base = name.substr(0, name.size() - 4);
      if (const FieldDescriptor* g = d->FindFieldByName(base + "_max")) {
        const double hi = NumericValue(m, g);
        if (v > hi) {
          std::ostringstream os;
          os.precision(17);
          os << "config: interval " << prefix << base << " has " << path << " = " << v << " > "
             << prefix << g->name() << " = " << hi;
          throw ConfigError(os.str());
        }
      }
    }
  }
}

std::string FieldValue(const Message& m, const FieldDescriptor* f, int index) {
  std::string s;
  google::protobuf::TextFormat::PrintFieldValueToString(m, f, index, &s);
  return s;
}

bool FirstDifference(const Message& a, const Message& b, const std::string& prefix,
                     std::string* out) {
  const auto* d = a.GetDescriptor();
  const auto* ra = a.GetReflection();
  const auto* rb = b.GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const FieldDescriptor* f = d->field(i);
    const std::string path = prefix.empty() ? f->name() : prefix + "." + f->name();
    const bool is_message = f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE;
    if (f->is_repeated()) {
      const int na = ra->FieldSize(a, f), nb = rb->FieldSize(b, f);
      for (int j = 0; j < std::min(na, nb); ++j) {
        const std::string at = path + "[" + std::to_string(j) + "]";
        if (is_message) {
          if (FirstDifference(ra->GetRepeatedMessage(a, f, j), rb->GetRepeatedMessage(b, f, j), at,
                              out)) {
            return true;
          }
        } else if (FieldValue(a, f, j) != FieldValue(b, f, j)) {
          *out = at + " is " + FieldValue(a, f, j) + " here, " + FieldValue(b, f, j) +
                 " at the learner";
          return true;
        }
      }
      if (na != nb) {
        *out = path + " has " + std::to_string(na) + " entries here, " + std::to_string(nb) +
               " at the learner";
        return true;
      }
    } else if (is_message) {
      // GetMessage gives the default instance of an unset field, so unset and all-default match.
      if (FirstDifference(ra->GetMessage(a, f), rb->GetMessage(b, f), path, out)) return true;
    } else if (FieldValue(a, f, -1) != FieldValue(b, f, -1)) {
      *out = path + " is " + FieldValue(a, f, -1) + " here, " + FieldValue(b, f, -1) +
             " at the learner";
      return true;
    }
  }
  return false;
}

}  // namespace

void MaterializeDefaults(Message* message) {
  const Descriptor* d = message->GetDescriptor();
  const Reflection* r = message->GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const FieldDescriptor* f = d->field(i);
    if (f->is_repeated()) continue;
    switch (f->cpp_type()) {
      case FieldDescriptor::CPPTYPE_MESSAGE:
        MaterializeDefaults(r->MutableMessage(message, f));
        break;
      case FieldDescriptor::CPPTYPE_DOUBLE:
        r->SetDouble(message, f, r->GetDouble(*message, f));
        break;
      case FieldDescriptor::CPPTYPE_FLOAT:
        r->SetFloat(message, f, r->GetFloat(*message, f));
        break;
      case FieldDescriptor::CPPTYPE_INT32:
        r->SetInt32(message, f, r->GetInt32(*message, f));
        break;
      case FieldDescriptor::CPPTYPE_INT64:
        r->SetInt64(message, f, r->GetInt64(*message, f));
        break;
      case FieldDescriptor::CPPTYPE_UINT32:
        r->SetUInt32(message, f, r->GetUInt32(*message, f));
        break;
      case FieldDescriptor::CPPTYPE_UINT64:
        r->SetUInt64(message, f, r->GetUInt64(*message, f));
        break;
      case FieldDescriptor::CPPTYPE_BOOL:
        r->SetBool(message, f, r->GetBool(*message, f));
        break;
      case FieldDescriptor::CPPTYPE_ENUM:
        r->SetEnum(message, f, r->GetEnum(*message, f));
        break;
      case FieldDescriptor::CPPTYPE_STRING:
        r->SetString(message, f, r->GetString(*message, f));
        break;
    }
  }
}

RunConfig DefaultConfig() {
  RunConfig c;
  MaterializeDefaults(&c);
  return c;
}

void ValidateConfig(const RunConfig& c) {
  ValidateMessage(c, "");
  const Scenario& s = c.scenario();
  if (s.grid_rows() * s.grid_cols() != s.num_uavs()) {
    std::ostringstream os;
    os << "config: scenario.grid_rows x scenario.grid_cols = " << s.grid_rows() << " x "
       << s.grid_cols() << " does not tile scenario.num_uavs = " << s.num_uavs();
    throw ConfigError(os.str());
  }
  if (s.observed_uavs() < -1) {
    throw ConfigError(
        Fail("scenario.observed_uavs", "must be >= 0, or -1 for min(3, N - 1)", s.observed_uavs()));
  }
  if (c.ppo().minibatches() > c.run().replicas() * s.slots()) {
    throw ConfigError(Fail("ppo.minibatches", "must not exceed run.replicas x scenario.slots",
                           c.ppo().minibatches()));
  }
  // Deeper pipelines would only add policy lag: with one batch in flight beside the update, both
  // cores are already busy.
  if (c.run().sync_lag() > 1) {
    throw ConfigError(Fail("run.sync_lag", "must be 0 or 1", c.run().sync_lag()));
  }
  if (c.run().sync_lag() > c.ppo().max_policy_lag()) {
    throw ConfigError(Fail("run.sync_lag",
                           "must not exceed ppo.max_policy_lag (the learner would "
                           "drop every batch as stale)",
                           c.run().sync_lag()));
  }
  // The status topics list missing senders in a bounded sequence (kMaxSenders in the IDL).
  if (c.run().groups() > 64) {
    throw ConfigError(Fail("run.groups", "must be <= 64", c.run().groups()));
  }
  // A plan beyond the episode's end is clipped to it anyway: a larger value is a typo, and each
  // slot of horizon costs the Expert a pass over every pair of waypoints in reach. Only the
  // lookahead route reads it, so the default horizon does not refuse a short episode (slots: 1).
  if (c.expert().route() == Expert::ROUTE_LOOKAHEAD && c.expert().lookahead_slots() > s.slots()) {
    throw ConfigError(Fail("expert.lookahead_slots", "must not exceed scenario.slots",
                           c.expert().lookahead_slots()));
  }
  // log D is clipped below at reward_clip, -log(1 - D) above at -reward_clip: negative either way.
  if (c.gail().reward_clip() >= 0) {
    throw ConfigError(Fail("gail.reward_clip", "must be < 0", c.gail().reward_clip()));
  }
}

RunConfig ParseConfig(const std::string& text, const std::string& source) {
  RunConfig c;
  google::protobuf::TextFormat::Parser parser;
  CollectErrors errors(source);
  parser.RecordErrorsTo(&errors);
  if (!parser.ParseFromString(text, &c)) {
    throw ConfigError("config: " +
                      (errors.first().empty() ? source + ": parse error" : errors.first()));
  }
  MaterializeDefaults(&c);
  ValidateConfig(c);
  return c;
}

RunConfig LoadConfigFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError("config: cannot open " + path);
  std::ostringstream os;
  os << in.rdbuf();
  return ParseConfig(os.str(), path);
}

std::string ConfigToText(const RunConfig& c) {
  std::string out;
  google::protobuf::TextFormat::Printer printer;
  printer.PrintToString(c, &out);
  return out;
}

std::string ConfigToJson(const RunConfig& c) {
  std::string out;
  google::protobuf::util::JsonPrintOptions opts;
  opts.preserve_proto_field_names = true;
  (void)google::protobuf::util::MessageToJsonString(c, &out, opts);
  return out;
}

std::uint64_t ConfigHash(const RunConfig& c) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char ch : ConfigToText(c)) {
    h ^= ch;
    h *= 1099511628211ULL;
  }
  return h;
}

RunConfig RolloutPart(const RunConfig& c) {
  RunConfig r = c;
  r.clear_ppo();
  r.clear_gail();
  r.clear_mappo();
  r.clear_ddpg();
  // Workers learn the actor kind it implies from RunInfo, so a learner's --algo needs no other
  // config file.
  r.mutable_run()->clear_algorithm();
  r.mutable_run()->clear_episodes();
  r.mutable_run()->clear_name();
  r.mutable_run()->clear_checkpoint_every_updates();
  r.mutable_run()->clear_stall_timeout_s();
  r.mutable_run()->clear_on_contested();
  r.mutable_run()->clear_contest_grace_s();
  return r;
}

std::uint64_t RolloutConfigHash(const RunConfig& c) { return ConfigHash(RolloutPart(c)); }

std::string ConfigDifference(const RunConfig& mine, const RunConfig& learners) {
  std::string out;
  FirstDifference(mine, learners, "", &out);
  return out;
}

std::string RolloutMismatch(const RunConfig& mine, std::uint64_t learners_hash,
                            const RunConfig* learners, const std::string& unreadable) {
  if (RolloutConfigHash(mine) == learners_hash) return "";
  if (!learners) return "the learner's config text does not parse here (" + unreadable + ")";
  // A hash that its own text does not give was not computed by a learner of any build.
  if (RolloutConfigHash(*learners) != learners_hash) {
    return "the RunInfo's config hash does not match its own config text (a forged or corrupted "
           "RunInfo)";
  }
  const std::string diff = ConfigDifference(RolloutPart(mine), RolloutPart(*learners));
  return diff.empty() ? "hashes differ but no field does (a different build of config.proto?)"
                      : diff;
}

sim::SimParams ToSimParams(const RunConfig& c) {
  const Scenario& s = c.scenario();
  const Physics& ph = c.physics();
  const Reward& rw = c.reward();
  sim::SimParams p;
  p.area_m = s.area_m();
  p.grid_rows = s.grid_rows();
  p.grid_cols = s.grid_cols();
  p.num_uavs = s.num_uavs();
  p.num_sds = s.num_sds();
  p.slots = s.slots();
  p.slot_s = s.slot_s();
  p.altitude_m = s.altitude_m();
  p.max_flight_m = s.max_flight_m();
  p.uav_cpu_hz = s.uav_cpu_hz();
  p.sd_tx_power_w = s.sd_tx_power_w();
  p.task_bits_min = s.task_bits_min();
  p.task_bits_max = s.task_bits_max();
  p.cycles_per_bit_min = s.cycles_per_bit_min();
  p.cycles_per_bit_max = s.cycles_per_bit_max();
  p.deadline_s_min = s.deadline_s_min();
  p.deadline_s_max = s.deadline_s_max();
  p.coverage_radius_m = s.coverage_radius_m();
  p.max_served = s.max_served();
  p.observed_sds = s.observed_sds();
  p.observed_uavs = s.observed_uavs() >= 0 ? s.observed_uavs() : std::min(3, s.num_uavs() - 1);
  p.start = s.start() == START_UNIFORM ? sim::StartPosition::kUniform : sim::StartPosition::kCentre;
  p.free_flight = s.free_flight();
  p.expert_allocation = c.expert().kind() == Expert::EXPERT_REWARD_ALLOCATION
                            ? sim::ExpertAllocation::kRewardOptimal
                            : sim::ExpertAllocation::kProportionalToFmin;
  p.expert_route = c.expert().route() == Expert::ROUTE_LOOKAHEAD ? sim::ExpertRoute::kLookahead
                                                                 : sim::ExpertRoute::kGreedy;
  p.expert_lookahead_slots = c.expert().lookahead_slots();
  p.layout_seed = s.layout_seed();
  p.blade_power_w = ph.blade_power_w();
  p.induced_power_w = ph.induced_power_w();
  p.tip_speed_mps = ph.tip_speed_mps();
  p.hover_induced_velocity_mps = ph.hover_induced_velocity_mps();
  p.fuselage_drag_ratio = ph.fuselage_drag_ratio();
  p.air_density = ph.air_density();
  p.rotor_solidity = ph.rotor_solidity();
  p.rotor_disc_area_m2 = ph.rotor_disc_area_m2();
  p.los_c1 = ph.los_c1();
  p.los_c2 = ph.los_c2();
  p.carrier_hz = ph.carrier_hz();
  p.light_speed_mps = ph.light_speed_mps();
  p.path_loss_exponent = ph.path_loss_exponent();
  p.mu_los_db = ph.mu_los_db();
  p.mu_nlos_db = ph.mu_nlos_db();
  p.bandwidth_hz = ph.bandwidth_hz();
  p.noise_w = ph.noise_w();
  p.kappa = ph.kappa();
  p.fairness_lambda = rw.fairness_lambda();
  p.gamma_ref = rw.gamma_ref();
  p.weights = {rw.w_off(), rw.w_num(), rw.w_res(), rw.w_move(), rw.w_comp(), rw.w_u2u()};
  return p;
}

}  // namespace uavmec::config
