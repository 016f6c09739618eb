#include "transport/entity.h"

#include <net/if.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <mutex>

#include "transport/check.h"
#include "transport/qos.h"
#include "uavmec.h"

namespace uavmec::transport {

Entity& Entity::operator=(Entity&& other) noexcept {
  if (this != &other) {
    Reset();
    handle_ = other.handle_;
    other.handle_ = 0;
  }
  return *this;
}

void Entity::Reset() noexcept {
  if (handle_ > 0) {
    const dds_return_t rc = dds_delete(handle_);
    // BAD_PARAMETER / ALREADY_DELETED: a parent was deleted first and took this entity with it.
    if (rc < 0 && rc != DDS_RETCODE_BAD_PARAMETER && rc != DDS_RETCODE_ALREADY_DELETED) {
      spdlog::warn("dds_delete({}): {}", handle_, dds_strretcode(rc));
    }
  }
  handle_ = 0;
}

namespace {

// Cyclone's own error lines while a participant is created, kept for the exception (a security
// refusal comes back as a bare "Error"; only its log line says which check failed) and still
// printed as Cyclone prints them.
struct CycloneErrors {
  std::mutex mutex;
  std::string last;
};

void KeepCycloneError(void* user, const dds_log_data_t* data) {
  // The message comes without Cyclone's header and, for these errors, without a newline.
  std::string text(data->message, data->size);
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  std::fprintf(stderr, "%s\n", text.c_str());
  // Some (an S/MIME verify error) span lines; the exception is one line.
  std::replace(text.begin(), text.end(), '\n', ' ');
  if ((data->priority & (DDS_LC_ERROR | DDS_LC_FATAL)) == 0) return;
  auto* errors = static_cast<CycloneErrors*>(user);
  const std::lock_guard<std::mutex> lock(errors->mutex);
  errors->last = std::move(text);
}

const char* EnvOr(const char* name, const char* otherwise) {
  const char* v = std::getenv(name);
  return v ? v : otherwise;
}

}  // namespace

// Cyclone reports a refused profile setting only as a bare "Error" code (its own line on stderr
// says which setting), so the exception names what an operator sets: the profile and the interface,
// and under DDS Security the identity and the PKI, with Cyclone's words for the failed check.
Participant::Participant(dds_domainid_t domain) {
  CycloneErrors errors;
  dds_set_log_sink(KeepCycloneError, &errors);
  const dds_entity_t handle = dds_create_participant(domain, nullptr, nullptr);
  dds_set_log_sink(nullptr, nullptr);
  if (handle < 0) {
    const char* uri = std::getenv("CYCLONEDDS_URI");
    const char* iface = std::getenv("UAVMEC_DDS_INTERFACE");
    const std::string on =
        domain == DDS_DOMAIN_DEFAULT ? "the default domain" : "domain " + std::to_string(domain);
    std::string what = "dds_create_participant on " + on +
                       " with CYCLONEDDS_URI=" + (uri ? uri : "(unset: Cyclone's defaults)") +
                       " and UAVMEC_DDS_INTERFACE=" + (iface ? iface : "(unset)");
    if (iface && *iface && if_nametoindex(iface) == 0) what += " (no such interface on this host)";
    const bool secure = (uri && std::string(uri).find("secure") != std::string::npos) ||
                        std::getenv("UAVMEC_DDS_IDENTITY") || std::getenv("UAVMEC_DDS_PKI");
    if (secure) {
      what += std::string(": DDS security refused this participant: check UAVMEC_DDS_IDENTITY=") +
              EnvOr("UAVMEC_DDS_IDENTITY", "(unset)") +
              " (cert.pem signed by the identity CA of UAVMEC_DDS_PKI=" +
              EnvOr("UAVMEC_DDS_PKI", "(unset)") +
              ", not expired, not revoked in its crl.pem; key.pem its key; permissions.p7s "
              "signed by its permissions CA, granting this certificate's subject this domain; "
              "docs/security.md)";
    }
    if (!errors.last.empty()) what += " (Cyclone: " + errors.last + ")";
    throw DdsError(handle, what);
  }
  entity_ = Entity(handle);
}

Publisher::Publisher(const Participant& participant, std::string_view partition)
    : partition_(partition) {
  const Qos qos = PartitionQos(partition);
  entity_ = Entity(Check(dds_create_publisher(participant.handle(), qos.get(), nullptr),
                         "dds_create_publisher"));
}

Subscriber::Subscriber(const Participant& participant, std::string_view partition)
    : partition_(partition) {
  const Qos qos = PartitionQos(partition);
  entity_ = Entity(Check(dds_create_subscriber(participant.handle(), qos.get(), nullptr),
                         "dds_create_subscriber"));
}

Subscriber::Subscriber(const Participant& participant, const RunAndStreams& run)
    : partition_(run.run) {
  PartitionQos(run.run);  // throws for a name that is not a run's
  Qos qos;
  const std::string streams = run.run + "/*";
  const char* names[] = {run.run.c_str(), streams.c_str()};
  dds_qset_partition(qos.get(), 2, names);
  entity_ = Entity(Check(dds_create_subscriber(participant.handle(), qos.get(), nullptr),
                         "dds_create_subscriber(run and streams)"));
}

Subscriber::Subscriber(const Participant& participant, AllRuns) : partition_("*") {
  Qos qos;
  dds_qset_partition1(qos.get(), "*");
  entity_ = Entity(Check(dds_create_subscriber(participant.handle(), qos.get(), nullptr),
                         "dds_create_subscriber(*)"));
}

RunSession::RunSession(std::string_view run_name, dds_domainid_t domain)
    : participant_(domain),
      publisher_(participant_, run_name),
      subscriber_(participant_, run_name) {}

WaitSet::WaitSet(const Participant& participant)
    : entity_(Check(dds_create_waitset(participant.handle()), "dds_create_waitset")) {}

void WaitSet::Attach(dds_entity_t condition, dds_attach_t token) {
  Check(dds_waitset_attach(entity_.handle(), condition, token), "dds_waitset_attach");
  ++attached_;
}

void WaitSet::Detach(dds_entity_t condition) {
  Check(dds_waitset_detach(entity_.handle(), condition), "dds_waitset_detach");
  --attached_;
}

std::vector<dds_attach_t> WaitSet::Wait(dds_duration_t timeout) {
  std::vector<dds_attach_t> triggered(attached_ == 0 ? 1 : attached_);
  const dds_return_t n =
      Check(dds_waitset_wait(entity_.handle(), triggered.data(), triggered.size(), timeout),
            "dds_waitset_wait");
  // n counts all triggered conditions, possibly more than fit; only the first size() are filled.
  triggered.resize(std::min<size_t>(static_cast<size_t>(n), triggered.size()));
  return triggered;
}

std::string ProcessId(const char* role) {
  char host[64] = "host";
  gethostname(host, sizeof host - 1);
  std::string id = std::string(role) + "@" + host + ":" + std::to_string(getpid());
  if (id.size() > uavmec_kMaxNameLength) id.resize(uavmec_kMaxNameLength);
  return id;
}

}  // namespace uavmec::transport
