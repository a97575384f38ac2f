<?xml version="1.0" encoding="UTF-8" ?>
<!-- Loopback-only Fast DDS profile (DESIGN.md, "DDS stays on this machine"):
     UDP over 127.0.0.1 plus shared memory; builtin transports disabled, so no discovery
     traffic leaves the host. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>physint_loopback_udp</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>physint_shm</transport_id>
      <type>SHM</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="physint_localhost" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>physint_loopback_udp</transport_id>
        <transport_id>physint_shm</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
