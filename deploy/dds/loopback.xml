<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS profile: every process of the run on this host, over loopback only.
     Use: CYCLONEDDS_URI=file://$PWD/deploy/dds/loopback.xml
     Unicast discovery (no multicast on lo): ParticipantIndex auto gives each participant its own
     port, and the Peer is probed on the ports of indices 0..MaxAutoParticipantIndex, which must
     exceed the number of participants on the host (else "Failed to find a free participant
     index"). Loopback's MTU is 64 KiB, so datagrams and fragments as large as UDP allows (the
     values of Cyclone's own loopback benchmarks) carry a Trajectory or PolicyWeights sample in a
     few datagrams instead of dozens: 470 datagrams per update round instead of 590, ~5% faster
     end to end here. Not for a real network (lan.xml keeps the defaults). The Internal settings are for MB-sized samples (Trajectory, PolicyWeights): a 4 MiB
     receive buffer and a fast heartbeat took a 4 MiB write+ack from ~48 ms to ~5 ms. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
      <FragmentSize>65000B</FragmentSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>100</MaxAutoParticipantIndex>
      <Peers>
        <Peer Address="127.0.0.1"/>
      </Peers>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize max="4MiB"/>
      <HeartbeatInterval min="1ms" minsched="1ms">10ms</HeartbeatInterval>
    </Internal>
  </Domain>
</CycloneDDS>
