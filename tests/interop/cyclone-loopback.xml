<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Cyclone DDS 0.10 configuration of the interop test's MES client (CYCLONEDDS_URI): the
  counterpart of configs/loopback-profile.xml. Everything stays on this machine: the only
  interface is the loopback one, multicast is off (so the multicast locators that Fast DDS
  announces are ignored, and SPDP goes by unicast only), and discovery starts from the unicast
  peer 127.0.0.1, probing the discovery ports of participant indices 0 to
  MaxAutoParticipantIndex (the Fast DDS services probe 32, maxInitialPeersRange). Nothing is
  sent to any address outside 127.0.0.0/8.

  Environment (expanded by Cyclone): CRANE_INTEROP_LOG_DIR (where cyclonedds.log goes, default
  the working directory), CRANE_INTEROP_CYCLONE_VERBOSITY (default config: the configuration
  and the interfaces chosen; "fine" or "finest" to debug discovery).
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="127.0.0.1"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>31</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
    <Tracing>
      <Verbosity>${CRANE_INTEROP_CYCLONE_VERBOSITY:-config}</Verbosity>
      <OutputFile>${CRANE_INTEROP_LOG_DIR:-.}/cyclonedds.log</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>
