<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profile for tref6_ros: a 16 MB shared-memory segment so that camera frames (640x480
  rgb8 is 900 KB) travel through shared memory instead of falling back to fragmented UDP,
  which stalls and loses frames under best-effort QoS. UDPv4 stays available for discovery
  and for peers on other hosts.
  Use:  export FASTRTPS_DEFAULT_PROFILES_FILE=$(ros2 pkg prefix tref6_ros)/share/tref6_ros/config/fastdds_profile.xml
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>tref6_shm</transport_id>
      <type>SHM</type>
      <segment_size>16777216</segment_size>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>tref6_udp</transport_id>
      <type>UDPv4</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="tref6_participant" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>tref6_shm</transport_id>
        <transport_id>tref6_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
