#include "transport/check.h"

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

}  // namespace uavmec::transport
