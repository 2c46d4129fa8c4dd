# Sourced by the Cyclone DDS interop tests: cyclone_config DIR writes
# DIR/cyclone.xml and points CYCLONEDDS_URI at it: loopback (and the host's
# first global address, where Fast DDS's default transports also listen),
# no multicast, unicast discovery to 127.0.0.1, participant indices up to
# 30 so that several participants on one host find each other.
cyclone_config() {
  local dir=$1 ifaces host_addr
  ifaces='<NetworkInterface address="127.0.0.1"/>'
  host_addr=$(ip -4 -o addr show up scope global 2>/dev/null | awk '{print $4}' | cut -d/ -f1 | head -n 1)
  [ -n "$host_addr" ] && ifaces="$ifaces<NetworkInterface address=\"$host_addr\"/>"
  cat >"$dir/cyclone.xml" <<XML
<CycloneDDS>
  <Domain id="any">
    <General>
      <Interfaces>$ifaces</Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>
      <Peers><Peer address="127.0.0.1"/></Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
XML
  export CYCLONEDDS_URI="file://$dir/cyclone.xml"
}
