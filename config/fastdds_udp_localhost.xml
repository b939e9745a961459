<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS participant profile of the COSMOS graph (scripts/env.sh and CosmosGraph set
  FASTRTPS_DEFAULT_PROFILES_FILE to this file unless it is set, together with
  ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET so that rmw_fastrtps keeps these transports).

  UDPv4 on the loopback interface only: no shared-memory transport, nothing leaves the
  machine. With the shared-memory transport (what rmw_fastrtps uses with
  ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, whatever FASTDDS_BUILTIN_TRANSPORTS says), a
  publish() to a topic whose reader process had just been SIGKILLed blocked the publisher
  for 1 s and more (the simulator, seen in test/test_safety.py's kill test; docs/safety.md, 'Kill and restart').
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>cosmos_udpv4_localhost</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="cosmos_udp_localhost" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>cosmos_udpv4_localhost</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
