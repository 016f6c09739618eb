<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS profile template: several hosts without multicast (cloud networks, some switches).
     Copy it, list every host of the run under Peers (itself included: harmless, and one file then
     serves all hosts), and use it as CYCLONEDDS_URI with UAVMEC_DDS_INTERFACE naming the interface
     on that network. The 192.0.2.x addresses below are documentation placeholders (RFC 5737).
     Each peer is probed on the ports of participant indices 0..MaxAutoParticipantIndex, so
     ParticipantIndex must be auto and the maximum must exceed the participants on any one host.
     Receive buffer: see lan.xml. -->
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
        <Peer Address="192.0.2.10"/>  <!-- learner host -->
        <Peer Address="192.0.2.11"/>  <!-- worker host 1 -->
        <Peer Address="192.0.2.12"/>  <!-- worker host 2 -->
      </Peers>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize max="4MiB"/>
      <HeartbeatInterval min="1ms" minsched="1ms">10ms</HeartbeatInterval>
    </Internal>
  </Domain>
</CycloneDDS>
