<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Transport and discovery of every UVMS participant on Cyclone DDS (dds.vendor: cyclonedds),
  the counterpart of the participant profile of fastdds_profiles.xml. The node passes this
  file to dds_create_domain, followed by $CYCLONEDDS_URI when that is set: Cyclone applies the
  sources in order, so a user's setting there wins over this file's. Endpoint QoS is not here:
  both vendors read it from the profiles of fastdds_profiles.xml (dds/backend.hpp).

  The network is not here: the interfaces (dds.interfaces, loopback by default), the unicast
  peers and the participant indices they cover (as many as the graph has participants, the
  ports Fast DDS probes too, so the vendors find each other) are generated from the scenario
  and applied after this file (dds/network.cpp, DESIGN.md section 10.6). No multicast. This
  Debian build has no shared memory (iceoryx).
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <Discovery>
      <!-- As leaseAnnouncement in the Fast DDS profile: a node started last is known within
           100 ms. -->
      <SPDPInterval>100ms</SPDPInterval>
      <LeaseDuration>10s</LeaseDuration>
    </Discovery>
    <Internal>
      <!-- Heartbeats every 1 ms while data is unacknowledged, and readers that answer at once:
           the lockstep plant waits for acknowledgements every 500 steps, and each wait takes
           about a heartbeat (with Cyclone's 100 ms default a step took 400 us). Measured on
           the lockstep grasp (bench/README.md, DDS vendors): RTF 8.3-8.4 at 5 ms, 8.9-9.1 at
           2 ms, 9.3 at 1 ms, 6.0 at 20 ms. (Fast DDS does worse at 1 ms than at its 5 ms.) -->
      <HeartbeatInterval min="1ms" minsched="1ms" max="100ms">1ms</HeartbeatInterval>
      <AckDelay>0ms</AckDelay>
      <SocketReceiveBufferSize min="4MB"/>
      <SocketSendBufferSize min="1MB"/>
    </Internal>
    <Tracing>
      <Verbosity>warning</Verbosity>
      <!-- Into the node's log, not a cyclonedds.log in its working folder. -->
      <OutputFile>stderr</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>
