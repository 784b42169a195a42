<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS configuration that keeps motif's service on this host: loopback only, no
     multicast, unicast discovery to 127.0.0.1 with automatic participant indices (up to 32
     processes per domain). Use: CYCLONEDDS_URI=file://$PWD/service/dds/cyclonedds-loopback.xml
     Tests give every run its own domain id as well. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface name="lo"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>
      <Peers><Peer address="127.0.0.1"/></Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
