// Contested streams: a stream (one (group, uav)'s Trajectory or UavState, one UAV's
// ExpertSamples, a learner incarnation's weights or RunInfo) that two writers speak for at once.
// Plain DDS cannot tell the real writer from a stranger who speaks first (transport/ownership.h
// keeps the first one heard), so a process records the contest instead of deciding it: both
// writers named, the samples each sent and which were used, and the run's policy
// (run.on_contested: stop, the default, or flag) says what happens next (docs/operations.md,
// "Contested streams").
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace uavmec::transport {

// A writer as a reader can name it: the GUID of its participant (every DDS writer has one) and
// the process it announces (this project's writers put "<program>@host:pid" in their USER_DATA;
// another vendor's or a stranger's writer may announce nothing).
struct WriterName {
  std::string participant;  // 32 hex digits, or "" when the writer was no longer known
  std::string process;      // "" when not announced
  std::string Text() const;
};

// Looks `writer` up among the publications matched to `reader`. Never throws: a writer already
// gone is named by what is left ("an unknown writer").
WriterName NameWriter(dds_entity_t reader, dds_instance_handle_t writer);

// What a process announces in its writers' USER_DATA: "<program>@host:pid".
std::string ThisProcessName();

// One stream, by what its samples claim. `topic` is a topic name (a literal).
struct Stream {
  const char* topic;
  std::int64_t group = -1;   // -1: the topic has no group in its key
  std::int64_t uav = -1;     // -1: no uav either (RunInfo, a learner's weights)
  std::string Text() const;  // "Trajectory group 0 uav 2"
  bool operator<(const Stream& o) const;
};

// Per stream, per writer: samples seen and used; which streams are contested, in order.
class ContestLedger {
 public:
  // `stop`: run.on_contested is STOP, so StopBecause speaks once a stream is contested.
  // `grace_s` (run.contest_grace_s): how long a second writer may be refused as an impostor
  // before the stream counts as contested. A killed owner stays matched until its participant
  // lease ends (7-10 s at Cyclone's default), and its restarted successor is refused meanwhile;
  // the contest is a second writer that outlasts that.
  explicit ContestLedger(bool stop = true, double grace_s = 0) : stop_(stop), grace_s_(grace_s) {}

  // A sample of `stream` from a writer other than its live owner: true once the stream has had
  // one for longer than the grace (then MarkContested), false while it may still be a successor.
  bool SecondWriter(const Stream& stream);
  // The owner of `stream` is gone and another writer took it over: the grace starts again.
  void OwnerChanged(const Stream& stream) { second_since_ns_.erase(stream); }

  struct Writer {
    WriterName name;
    std::int64_t sent = 0;
    std::int64_t used = 0;
  };

  // Counts one sample of `stream` from `writer` (named on its first sample, while it is still
  // matched to `reader`).
  void Count(const Stream& stream, dds_entity_t reader, dds_instance_handle_t writer, bool used);
  // Marks `stream` contested; true the first time, when the caller applies the policy. `note`
  // describes a contest that is not one of samples counted here (a second learner incarnation).
  bool MarkContested(const Stream& stream, const std::string& note = "");

  bool any() const { return !contested_.empty(); }
  const std::vector<Stream>& contested() const { return contested_; }
  // The writers of `stream`, the first one heard first.
  std::vector<Writer> WritersOf(const Stream& stream) const;
  // "Trajectory group 0 uav 2 has 2 writers: A (sent 3, used 3) and B (sent 1, used 0)", or the
  // stream's note when it has one.
  std::string Describe(const Stream& stream) const;
  // The contested streams' names, comma-separated ("" when none): what a status topic carries.
  std::string ContestedList() const;
  // Every contested stream described, "contested: <Describe>; <Describe>" ("" when none).
  std::string DescribeAll() const;
  // DescribeAll under the STOP policy, "" under FLAG: why the process must stop.
  std::string StopBecause() const { return stop_ ? DescribeAll() : ""; }
  bool stops() const { return stop_; }

 private:
  struct Key {
    Stream stream;
    dds_instance_handle_t writer;
    bool operator<(const Key& o) const {
      if (stream < o.stream) return true;
      if (o.stream < stream) return false;
      return writer < o.writer;
    }
  };
  struct Entry {
    std::int64_t first_heard;  // for WritersOf's order
    Writer writer;
  };
  std::map<Key, Entry> writers_;
  bool stop_;
  double grace_s_;
  std::map<Stream, std::int64_t> second_since_ns_;  // first refused sample of a second writer
  std::vector<Stream> contested_;
  std::map<Stream, std::string> notes_;
};

}  // namespace uavmec::transport
