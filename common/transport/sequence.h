// Zero-copy binding of idlc sequences (dds_sequence_float etc.) to caller storage for writing, and
// read-only views of received sequences.
//
// Why a helper: a sequence with _length > 0 and _buffer == NULL crashes dds_write inside the
// serialiser (docs/architecture.md, "Cyclone facts the code relies on"), and one bound to caller
// storage must never be freed by DDS. BindSequence is the only way the transport code fills an
// outbound sequence, and it refuses both mistakes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace uavmec::transport {

// Element type of an idlc sequence struct (float for dds_sequence_float, ...).
template <typename Seq>
using SequenceElement = std::remove_pointer_t<decltype(Seq{}._buffer)>;

// Points `seq` at `count` elements at `data`, without copying, for a following Writer::Write.
// `data` must stay alive and unchanged until that write returns (dds_write serialises
// synchronously, so afterwards it may go). The sequence does not own the storage (_release =
// false), so freeing the sample with DDS_FREE_CONTENTS leaves it alone; never free such a sample
// with DDS_FREE_ALL. `bound` is the IDL bound of the field (uavmec_kMax...), `field` its name for
// the error message. Throws std::invalid_argument, leaving `seq` unchanged, if data == nullptr
// while count > 0 or if count > bound (dds_write would reject the sample anyway; this names the
// field).
template <typename Seq>
void BindSequence(Seq* seq, const SequenceElement<Seq>* data, size_t count, size_t bound,
                  std::string_view field) {
  if (count > 0 && data == nullptr) {
    throw std::invalid_argument(std::string(field) + ": null buffer with length " +
                                std::to_string(count));
  }
  if (count > bound) {
    throw std::invalid_argument(std::string(field) + ": " + std::to_string(count) +
                                " elements exceed the IDL bound " + std::to_string(bound));
  }
  if (count > UINT32_MAX) throw std::invalid_argument(std::string(field) + ": too long");
  // The serialiser only reads the buffer; the C type has no const.
  seq->_buffer = count > 0 ? const_cast<SequenceElement<Seq>*>(data) : nullptr;
  seq->_length = static_cast<uint32_t>(count);
  seq->_maximum = static_cast<uint32_t>(count);
  seq->_release = false;
}

// As above, over a whole vector. An empty vector gives an empty sequence (its data() may be null).
template <typename Seq>
void BindSequence(Seq* seq, const std::vector<SequenceElement<Seq>>& values, size_t bound,
                  std::string_view field) {
  BindSequence(seq, values.data(), values.size(), bound, field);
}

// A read-only view of a sequence's elements (C++17 has no std::span).
template <typename T>
struct ConstSpan {
  const T* data = nullptr;
  size_t size = 0;

  const T* begin() const { return data; }
  const T* end() const { return data + size; }
  const T& operator[](size_t i) const { return data[i]; }
  bool empty() const { return size == 0; }
};

// The elements of a received sequence. An empty view if the buffer is null, whatever _length says,
// so a malformed sample cannot make a caller dereference null.
template <typename Seq>
ConstSpan<SequenceElement<Seq>> View(const Seq& seq) {
  if (seq._buffer == nullptr) return {};
  return {seq._buffer, seq._length};
}

}  // namespace uavmec::transport
