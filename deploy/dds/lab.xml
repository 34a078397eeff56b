<?xml version="1.0" encoding="UTF-8"?>
<!--
  The loop on several hosts (README, "Deploying"): AERO_DDS_PROFILE=<prefix>/etc/aero/dds/lab.xml
  on every host. Discovery without multicast: every participant sends its announcements to
  the participant ports of each host listed below (static peers), and only through the
  interface that has one of these addresses. Edit the three addresses to your lab's: one line
  each in interfaceWhiteList and initialPeersList.

    10.231.0.1  rig      the PC wired to the AERO: aero_plant (and a fallback controller)
    10.231.0.2  lab-pc   controllers
    10.231.0.3  server   estimator, setpoint, recorder

  UDP only: processes on separate hosts cannot share memory, and a transport that works only
  between some of them would hide a link that is down from the test that cuts it. Ports:
  UDP 7400 + 250 * domain + 10..57 (discovery, user data: 2 ports per participant, 24 per
  host) between the hosts. The 3 s lease is the loopback profile's: a host cut off for
  longer is dropped, and joins again as a newcomer when it comes back.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>aero_lab_udp</transport_id>
        <type>UDPv4</type>
        <!-- A host binds only its own address of these: no other interface sees the loop. -->
        <interfaceWhiteList>
          <address>10.231.0.1</address>
          <address>10.231.0.2</address>
          <address>10.231.0.3</address>
        </interfaceWhiteList>
        <!-- Participant ids 0-23 on each host: every process of a run, and aero_ctl. -->
        <maxInitialPeersRange>24</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="aero">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>aero_lab_udp</transport_id>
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
            <locator><udpv4><address>10.231.0.1</address></udpv4></locator>
            <locator><udpv4><address>10.231.0.2</address></udpv4></locator>
            <locator><udpv4><address>10.231.0.3</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
