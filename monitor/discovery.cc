#include "monitor/discovery.h"

#include <fnmatch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include <tuple>

#include "base/clock.h"
#include "monitor/take.h"
#include "process/process.h"
#include "transport/check.h"
#include "transport/entity.h"

namespace uavmec::monitor {
namespace {

std::string GuidText(const dds_guid_t& g) {
  char buf[33];
  for (int i = 0; i < 16; ++i) std::snprintf(buf + 2 * i, 3, "%02x", g.v[i]);
  return buf;
}

double Seconds(dds_duration_t d) { return d == DDS_INFINITY ? -1 : d * 1e-9; }

std::string Property(const dds_qos_t* qos, const char* name) {
  char* value = nullptr;
  if (!dds_qget_prop(qos, name, &value) || value == nullptr) return "";
  std::string s(value);
  dds_free(value);
  return s;
}

// Missing policies take the DDS defaults (readers best-effort, writers reliable).
Endpoint ToEndpoint(const dds_builtintopic_endpoint_t& e, bool writer) {
  Endpoint out;
  out.writer = writer;
  out.topic = e.topic_name ? e.topic_name : "";
  out.type = e.type_name ? e.type_name : "";
  EndpointQos& q = out.qos;
  const dds_qos_t* qos = e.qos;
  dds_reliability_kind_t rel;
  dds_duration_t blocking;
  q.reliable =
      dds_qget_reliability(qos, &rel, &blocking) ? rel == DDS_RELIABILITY_RELIABLE : writer;
  dds_durability_kind_t dur;
  if (dds_qget_durability(qos, &dur)) q.durability = static_cast<int>(dur);
  dds_history_kind_t hist;
  int32_t depth = 1;
  if (dds_qget_history(qos, &hist, &depth)) {
    q.keep_all = hist == DDS_HISTORY_KEEP_ALL;
    q.depth = depth;
  }
  dds_duration_t deadline;
  if (dds_qget_deadline(qos, &deadline)) q.deadline_s = Seconds(deadline);
  dds_liveliness_kind_t live;
  dds_duration_t lease;
  if (dds_qget_liveliness(qos, &live, &lease)) {
    q.liveliness = static_cast<int>(live);
    q.lease_s = Seconds(lease);
  }
  dds_ownership_kind_t own;
  if (dds_qget_ownership(qos, &own)) q.exclusive_ownership = own == DDS_OWNERSHIP_EXCLUSIVE;
  uint32_t n = 0;
  char** names = nullptr;
  if (dds_qget_partition(qos, &n, &names)) {
    for (uint32_t i = 0; i < n; ++i) {
      out.partitions.emplace_back(names[i]);
      dds_free(names[i]);
    }
    dds_free(names);
  }
  return out;
}

// Calls fn(sample) for every alive instance of a built-in topic reader, taking them (the
// readers live for one Discover call).
template <typename T, typename Fn>
void TakeAlive(dds_entity_t reader, Fn&& fn) {
  TakeEach<T>(reader, [&](const T* sample, const dds_sample_info_t& info) {
    if (sample && info.instance_state == DDS_IST_ALIVE) fn(*sample);
  });
}

const char* DurabilityName(int d) {
  switch (d) {
    case DDS_DURABILITY_VOLATILE:
      return "volatile";
    case DDS_DURABILITY_TRANSIENT_LOCAL:
      return "transient-local";
    case DDS_DURABILITY_TRANSIENT:
      return "transient";
    default:
      return "persistent";
  }
}

std::string Duration(double s) {
  if (s < 0) return "inf";
  std::ostringstream o;
  o << s << " s";
  return o.str();
}

}  // namespace

std::string RoleOf(const std::string& process_name) {
  const std::string base = process_name.substr(process_name.find_last_of('/') + 1);
  static const std::map<std::string, std::string> roles = {
      {"uavmec_learner", "learner"}, {"uavmec_worker", "worker"}, {"uavmec_expert", "expert"},
      {"uavmec_monitor", "monitor"}, {"uavmec_eval", "eval"},     {"uavmec_compare", "compare"}};
  const auto it = roles.find(base);
  return it == roles.end() ? "other" : it->second;
}

bool PartitionsMatch(const std::vector<std::string>& a, const std::vector<std::string>& b) {
  static const std::vector<std::string> kDefault = {""};
  const auto& pa = a.empty() ? kDefault : a;
  const auto& pb = b.empty() ? kDefault : b;
  for (const auto& x : pa) {
    for (const auto& y : pb) {
      if (x == y || fnmatch(x.c_str(), y.c_str(), 0) == 0 || fnmatch(y.c_str(), x.c_str(), 0) == 0)
        return true;
    }
  }
  return false;
}

std::string WhyIncompatible(const Endpoint& w, const Endpoint& r) {
  if (w.type != r.type) return "type " + w.type + " offered, " + r.type + " requested";
  if (r.qos.reliable && !w.qos.reliable)
    return "reliability: best-effort offered, reliable requested";
  if (w.qos.durability < r.qos.durability) {
    return std::string("durability: ") + DurabilityName(w.qos.durability) + " offered, " +
           DurabilityName(r.qos.durability) + " requested";
  }
  if (r.qos.deadline_s >= 0 && (w.qos.deadline_s < 0 || w.qos.deadline_s > r.qos.deadline_s)) {
    return "deadline: " + Duration(w.qos.deadline_s) + " offered, " + Duration(r.qos.deadline_s) +
           " requested";
  }
  if (w.qos.liveliness < r.qos.liveliness) return "liveliness kind weaker than requested";
  if (r.qos.lease_s >= 0 && (w.qos.lease_s < 0 || w.qos.lease_s > r.qos.lease_s)) {
    return "liveliness lease: " + Duration(w.qos.lease_s) + " offered, " + Duration(r.qos.lease_s) +
           " requested";
  }
  if (w.qos.exclusive_ownership != r.qos.exclusive_ownership) return "ownership kinds differ";
  return "";
}

std::vector<QosMismatch> FindMismatches(const std::vector<ParticipantInfo>& participants) {
  std::vector<QosMismatch> out;
  for (const auto& pw : participants) {
    for (const auto& w : pw.endpoints) {
      if (!w.writer) continue;
      for (const auto& pr : participants) {
        for (const auto& r : pr.endpoints) {
          if (r.writer || r.topic != w.topic || !PartitionsMatch(w.partitions, r.partitions))
            continue;
          std::string why = WhyIncompatible(w, r);
          if (!why.empty()) out.push_back({w.topic, pw.guid, pr.guid, std::move(why)});
        }
      }
    }
  }
  return out;
}

std::vector<ParticipantInfo> OfRun(const std::vector<ParticipantInfo>& participants,
                                   const std::string& run) {
  if (run.empty()) return participants;
  std::vector<ParticipantInfo> out;
  for (const auto& p : participants) {
    ParticipantInfo kept = p;
    kept.endpoints.clear();
    for (const auto& e : p.endpoints) {
      // The run's partition, or one of its stream partitions ("<run>/g0", "<run>/u3").
      const bool in_run = std::any_of(
          e.partitions.begin(), e.partitions.end(),
          [&run](const std::string& part) { return part == run || part.rfind(run + "/", 0) == 0; });
      if (in_run) kept.endpoints.push_back(e);
    }
    if (!kept.endpoints.empty()) out.push_back(std::move(kept));
  }
  return out;
}

std::string FormatListing(const std::vector<ParticipantInfo>& participants,
                          const std::vector<QosMismatch>& mismatches) {
  std::ostringstream o;
  o << participants.size() << " participant" << (participants.size() == 1 ? "" : "s") << "\n";
  std::map<std::string, std::string> names;  // guid -> "role pid@host", for the mismatches
  for (const auto& p : participants) {
    names[p.guid] = p.role + " " + std::to_string(p.pid) + "@" + p.host;
    o << p.role << "  " << (p.process.empty() ? "?" : p.process) << "  host " << p.host << "  pid "
      << p.pid << "  guid " << p.guid << "\n";
    for (const auto& e : p.endpoints) {
      o << "  " << (e.writer ? "writer" : "reader") << "  " << e.topic << "  " << e.type << "  [";
      for (size_t i = 0; i < e.partitions.size(); ++i) o << (i ? "," : "") << e.partitions[i];
      o << "]  " << (e.qos.reliable ? "reliable" : "best-effort") << "  "
        << DurabilityName(e.qos.durability) << "  "
        << (e.qos.keep_all ? "keep-all" : "keep-last " + std::to_string(e.qos.depth));
      if (e.qos.deadline_s >= 0) o << "  deadline " << Duration(e.qos.deadline_s);
      if (e.qos.lease_s >= 0) o << "  lease " << Duration(e.qos.lease_s);
      o << "\n";
    }
  }
  if (mismatches.empty()) {
    o << "no QoS mismatch\n";
  } else {
    for (const auto& m : mismatches) {
      const auto name = [&](const std::string& g) {
        const auto it = names.find(g);
        return it == names.end() ? g : it->second;
      };
      o << "QoS mismatch on " << m.topic << ": writer of " << name(m.writer_guid) << ", reader of "
        << name(m.reader_guid) << ": " << m.why << "\n";
    }
  }
  return o.str();
}

std::string ListingJson(const std::vector<ParticipantInfo>& participants,
                        const std::vector<QosMismatch>& mismatches) {
  nlohmann::ordered_json out = {{"participants", nlohmann::ordered_json::array()},
                                {"mismatches", nlohmann::ordered_json::array()}};
  for (const auto& p : participants) {
    nlohmann::ordered_json endpoints = nlohmann::ordered_json::array();
    for (const auto& e : p.endpoints) {
      endpoints.push_back({{"kind", e.writer ? "writer" : "reader"},
                           {"topic", e.topic},
                           {"type", e.type},
                           {"partitions", e.partitions},
                           {"reliability", e.qos.reliable ? "reliable" : "best-effort"},
                           {"durability", DurabilityName(e.qos.durability)},
                           {"history", e.qos.keep_all ? "keep-all" : "keep-last"},
                           {"depth", e.qos.depth},
                           {"deadline_s", e.qos.deadline_s},
                           {"lease_s", e.qos.lease_s}});
    }
    out["participants"].push_back({{"guid", p.guid},
                                   {"host", p.host},
                                   {"process", p.process},
                                   {"pid", p.pid},
                                   {"role", p.role},
                                   {"endpoints", std::move(endpoints)}});
  }
  for (const auto& m : mismatches) {
    out["mismatches"].push_back(
        {{"topic", m.topic}, {"writer", m.writer_guid}, {"reader", m.reader_guid}, {"why", m.why}});
  }
  return out.dump() + "\n";
}

std::vector<ParticipantInfo> Discover(dds_entity_t participant, double wait_s) {
  const transport::Entity participants(transport::Check(
      dds_create_reader(participant, DDS_BUILTIN_TOPIC_DCPSPARTICIPANT, nullptr, nullptr),
      "dds_create_reader(DCPSParticipant)"));
  const transport::Entity publications(transport::Check(
      dds_create_reader(participant, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr),
      "dds_create_reader(DCPSPublication)"));
  const transport::Entity subscriptions(transport::Check(
      dds_create_reader(participant, DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, nullptr, nullptr),
      "dds_create_reader(DCPSSubscription)"));
  const std::int64_t until = MonotonicNs() + NsFromSeconds(wait_s);
  while (MonotonicNs() < until) {
    process::ThrowIfStopped();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  dds_guid_t own;
  transport::Check(dds_get_guid(participant, &own), "dds_get_guid");
  const std::string own_guid = GuidText(own);
  std::map<std::string, ParticipantInfo> by_guid;
  TakeAlive<dds_builtintopic_participant_t>(
      participants.handle(), [&](const dds_builtintopic_participant_t& p) {
        ParticipantInfo info;
        info.guid = GuidText(p.key);
        if (info.guid == own_guid) return;
        info.host = Property(p.qos, "__Hostname");
        if (info.host.empty()) info.host = "?";
        const std::string process = Property(p.qos, "__ProcessName");
        info.process = process.substr(process.find_last_of('/') + 1);
        info.role = RoleOf(info.process);
        const std::string pid = Property(p.qos, "__Pid");
        if (!pid.empty()) info.pid = std::atoll(pid.c_str());
        by_guid[info.guid] = std::move(info);
      });
  auto add_endpoints = [&](dds_entity_t reader, bool writer) {
    TakeAlive<dds_builtintopic_endpoint_t>(reader, [&](const dds_builtintopic_endpoint_t& e) {
      const auto it = by_guid.find(GuidText(e.participant_key));
      if (it != by_guid.end()) it->second.endpoints.push_back(ToEndpoint(e, writer));
    });
  };
  add_endpoints(publications.handle(), true);
  add_endpoints(subscriptions.handle(), false);
  std::vector<ParticipantInfo> out;
  for (auto& [guid, p] : by_guid) {
    std::sort(p.endpoints.begin(), p.endpoints.end(), [](const Endpoint& a, const Endpoint& b) {
      return a.writer != b.writer ? a.writer : a.topic < b.topic;
    });
    out.push_back(std::move(p));
  }
  std::sort(out.begin(), out.end(), [](const ParticipantInfo& a, const ParticipantInfo& b) {
    return std::tie(a.role, a.host, a.pid) < std::tie(b.role, b.host, b.pid);
  });
  return out;
}

}  // namespace uavmec::monitor
