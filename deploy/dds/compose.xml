<?xml version="1.0" encoding="UTF-8"?>
<!--
  The loop in containers (deploy/compose/docker-compose.yml): each service has its own
  network namespace on the compose network 10.231.10.0/24, at the address listed below.
  Discovery is unicast to these (static peers, no multicast); UDP only (docker-compose.yml
  says why). A new service: its address here and in docker-compose.yml.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>aero_compose_udp</transport_id>
        <type>UDPv4</type>
        <!-- One process per container, and aero_ctl run inside one (docker-compose exec). -->
        <maxInitialPeersRange>4</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="aero">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>aero_compose_udp</transport_id>
        </userTransports>
        <builtin>
          <avoid_builtin_multicast>true</avoid_builtin_multicast>
          <discovery_config>
            <leaseDuration>
              <sec>3</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>0</sec>
              <nanosec>500000000</nanosec>
            </leaseAnnouncement>
          </discovery_config>
          <initialPeersList>
            <locator><udpv4><address>10.231.10.10</address></udpv4></locator>  <!-- plant -->
            <locator><udpv4><address>10.231.10.11</address></udpv4></locator>  <!-- estimator -->
            <locator><udpv4><address>10.231.10.12</address></udpv4></locator>  <!-- setpoint -->
            <locator><udpv4><address>10.231.10.13</address></udpv4></locator>  <!-- recorder -->
            <locator><udpv4><address>10.231.10.20</address></udpv4></locator>  <!-- controller-cascade -->
            <locator><udpv4><address>10.231.10.21</address></udpv4></locator>  <!-- controller-lqr -->
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
