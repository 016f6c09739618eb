<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS profile fragment: DDS Security (authentication, access control, encryption).
     Combined with a network profile, never alone:
       CYCLONEDDS_URI=file://$PWD/deploy/dds/loopback.xml,file://$PWD/deploy/dds/secure.xml
       UAVMEC_DDS_PKI=DIR                      the run's PKI (deploy/security/make_pki.sh init DIR):
                                               identity_ca.pem, permissions_ca.pem, governance.p7s,
                                               crl.pem
       UAVMEC_DDS_IDENTITY=DIR/identities/NAME this process's cert.pem, key.pem, permissions.p7s
       UAVMEC_DDS_GOVERNANCE=FILE              optional: another governance (the signed-only
                                               DIR/governance_signed.p7s); default DIR/governance.p7s
     Cyclone expands the variables when the participant is created and refuses to start if
     UAVMEC_DDS_PKI or UAVMEC_DDS_IDENTITY is unset. docs/security.md says what each refusal means. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <Security>
      <Authentication>
        <Library path="dds_security_auth" initFunction="init_authentication"
                 finalizeFunction="finalize_authentication"/>
        <IdentityCA>file:${UAVMEC_DDS_PKI:?set UAVMEC_DDS_PKI to the run's PKI folder}/identity_ca.pem</IdentityCA>
        <IdentityCertificate>file:${UAVMEC_DDS_IDENTITY:?set UAVMEC_DDS_IDENTITY to this process's identity folder}/cert.pem</IdentityCertificate>
        <PrivateKey>file:${UAVMEC_DDS_IDENTITY}/key.pem</PrivateKey>
        <CRL>file:${UAVMEC_DDS_PKI}/crl.pem</CRL>
      </Authentication>
      <AccessControl>
        <Library path="dds_security_ac" initFunction="init_access_control"
                 finalizeFunction="finalize_access_control"/>
        <PermissionsCA>file:${UAVMEC_DDS_PKI}/permissions_ca.pem</PermissionsCA>
        <Governance>file:${UAVMEC_DDS_GOVERNANCE:-${UAVMEC_DDS_PKI}/governance.p7s}</Governance>
        <Permissions>file:${UAVMEC_DDS_IDENTITY}/permissions.p7s</Permissions>
      </AccessControl>
      <Cryptographic>
        <Library path="dds_security_crypto" initFunction="init_crypto"
                 finalizeFunction="finalize_crypto"/>
      </Cryptographic>
    </Security>
  </Domain>
</CycloneDDS>
