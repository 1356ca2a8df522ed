<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS 2.9 profiles for discovery through a Fast DDS Discovery Server, for large plants:
  instead of every participant announcing itself to every initial peer (traffic that grows with
  the square of the participant count), each participant is a CLIENT of one server (or several,
  for redundancy) that tells it only about the endpoints it matches. Data still flows directly
  between the participants, over UDPv4 (no shared memory, as in loopback-profile.xml: with Fast
  DDS 2.9 a service restarted after a SIGKILL is cut off by the SHM ports the killed one left).

  Two profiles:
    crane_ds_client (is_default_profile="true")  every service and cranectl: point the plant YAML's
                                                 dds.profile_file at this file
    crane_ds_server                              the server itself:
        fastdds discovery -x crane_ds_server@/etc/crane/discovery-server-profile.xml

  As shipped, everything stays on this machine: UDPv4 is white-listed to 127.0.0.1 and the server
  listens on 127.0.0.1:11811. For a plant network, in both profiles: set the interfaceWhiteList
  address to the host's plant-interface address (every host its own), and set the server's
  address in the client's RemoteServer locator and in the server's metatrafficUnicastLocatorList
  to the server host's plant-interface address. The server's GUID prefix (<prefix> of the server,
  prefix="..." of RemoteServer) must match; it is `fastdds discovery -i 0`'s. A second server
  (redundancy): run it with another prefix (…-i 1: 44.53.01.5f…) and list it as a second
  RemoteServer. The domain id still comes from dds.domain_id / $CRANE_DOMAIN_ID.

  The services refuse to start only when their built-in loopback profile fails to apply; a
  profile named by dds.profile_file is taken as it is, so it must keep is_default_profile="true"
  on the client profile (otherwise Fast DDS's defaults, multicast on every interface, apply).
  Each service logs its transports at start-up ("UDPv4[127.0.0.1]"): check them.

  DDS Security: Fast DDS 2.9 cannot secure a Discovery Server (that needs 2.10). On a network,
  this set-up is an open bus: its plant files must say dds.security: off (a profile that reaches
  beyond loopback is refused otherwise), and the network must be protected by other means.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>crane_udp</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>     <!-- the plant interface's address on this host -->
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>

    <!-- every crane service and cranectl -->
    <participant profile_name="crane_ds_client" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>crane_udp</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <discoveryServersList>
              <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                <metatrafficUnicastLocatorList>
                  <locator>
                    <udpv4>
                      <address>127.0.0.1</address>   <!-- the server host's address -->
                      <port>11811</port>
                    </udpv4>
                  </locator>
                </metatrafficUnicastLocatorList>
              </RemoteServer>
            </discoveryServersList>
            <!-- how often a client pings a server it has not connected to yet -->
            <clientAnnouncementPeriod><nanosec>250000000</nanosec></clientAnnouncementPeriod>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- the Discovery Server: fastdds discovery -x crane_ds_server@THIS_FILE -->
    <participant profile_name="crane_ds_server">
      <rtps>
        <prefix>44.53.00.5f.45.50.52.4f.53.49.4d.41</prefix>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>crane_udp</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SERVER</discoveryProtocol>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>         <!-- the server host's address -->
                <port>11811</port>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
