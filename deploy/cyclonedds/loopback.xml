<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Eclipse Cyclone DDS (0.10) on the loopback interface only, for ROS 2 nodes on rmw_cyclonedds_cpp
  (and the tests' Cyclone peer) that talk to deformd on the same host:
    export CYCLONEDDS_URI=file://$PWD/deploy/cyclonedds/loopback.xml
  No multicast: discovery goes unicast to the well-known ports of participant indices 0..31 on
  127.0.0.1, which is where deformd's udp_loopback profile (maxInitialPeersRange 32) listens and
  looks. Cyclone's defaults multicast on every interface: never run without a file like this.
  Data representation: XCDR1 is what Fast DDS 2.9 and rmw_cyclonedds_cpp use; Cyclone has no
  configuration element for it, so every endpoint asks for it in its QoS (data_representation).
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="127.0.0.1" multicast="false" />
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <!-- Fast DDS fragments large samples at 64 KB; large socket buffers keep a burst of them. -->
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>31</MaxAutoParticipantIndex>
      <Peers>
        <Peer Address="127.0.0.1" />
      </Peers>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize min="default" max="4MB" />
    </Internal>
  </Domain>
</CycloneDDS>
