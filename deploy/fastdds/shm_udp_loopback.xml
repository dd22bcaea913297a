<?xml version="1.0" encoding="UTF-8" ?>
<!--
  deformd Fast DDS profile: shared memory for Fast DDS peers on this host, and UDPv4 on 127.0.0.1
  for peers of other vendors (ROS 2 nodes on rmw_cyclonedds_cpp with deploy/cyclonedds/
  loopback.xml), which cannot open Fast DDS's shared-memory ports. Discovery is unicast on
  127.0.0.1 as in udp_loopback.xml (no multicast); Fast DDS sends data to a peer that has both by
  shared memory. Fast DDS's builtin transports (which multicast on every interface) are off.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>deformd_shm</transport_id>
        <type>SHM</type>
        <segment_size>16777216</segment_size>
        <port_queue_capacity>512</port_queue_capacity>
        <maxMessageSize>1048576</maxMessageSize>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>deformd_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <!-- Large samples go as 64 KB fragments; big socket buffers keep bursts from dropping.
             The kernel caps them at net.core.rmem_max / wmem_max. -->
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
        <!-- Discovery tries the well-known ports of participant ids 0..N-1 on the initial peer.
             Fast DDS numbers a process's participants without reusing ids, so a test or tool
             that makes more than the default 4 over its life would not be found: allow 32. -->
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>

    <!-- deformd asks for this profile by name and refuses to start without it. -->
    <participant profile_name="deformd_participant" is_default_profile="true">
      <rtps>
        <name>deformd</name>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>deformd_shm</transport_id>
          <transport_id>deformd_udp_loopback</transport_id>
        </userTransports>
        <!-- No default unicast list: user data gets each transport's own locators (shared memory,
             and UDP on 127.0.0.1 by the white list). Discovery stays unicast on UDP below. -->
        <builtin>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
          <!-- No port: Fast DDS tries the well-known ports of the first participants of the domain. -->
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

    <!-- Repairs of lost fragments come after the next heartbeat: keep it short. -->
    <data_writer profile_name="deformd_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
