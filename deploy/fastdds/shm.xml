<?xml version="1.0" encoding="UTF-8" ?>
<!--
  deformd Fast DDS profile: shared memory only. Nothing leaves the machine and no socket is
  opened for discovery or data. For deformd, deformctl and ROS 2 nodes (rmw_fastrtps_cpp) on the
  same host: export FASTRTPS_DEFAULT_PROFILES_FILE=.../shm.xml (or give it to deformd serve).
  The segment (16 MiB per participant, in /dev/shm) holds an 8 MB OctoMap in flight with room for
  discovery and replies; samples larger than maxMessageSize travel as fragments inside it.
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
    </transport_descriptors>

    <!-- deformd asks for this profile by name and refuses to start without it. -->
    <participant profile_name="deformd_participant" is_default_profile="true">
      <rtps>
        <name>deformd</name>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>deformd_shm</transport_id>
        </userTransports>
      </rtps>
    </participant>

    <!-- Repairs of large fragmented samples come after the next heartbeat: keep it short. -->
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
