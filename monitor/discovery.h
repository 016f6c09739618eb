// What `uavmec_monitor list` shows: the participants of a domain (or of one run), where they run,
// and their readers and writers with the QoS that decide whether two endpoints match.
//
// The model (ParticipantInfo, Endpoint) is plain data, so the matching rules are unit-tested
// without DDS; Discover fills it from Cyclone's built-in topics (DCPSParticipant,
// DCPSPublication, DCPSSubscription), which list remote and local entities alike.
#pragma once

#include <dds/dds.h>

#include <string>
#include <vector>

namespace uavmec::monitor {

// The policies of one endpoint that take part in request/offered matching, plus its history.
struct EndpointQos {
  bool reliable = false;
  int durability =
      0;  // DDS_DURABILITY_* order: volatile < transient-local < transient < persistent
  bool keep_all = false;
  int depth = 1;
  double deadline_s = -1;  // -1: infinite
  int liveliness = 0;      // DDS_LIVELINESS_* order: automatic < manual by participant < by topic
  double lease_s = -1;     // -1: infinite
  bool exclusive_ownership = false;
};

struct Endpoint {
  bool writer = false;
  std::string topic, type;
  std::vector<std::string> partitions;  // empty: the default partition ""
  EndpointQos qos;
};

struct ParticipantInfo {
  std::string guid;     // 32 hex digits
  std::string host;     // Cyclone's __Hostname property ("?" if absent)
  std::string process;  // __ProcessName, without its directory
  long long pid = -1;   // __Pid
  std::string role;     // RoleOf(process)
  std::vector<Endpoint> endpoints;
};

// "learner", "worker", "expert", "monitor" for the uavmec processes (by executable name),
// "eval" etc. for the other uavmec tools, "other" for anything else.
std::string RoleOf(const std::string& process_name);

// Whether two endpoints' partition lists share a partition; names may hold the DDS wildcards
// '*' and '?' on either side, as Cyclone matches them.
bool PartitionsMatch(const std::vector<std::string>& a, const std::vector<std::string>& b);

// Why a writer and a reader of one topic in a common partition do not match by the DDS
// request/offered rules (reliability, durability, deadline, liveliness, ownership) or by type
// name; "" when they do.
std::string WhyIncompatible(const Endpoint& writer, const Endpoint& reader);

struct QosMismatch {
  std::string topic, writer_guid, reader_guid, why;
};
// Every writer/reader pair of the same topic in a common partition that does not match.
std::vector<QosMismatch> FindMismatches(const std::vector<ParticipantInfo>& participants);

// The participants with at least one endpoint in partition `run`, with only those endpoints;
// every participant when `run` is empty.
std::vector<ParticipantInfo> OfRun(const std::vector<ParticipantInfo>& participants,
                                   const std::string& run);

// The listing as text: a block per participant (role, process, host, pid, guid), a line per
// endpoint, then the mismatches (or "no QoS mismatch").
std::string FormatListing(const std::vector<ParticipantInfo>& participants,
                          const std::vector<QosMismatch>& mismatches);

// The same as one JSON object: {"participants": [{guid, host, process, pid, role, endpoints:
// [{kind, topic, type, partitions, reliability, durability, history, depth, deadline_s,
// lease_s}]}], "mismatches": [{topic, writer, reader, why}]} (-1: infinite or unset).
std::string ListingJson(const std::vector<ParticipantInfo>& participants,
                        const std::vector<QosMismatch>& mismatches);

// Reads the built-in topics of `participant`'s domain after waiting `wait_s` seconds for
// discovery; the monitor's own participant is left out. Throws transport::DdsError.
std::vector<ParticipantInfo> Discover(dds_entity_t participant, double wait_s);

}  // namespace uavmec::monitor
