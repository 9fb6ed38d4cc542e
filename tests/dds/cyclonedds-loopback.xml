<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS on loopback only, for the tests: the interface lo, no multicast (lo has none), discovery
     by unicast to the participants' ports on 127.0.0.1. Nothing leaves the machine. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>40</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
