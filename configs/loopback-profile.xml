<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS 2.9 participant profile: the crane system's default network setting.

  Every participant stays on this machine: the built-in transports (which multicast on every
  interface) are switched off; discovery and data go over UDPv4 bound to 127.0.0.1 only, with
  unicast initial peers on 127.0.0.1 (the loopback interface has no MULTICAST flag). Nothing is
  sent to any address outside 127.0.0.0/8.

  No shared-memory transport: with Fast DDS 2.9 a SIGKILLed participant's SHM ports (named by
  its participant id) stay behind with a dead listener; the restarted service gets the same
  participant id, finds its ports "not healthy", removes and re-creates them, while every peer
  keeps writing into the unlinked old segment it has mapped. The restarted service then never
  hears discovery or data from those peers (its heartbeats and status never reach the
  dispatcher) until they restart. UDP on loopback recovers as soon as the new process binds.

  The services load this file when the plant YAML names it (dds.profile_file, relative to the
  YAML file); when the YAML names no profile and FASTRTPS_DEFAULT_PROFILES_FILE is unset, they
  use a copy of this file compiled into them. Either way the participant is created with
  PARTICIPANT_QOS_DEFAULT, so this profile (is_default_profile="true") is what applies.

  Using the network is an explicit choice: write a profile whose UDPv4 transport white-lists the
  plant network's interface address (or drop interfaceWhiteList), whose initialPeersList names the
  other hosts (or a Discovery Server, `fastdds discovery`), mark it is_default_profile="true", and
  point dds.profile_file at it. The domain id comes from dds.domain_id, or $CRANE_DOMAIN_ID.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>crane_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <!-- initial peers probe this many participant ids per host: every participant id a
             domain has ports for (a domain spans 250 ports, 2 per participant after the first
             10), so that every process on the host is found, however many (the default, 4,
             finds the first four; 32 left a plant of 16 cranes with one process per crane and
             service undiscovered). Each participant announces itself to all of them every
             leaseAnnouncement: at 100 processes or more, use a Discovery Server. -->
        <maxInitialPeersRange>120</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="crane_loopback" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>crane_udp_loopback</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <!-- announce often. A participant new on the bus (cranectl's emergency stop, an
                 MES that just started) is heard by the services once they have announced
                 themselves to it: Fast DDS 2.9 answers a new participant's announcement with its
                 own only at its next periodic one, so this period is how long an emergency stop
                 from a new process can take to reach the controller (1 s: up to 1 s, 0.75 s
                 typical; 0.1 s: the controller brakes within about 0.2 s of the command). It also
                 finds a participant that missed the first announcements (ports of one that just
                 left are reused) within this period. Cost: one announcement to each probed port
                 per period (a few thousand loopback datagrams a second for a plant's processes). -->
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>0</sec><nanosec>100000000</nanosec></leaseAnnouncement>
            <initialAnnouncements>
              <count>10</count>
              <period><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
