// DDS Security, (d) of docs/security.md: a process given a bad identity (another CA's
// certificate, an expired or revoked one, one without a grant, a missing file) stops at start
// with exit 2 and one line naming what to check and Cyclone's reason. No run is started, so it is
// quick, and it goes through the sanitizer pass too (the participant error path is ours).
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "security_fixture.h"

namespace uavmec {
namespace {

// (d) A process given a bad identity stops at start (exit 2) with one line naming the variables
// to check and Cyclone's reason: a certificate of another CA, an expired one, a revoked one, a
// certificate whose permissions document grants another subject, and a missing file.
TEST_F(Security, BadCertificatesStopTheProcessAtStartNamingTheCause) {
  const std::string bad = dir() + "/bad";
  Shell("bash " + Source("deploy/security/make_pki.sh") + " init " + dir() +
        "/other --hosts local");
  std::filesystem::create_directories(bad + "/other_ca");
  std::filesystem::copy(dir() + "/other/identities/worker-local", bad + "/other_ca",
                        std::filesystem::copy_options::recursive);
  std::filesystem::copy_file(Identity("worker-local") + "/permissions.p7s",
                             bad + "/other_ca/permissions.p7s",
                             std::filesystem::copy_options::overwrite_existing);
  // Expired: issued by the run's identity CA for the worker's subject, valid in January 2020.
  std::filesystem::create_directories(bad + "/expired");
  const std::string subject =
      ReadFile(pki_ + "/pki.conf").substr(0, ReadFile(pki_ + "/pki.conf").find('\n'));
  const std::string label = subject.substr(subject.find('=') + 1);
  Shell("cd " + bad +
        "/expired && openssl req -new -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes "
        "-keyout key.pem -out r.csr -subj /O=uavmec/OU=" +
        label + "/CN=worker-local 2>&1 && openssl ca -batch -notext -config " + pki_ +
        "/ca/identity_ca.cnf -startdate 20200101000000Z -enddate 20200201000000Z -in r.csr "
        "-out cert.pem 2>&1");
  std::filesystem::copy_file(Identity("worker-local") + "/permissions.p7s",
                             bad + "/expired/permissions.p7s");
  // No grant: the learner's certificate with a worker's permissions (another subject).
  std::filesystem::create_directories(bad + "/no_grant");
  for (const char* f : {"cert.pem", "key.pem"})
    std::filesystem::copy_file(Identity("learner") + "/" + f, bad + "/no_grant/" + f);
  std::filesystem::copy_file(Identity("worker-local") + "/permissions.p7s",
                             bad + "/no_grant/permissions.p7s");
  std::filesystem::copy(Identity("monitor"), bad + "/revoked");
  Shell("bash " + Source("deploy/security/make_pki.sh") + " revoke " + pki_ + " monitor");

  As(bad + "/other_ca");
  ExpectWorkerRefused("other_ca", "unable to get local issuer certificate");
  As(bad + "/expired");
  ExpectWorkerRefused("expired", "certificate has expired");
  As(bad + "/revoked");
  ExpectWorkerRefused("revoked", "certificate revoked");
  As(bad + "/no_grant");
  ExpectWorkerRefused("no_grant", "Subject name is invalid");
  As(bad + "/nowhere");
  ExpectWorkerRefused("missing", "File could not be found");
}

}  // namespace
}  // namespace uavmec
