<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS profile: processes on several hosts of one LAN, discovered by multicast.
     Use: UAVMEC_DDS_INTERFACE=eth0 CYCLONEDDS_URI=file:///path/to/deploy/dds/lan.xml
     The interface is named, not guessed (hosts with several NICs or docker bridges would otherwise
     pick an arbitrary one); Cyclone expands ${UAVMEC_DDS_INTERFACE} from the environment and
     refuses to start if it is unset. AllowMulticast spdp: multicast only for participant discovery
     (it also works across a Linux bridge of veth pairs), data goes unicast. Without multicast use
     unicast_peers.xml. MaxAutoParticipantIndex bounds the participants per host.
     SocketReceiveBufferSize max="4MiB" asks for 4 MiB and takes what net.core.rmem_max allows;
     raise the sysctl on hosts that move large samples. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="${UAVMEC_DDS_INTERFACE:?set UAVMEC_DDS_INTERFACE to the LAN interface}"/>
      </Interfaces>
      <AllowMulticast>spdp</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>100</MaxAutoParticipantIndex>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize max="4MiB"/>
      <HeartbeatInterval min="1ms" minsched="1ms">10ms</HeartbeatInterval>
    </Internal>
  </Domain>
</CycloneDDS>
