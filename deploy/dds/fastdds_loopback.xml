<?xml version="1.0" encoding="UTF-8"?>
<!-- eProsima Fast DDS 2.9 profile: a Fast DDS participant joining a run whose processes use
     loopback.xml (Cyclone, unicast discovery on lo). Read by uavmec_fastdds_subscriber
     (tests/interop/); docs/interop.md explains each setting.
     - UDPv4 on 127.0.0.1 only, no shared memory: Cyclone speaks neither Fast DDS's SHM transport
       nor anything but the interfaces of its own profile.
     - initialPeersList 127.0.0.1 with maxInitialPeersRange 101: Cyclone's processes sit on the
       unicast discovery ports of participant indices 0..100 (loopback.xml's MaxAutoParticipantIndex
       range), 7400 + 250 domain + 10 + 2 index, which is Fast DDS's own port formula for
       participant ids; Fast DDS probes ids 0..range-1 of each peer (default 4: too few).
     - maxMessageSize 65500: loopback.xml sends datagrams of up to 65500 bytes.
     - historyMemoryPolicy DYNAMIC_REUSABLE on the readers: the IDL's bounds make a Trajectory's
       largest serialised size ~8.5 MiB, and the preallocating policies size their payloads by
       that maximum; dynamic payloads take the size of what arrives. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>uavmec_udp_lo</transport_id>
        <type>UDPv4</type>
        <maxMessageSize>65500</maxMessageSize>
        <maxInitialPeersRange>101</maxInitialPeersRange>
        <receiveBufferSize>4194304</receiveBufferSize>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="uavmec_participant">
      <rtps>
        <name>uavmec_fastdds_subscriber</name>
        <!-- Cyclone's process-name property, which uavmec_monitor list shows beside each
             participant (Fast DDS propagates properties marked so in its announcement). -->
        <propertiesPolicy>
          <properties>
            <property>
              <name>__ProcessName</name>
              <value>uavmec_fastdds_subscriber</value>
              <propagate>true</propagate>
            </property>
          </properties>
        </propertiesPolicy>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>uavmec_udp_lo</transport_id>
        </userTransports>
        <builtin>
          <avoid_builtin_multicast>true</avoid_builtin_multicast>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
    <data_reader profile_name="uavmec_reader">
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_reader>
  </profiles>
</dds>
