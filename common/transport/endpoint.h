// Typed writers and readers over the idlc-generated topic types (see topics.h for the types and
// their default QoS). Every DDS return code goes through Check, so failures surface as DdsError
// naming the call and the topic.
//
//   RunSession session("run42");
//   Writer<uavmec_PolicyWeights> weights(session.publisher());
//   Reader<uavmec_Trajectory> trajectories(session.subscriber());
//   trajectories.Take([&](const uavmec_Trajectory& t, const dds_sample_info_t&) { ... });
#pragma once

#include <dds/dds.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstring>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "base/clock.h"
#include "transport/check.h"
#include "transport/entity.h"
#include "transport/qos.h"
#include "transport/topics.h"

namespace uavmec::transport {

namespace internal {

// The participant that owns `entity` (a publisher or subscriber).
inline dds_entity_t ParticipantOf(dds_entity_t entity) {
  return Check(dds_get_participant(entity), "dds_get_participant");
}

template <typename T>
Entity CreateTopic(dds_entity_t participant) {
  // Creating a topic that the participant already has yields another handle to the same topic;
  // each endpoint owns its own, so endpoints can be destroyed in any order.
  return Entity(CheckEndpoint(dds_create_topic(participant, TopicTraits<T>::Descriptor(),
                                               TopicTraits<T>::kName, nullptr, nullptr),
                              std::string("dds_create_topic(") + TopicTraits<T>::kName + ")",
                              "using", TopicTraits<T>::kName));
}

// Polls `count()` until it reaches `target` or `timeout` passes. Polling (every 1 ms) rather than a
// status-condition waitset leaves the endpoint's status mask alone for the caller's own waitsets.
template <typename CountFn>
bool PollUntil(CountFn count, uint32_t target, dds_duration_t timeout) {
  // The process layer's one clock (base/clock.h): dds_time() is the wall clock, which may jump.
  const std::int64_t deadline =
      timeout >= DDS_INFINITY ? std::numeric_limits<std::int64_t>::max() : MonotonicNs() + timeout;
  for (;;) {
    if (count() >= target) return true;
    if (MonotonicNs() >= deadline) return false;
    dds_sleepfor(DDS_MSECS(1));
  }
}

}  // namespace internal

// A received sample copied out of the reader cache, owning what Cyclone allocated for its sequences
// (freed with DDS_FREE_CONTENTS on destruction). Move-only.
template <typename T>
class Sample {
  static_assert(std::is_trivially_copyable_v<T>, "idlc types are plain C structs");

 public:
  Sample() { std::memset(&data_, 0, sizeof(data_)); }
  ~Sample() { Free(); }
  Sample(Sample&& other) noexcept : info_(other.info_) { Steal(&other); }
  Sample& operator=(Sample&& other) noexcept {
    if (this != &other) {
      Free();
      info_ = other.info_;
      Steal(&other);
    }
    return *this;
  }
  Sample(const Sample&) = delete;
  Sample& operator=(const Sample&) = delete;

  const T& data() const { return data_; }
  const dds_sample_info_t& info() const { return info_; }
  // For Reader<T>::TakeCopies only: the zero-initialised struct Cyclone deserialises into.
  T* mutable_data() { return &data_; }
  void set_info(const dds_sample_info_t& info) { info_ = info; }

 private:
  void Free() noexcept { dds_sample_free(&data_, TopicTraits<T>::Descriptor(), DDS_FREE_CONTENTS); }
  // Takes over other's buffers and leaves it zeroed, so that its destructor frees nothing.
  void Steal(Sample* other) noexcept {
    std::memcpy(&data_, &other->data_, sizeof(data_));
    std::memset(&other->data_, 0, sizeof(other->data_));
  }

