#include "transport/contest.h"

#include <errno.h>

#include <algorithm>
#include <cstdio>
#include <cstring>

#include "base/clock.h"
#include "transport/entity.h"

namespace uavmec::transport {

std::string WriterName::Text() const {
  if (participant.empty()) return "an unknown writer";
  const std::string guid = "participant " + participant;
  return process.empty() ? guid + " (no process announced)" : process + " (" + guid + ")";
}

WriterName NameWriter(dds_entity_t reader, dds_instance_handle_t writer) {
  WriterName name;
  dds_builtintopic_endpoint_t* e = dds_get_matched_publication_data(reader, writer);
  if (e == nullptr) return name;
  char hex[2 * sizeof e->participant_key.v + 1];
  for (size_t i = 0; i < sizeof e->participant_key.v; ++i) {
    std::snprintf(hex + 2 * i, 3, "%02x", e->participant_key.v[i]);
  }
  name.participant = hex;
  void* data = nullptr;
  size_t size = 0;
  if (e->qos != nullptr && dds_qget_userdata(e->qos, &data, &size) && data != nullptr) {
    // Printable characters only: the text goes into logs and JSON as it is.
    const char* text = static_cast<const char*>(data);
    for (size_t i = 0; i < size && i < 128; ++i) {
      name.process += (text[i] >= 0x20 && text[i] < 0x7f) ? text[i] : '?';
    }
  }
  dds_free(data);
  dds_builtintopic_free_endpoint(e);
  return name;
}

std::string ThisProcessName() { return ProcessId(program_invocation_short_name); }

std::string Stream::Text() const {
  std::string s = topic;
  if (group >= 0) s += " group " + std::to_string(group);
  if (uav >= 0) s += " uav " + std::to_string(uav);
  return s;
}

bool Stream::operator<(const Stream& o) const {
  const int c = std::strcmp(topic, o.topic);
  if (c != 0) return c < 0;
  if (group != o.group) return group < o.group;
  return uav < o.uav;
}

void ContestLedger::Count(const Stream& stream, dds_entity_t reader, dds_instance_handle_t writer,
                          bool used) {
  const auto [it, first] = writers_.try_emplace(
      Key{stream, writer}, Entry{static_cast<std::int64_t>(writers_.size()), Writer{}});
  if (first) it->second.writer.name = NameWriter(reader, writer);
  ++it->second.writer.sent;
  if (used) ++it->second.writer.used;
}

bool ContestLedger::SecondWriter(const Stream& stream) {
  const auto [it, first] = second_since_ns_.try_emplace(stream, MonotonicNs());
  return SecondsSince(it->second) >= grace_s_;
}

bool ContestLedger::MarkContested(const Stream& stream, const std::string& note) {
  const bool already = std::any_of(contested_.begin(), contested_.end(),
                                   [&](const Stream& s) { return !(s < stream) && !(stream < s); });
  if (already) return false;
  contested_.push_back(stream);
  if (!note.empty()) notes_[stream] = note;
  return true;
}

std::vector<ContestLedger::Writer> ContestLedger::WritersOf(const Stream& stream) const {
  std::vector<const Entry*> found;
  for (auto it = writers_.lower_bound(Key{stream, 0});
       it != writers_.end() && !(stream < it->first.stream); ++it) {
    found.push_back(&it->second);
  }
  std::sort(found.begin(), found.end(),
            [](const Entry* a, const Entry* b) { return a->first_heard < b->first_heard; });
  std::vector<Writer> out;
  for (const Entry* e : found) out.push_back(e->writer);
  return out;
}

std::string ContestLedger::Describe(const Stream& stream) const {
  if (const auto it = notes_.find(stream); it != notes_.end())
    return stream.Text() + ": " + it->second;
  const std::vector<Writer> writers = WritersOf(stream);
  std::string s = stream.Text() + " has " + std::to_string(writers.size()) + " writers:";
  for (size_t i = 0; i < writers.size(); ++i) {
    const Writer& w = writers[i];
    s += (i == 0 ? " " : (i + 1 == writers.size() ? " and " : ", ")) + w.name.Text() + " (sent " +
         std::to_string(w.sent) + ", used " + std::to_string(w.used) + ")";
  }
  return s;
}

std::string ContestLedger::ContestedList() const {
  std::string s;
  for (const Stream& stream : contested_) s += (s.empty() ? "" : ", ") + stream.Text();
  return s;
}

std::string ContestLedger::DescribeAll() const {
  std::string s;
  for (const Stream& stream : contested_)
    s += (s.empty() ? "contested: " : "; ") + Describe(stream);
  return s;
}

}  // namespace uavmec::transport
