<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS 2.9 participant profile for a crane system spread over several hosts of a plant
  network: DDS over UDPv4 unicast only. No shared memory (the hosts share none), no multicast
  (discovery goes to the initial peers listed below), nothing on any interface but the plant one.

  One copy per host, edited in two kinds of places:
    - the lines marked "this host": this host's own address on the plant network (the UDPv4
      transport is bound to it, and discovery listens on it);
    - the initialPeersList: every host of the crane system (control, crane, MES, ...), the same
      list on every host. A host that is listed but down costs a few announcement packets.
  Then point the plant YAML's dds.profile_file at the copy (the services and cranectl of that
  host), keep dds.domain_id the same everywhere, and check each service's first log line: it
  names the transports it really uses ("UDPv4[10.0.0.1]") and the security ("secured as ROLE").

  A participant on this profile is secured: the plant YAML must name dds.security_dir (the
  certificates of deploy/security/make-plant-certs.sh; each host needs only its own roles), or
  the service refuses to start. An open plant network takes an explicit dds.security: off.

  As shipped the addresses are from 192.0.2.0/24 (TEST-NET-1, never routed): the file documents,
  it does not run anything by itself. tests/deploy/multihost_test.sh runs exactly this file, with
  its addresses replaced, on three network namespaces.

  With many participants, replace the initial peers by a Discovery Server
  (configs/discovery-server-profile.xml): each participant then talks discovery to the server
  only.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>crane_udp_plant</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>192.0.2.10</address>                 <!-- this host -->
        </interfaceWhiteList>
        <!-- initial peers probe this many participant ids per host (services + clients) -->
        <maxInitialPeersRange>16</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="crane_plant_network" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>crane_udp_plant</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <!-- A link cut shorter than the lease keeps every match: what was written reliably
                 during the cut is delivered when the link is back. A longer cut drops the
                 remote participants; the announcements find them again once it is back. -->
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <initialAnnouncements>
              <count>10</count>
              <period><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
          <!-- A unicast discovery locator and no multicast one: Fast DDS then adds no
               multicast locator of its own. -->
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>192.0.2.10</address>           <!-- this host -->
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>192.0.2.10</address>           <!-- control host: dispatcher, planner -->
              </udpv4>
            </locator>
            <locator>
              <udpv4>
                <address>192.0.2.20</address>           <!-- crane host: controller, simulator -->
              </udpv4>
            </locator>
            <locator>
              <udpv4>
                <address>192.0.2.30</address>           <!-- MES host: cranectl -->
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
        <defaultUnicastLocatorList>
          <locator>
            <udpv4>
              <address>192.0.2.10</address>             <!-- this host -->
            </udpv4>
          </locator>
        </defaultUnicastLocatorList>
      </rtps>
    </participant>
  </profiles>
</dds>
