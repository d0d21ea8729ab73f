<?xml version="1.0" encoding="UTF-8"?>
<!-- Field profile: the robot's LAN, large messages (10-30 MB scans in 1 MiB chunks).
     Needs net.core.rmem_max >= 16 MiB (systemd/sysctl.d/60-sweep-dds.conf); sweepd logs
     both numbers at start-up when the participant cannot be created.
     Set the interface to the robot's LAN interface (or "auto").
     On a shared LAN run secured: DDS Security is not configured here but per participant, from
     the keystore given by --keystore/--enclave or SWEEP_KEYSTORE/SWEEP_ENCLAVE (scripts/sweep-keys,
     systemd/README.md "DDS Security"); a plain participant then sees nothing of the robots. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface autodetermine="true" priority="default" multicast="default"/>
      </Interfaces>
      <AllowMulticast>spdp</AllowMulticast>
      <MaxMessageSize>65000B</MaxMessageSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>100</MaxAutoParticipantIndex>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize min="10MB" max="16MB"/>
      <Watermarks>
        <WhcHigh>16MB</WhcHigh>
      </Watermarks>
    </Internal>
    <Tracing>
      <Verbosity>warning</Verbosity>
      <OutputFile>stderr</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>
