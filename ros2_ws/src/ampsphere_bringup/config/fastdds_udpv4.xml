<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profile for a graph spread over several hosts (docs/deployment.md): UDPv4 only.
  Use it with  export FASTRTPS_DEFAULT_PROFILES_FILE=/path/to/fastdds_udpv4.xml
  (Fast DDS 2.x, ROS 2 Jazzy, reads this name; Fast DDS 3 reads FASTDDS_DEFAULT_PROFILES_FILE)
  Fast DDS' built-in transports are UDPv4 and shared memory (/dev/shm); with this profile a
  participant speaks UDPv4 only and maps no shared-memory segment (the same as
  FASTDDS_BUILTIN_TRANSPORTS=UDPv4). Not with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST: then
  rmw_fastrtps sets the transports itself.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>ampsphere_udpv4</transport_id>
      <type>UDPv4</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="ampsphere_udpv4_participant" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>ampsphere_udpv4</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