  T data_;
  dds_sample_info_t info_{};
};

// A writer of topic T in the publisher's partition. Move-only.
template <typename T>
class Writer {
 public:
  // Throws DdsError (e.g. INCONSISTENT_POLICY for a contradictory QoS).
  explicit Writer(const Publisher& publisher, const Qos& qos = TopicTraits<T>::WriterQos())
      : topic_(internal::CreateTopic<T>(internal::ParticipantOf(publisher.handle()))),
        writer_(CheckEndpoint(dds_create_writer(publisher.handle(), topic_.handle(),
                                                AnnouncingThisProcess(qos).get(), nullptr),
                              std::string("dds_create_writer(") + TopicTraits<T>::kName + ")",
                              "writing", TopicTraits<T>::kName)),
        write_what_(std::string("dds_write(") + TopicTraits<T>::kName + ")") {}

  // Publishes `sample` (serialised before returning, so storage bound with BindSequence may go
  // afterwards). Throws DdsError: BAD_PARAMETER for a sequence longer than its IDL bound, TIMEOUT
  // when a reliable reader's back-pressure lasted past kMaxBlockingTime (that sample was not sent).
  void Write(const T& sample) { Check(dds_write(writer_.handle(), &sample), write_what_); }

  // As Write, but a back-pressure timeout returns false instead of throwing; other errors throw.
  bool TryWrite(const T& sample) {
    const dds_return_t rc = dds_write(writer_.handle(), &sample);
    if (rc == DDS_RETCODE_TIMEOUT) return false;
    Check(rc, write_what_);
    return true;
  }

  // Readers currently matched (same topic, partition and compatible QoS).
  uint32_t MatchedReaders() const {
    dds_publication_matched_status_t status;
    Check(dds_get_publication_matched_status(writer_.handle(), &status),
          "dds_get_publication_matched_status");
    return status.current_count;
  }

  // Waits until at least `min_readers` readers are matched; false on timeout. Samples written to a
  // volatile topic before a reader matched are lost for it, hence this before the first write.
  bool WaitForMatch(dds_duration_t timeout, uint32_t min_readers = 1) const {
    return internal::PollUntil([this] { return MatchedReaders(); }, min_readers, timeout);
  }

  dds_entity_t handle() const { return writer_.handle(); }
  // The handle a reader's dds_sample_info_t.publication_handle names this writer by.
  dds_instance_handle_t instance_handle() const {
    dds_instance_handle_t ih = 0;
    Check(dds_get_instance_handle(writer_.handle(), &ih), "dds_get_instance_handle");
    return ih;
  }

 private:
  Entity topic_;  // declared first: deleted after the writer
  Entity writer_;
  std::string write_what_;
};

// A reader of topic T in the subscriber's partition. Move-only.
template <typename T>
class Reader {
 public:
  // Samples taken per dds_take call in Take.
  static constexpr size_t kTakeBatch = 16;

  explicit Reader(const Subscriber& subscriber, const Qos& qos = TopicTraits<T>::ReaderQos())
      : participant_(internal::ParticipantOf(subscriber.handle())),
        topic_(internal::CreateTopic<T>(participant_)),
        reader_(CheckEndpoint(
            dds_create_reader(subscriber.handle(), topic_.handle(), qos.get(), nullptr),
            std::string("dds_create_reader(") + TopicTraits<T>::kName + ")", "reading",
            TopicTraits<T>::kName)),
        condition_(Check(dds_create_readcondition(reader_.handle(), DDS_ANY_STATE),
                         "dds_create_readcondition")),
        waitset_(Check(dds_create_waitset(participant_), "dds_create_waitset")),
        take_what_(std::string("dds_take(") + TopicTraits<T>::kName + ")") {
    Check(dds_waitset_attach(waitset_.handle(), condition_.handle(), 0), "dds_waitset_attach");
  }

