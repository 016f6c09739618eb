<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS profile: several hosts without multicast (cloud networks, some switches).
     Use, on every host of the run, the same file and the same peer list:
       UAVMEC_DDS_INTERFACE=eth0 UAVMEC_DDS_PEERS=10.0.0.1,10.0.0.2,10.0.0.3 \
       CYCLONEDDS_URI=file:///path/to/deploy/dds/unicast_peers.xml
     UAVMEC_DDS_PEERS lists every host of the run (this one included: harmless, and one list then
     serves all hosts), as addresses or host names separated by commas, without blanks. Cyclone
     expands ${UAVMEC_DDS_PEERS} into the one Peer below and splits its Address on commas (0.10.2:
     add_peer_addresses calls add_addresses_to_addrset, which takes a comma-separated list; the
     netns test tests/integration/multihost_test.sh runs on it), so no template is edited. Unset or
     empty, the profile refuses to start. A blank after a comma, or a name that does not resolve,
     is logged ("add_peer_addresses: ...: unknown address") and drops that peer and every one
     after it, without failing: deploy/run_hosts.sh strips blanks.
     Each peer is probed on the discovery ports of participant indices 0..MaxAutoParticipantIndex-1,
     so ParticipantIndex must be auto and the maximum must exceed the participants on any one host.
     Receive buffer: see lan.xml. Ports to open: docs/deploy.md. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="${UAVMEC_DDS_INTERFACE:?set UAVMEC_DDS_INTERFACE to the interface of the peers' network}"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>100</MaxAutoParticipantIndex>
      <Peers>
        <Peer Address="${UAVMEC_DDS_PEERS:?set UAVMEC_DDS_PEERS to the run's hosts, comma-separated}"/>
      </Peers>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize max="4MiB"/>
      <HeartbeatInterval min="1ms" minsched="1ms">10ms</HeartbeatInterval>
    </Internal>
  </Domain>
</CycloneDDS>
