#include "transport/check.h"

#include <cstdlib>
#include <string>

namespace uavmec::transport {

namespace {

std::string Describe(dds_return_t code, std::string_view what) {
  std::string message(what);
  message += ": ";
  message += dds_strretcode(code);
  return message;
}

}  // namespace

DdsError::DdsError(dds_return_t code, std::string_view what)
    : std::runtime_error(Describe(code, what)), code_(code) {}

dds_return_t Check(dds_return_t rc, std::string_view what) {
  if (rc < 0) throw DdsError(rc, what);
  return rc;
}

dds_return_t CheckEndpoint(dds_return_t rc, std::string_view what, std::string_view access,
                           std::string_view topic) {
  if (rc == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) {
    const char* identity = std::getenv("UAVMEC_DDS_IDENTITY");
    std::string message(what);
    message += ": not allowed by security: this identity's permissions do not grant ";
    message += access;
    message += " ";
    message += topic;
    message += " (UAVMEC_DDS_IDENTITY=";
    message += identity ? identity : "(unset)";
    message += "; docs/security.md)";
    throw DdsError(rc, message);
  }
  return Check(rc, what);
}

}  // namespace uavmec::transport