  // Takes up to `max_samples` samples and calls fn(const T&, const dds_sample_info_t&) for each one
  // with valid data, while it is on loan from the reader cache (no copy: do not keep references
  // past the call). Samples without data (dispose/unregister notices) are consumed without a call.
  // Returns the number of calls. Loans are returned even if fn throws.
  template <typename Fn>
  size_t Take(Fn&& fn, size_t max_samples = SIZE_MAX) {
    size_t calls = 0;
    size_t taken = 0;
    while (taken < max_samples) {
      void* samples[kTakeBatch] = {};
      dds_sample_info_t infos[kTakeBatch];
      const size_t want = std::min(kTakeBatch, max_samples - taken);
      const dds_return_t n =
          Check(dds_take(reader_.handle(), samples, infos, want, static_cast<uint32_t>(want)),
                take_what_);
      if (n == 0) break;
      const LoanGuard guard{reader_.handle(), samples, n};
      for (dds_return_t i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        fn(*static_cast<const T*>(samples[i]), infos[i]);
        ++calls;
      }
      taken += static_cast<size_t>(n);
      if (static_cast<size_t>(n) < want) break;
    }
    return calls;
  }

  // Takes up to `max_samples` samples and returns copies of those with valid data (the learner
  // keeps them beyond the take). Each copy owns its sequences.
  std::vector<Sample<T>> TakeCopies(size_t max_samples) {
    std::vector<Sample<T>> samples(max_samples);
    std::vector<void*> buffers(max_samples);
    std::vector<dds_sample_info_t> infos(max_samples);
    for (size_t i = 0; i < max_samples; ++i) buffers[i] = samples[i].mutable_data();
    std::vector<Sample<T>> valid;
    if (max_samples == 0) return valid;
    const dds_return_t n = Check(dds_take(reader_.handle(), buffers.data(), infos.data(),
                                          max_samples, static_cast<uint32_t>(max_samples)),
                                 take_what_);
    valid.reserve(static_cast<size_t>(n));
    for (dds_return_t i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      samples[i].set_info(infos[i]);
      valid.push_back(std::move(samples[i]));
    }
    return valid;
  }

  // Blocks until the reader holds at least one sample or `timeout` passes; true if it does.
  bool WaitForData(dds_duration_t timeout) {
    const dds_return_t n =
        Check(dds_waitset_wait(waitset_.handle(), nullptr, 0, timeout), "dds_waitset_wait");
    return n > 0;
  }

  // Writers currently matched (same topic, partition and compatible QoS).
  uint32_t MatchedWriters() const {
    dds_subscription_matched_status_t status;
    Check(dds_get_subscription_matched_status(reader_.handle(), &status),
          "dds_get_subscription_matched_status");
    return status.current_count;
  }

  // Waits until at least `min_writers` writers are matched; false on timeout.
  bool WaitForMatch(dds_duration_t timeout, uint32_t min_writers = 1) const {
    return internal::PollUntil([this] { return MatchedWriters(); }, min_writers, timeout);
  }

  // Alive/not-alive writer counts (a killed writer turns not-alive within ~0.3 s on topics with
  // kLivelinessLease). Reading resets the *_change fields.
  dds_liveliness_changed_status_t LivelinessChanged() const {
    dds_liveliness_changed_status_t status;
    Check(dds_get_liveliness_changed_status(reader_.handle(), &status),
          "dds_get_liveliness_changed_status");
    return status;
  }

  // A condition that triggers while the reader holds samples, to attach to a caller's WaitSet.
  dds_entity_t data_condition() const { return condition_.handle(); }
  dds_entity_t handle() const { return reader_.handle(); }

 private:
  // Returns a loan on scope exit. A failure here cannot be thrown from a destructor, and leaves
  // nothing to undo, so it is logged.
  struct LoanGuard {
    dds_entity_t reader;
    void** samples;
    dds_return_t count;
    ~LoanGuard() {
      const dds_return_t rc = dds_return_loan(reader, samples, count);
      if (rc < 0) spdlog::error("dds_return_loan: {}", dds_strretcode(rc));
    }
  };

  dds_entity_t participant_;  // not owned
  Entity topic_;              // members are deleted bottom-up: waitset, condition, reader, topic
  Entity reader_;
  Entity condition_;
  Entity waitset_;
  std::string take_what_;
};

}  // namespace uavmec::transport
