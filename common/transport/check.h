// The one place where Cyclone DDS return codes become errors. Every dds_* call in the transport
// layer goes through Check, so no return code is ignored and every error names the call that
// failed.
#pragma once

#include <dds/dds.h>

#include <stdexcept>
#include <string>
#include <string_view>

namespace uavmec::transport {

// A failed DDS call: `code()` is the (negative) dds_return_t, `what()` reads
// "<what>: <dds_strretcode(code)>".
class DdsError : public std::runtime_error {
 public:
  DdsError(dds_return_t code, std::string_view what);
  dds_return_t code() const { return code_; }

 private:
  dds_return_t code_;
};

// Returns `rc` unchanged when it is non-negative (an entity handle, a count or DDS_RETCODE_OK) and
// throws DdsError otherwise. `what` names the operation, e.g. "dds_create_reader(Trajectory)".
dds_return_t Check(dds_return_t rc, std::string_view what);

// As Check for dds_create_topic/reader/writer: a DDS_RETCODE_NOT_ALLOWED_BY_SECURITY (this
// identity's permissions deny it) reads "not allowed by security: this identity's permissions do
// not grant writing TOPIC (UAVMEC_DDS_IDENTITY=...)". `access` is "writing", "reading" or "using".
dds_return_t CheckEndpoint(dds_return_t rc, std::string_view what, std::string_view access,
                           std::string_view topic);

}  // namespace uavmec::transport
