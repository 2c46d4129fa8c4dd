#!/usr/bin/env bash
# Makes the rig's DDS Security files with openssl (hil_server/README.md,
# "DDS Security"): one CA (identity CA and permissions CA in one), an EC
# prime256v1 key and X.509 certificate per role, the governance document and
# one permissions document per role, each signed by the CA as S/MIME.
#
#   bash scripts/security_setup.sh [DIR]      (default: $XVERT_SECURITY_DIR, else build/security)
#   bash scripts/security_setup.sh --force [DIR]   (make everything again, a new CA included)
#
# Idempotent: a file that exists is kept; the signed documents are signed
# again only when their XML or the CA is newer. A lab with its own CA puts
# ca.pem (its certificate) and ca.key (its key) into DIR before the first
# run: this script then signs with them instead of making a CA; or it makes
# the whole directory itself and points the rig at it (config/rig.yaml
# security.directory, or XVERT_SECURITY_DIR).
#
# Files in DIR (none of them is committed):
#   ca.pem ca.key                        the CA (identity and permissions)
#   <role>.pem <role>.key                per role: simulator server monitor tuner responder
#   governance.xml governance.p7s        the domain's rules, and signed
#   permissions_<role>.xml/.p7s          what each role may publish and subscribe, and signed
# Environment: XVERT_SECURITY_NO_RESPONDER=1: no responder identity (and
#   any there removed): only the server's certificate may write commands.
# XVERT_SECURITY_OPEN_TOPICS="xvert_vehicle_state xvert_loop_stats ..."
#   topics left without access control, for readers without credentials
#   (see the governance below); default none.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
FORCE=0
if [[ "${1:-}" == "--force" ]]; then FORCE=1; shift; fi
DIR="${1:-${XVERT_SECURITY_DIR:-$ROOT/build/security}}"
ROLES=(simulator server monitor tuner responder)
# A rig that flies only a real server can do without the responder, the
# one identity besides the server's that may write commands.
if [[ "${XVERT_SECURITY_NO_RESPONDER:-0}" == "1" ]]; then
  ROLES=(simulator server monitor tuner)
  rm -f "$DIR"/responder.pem "$DIR"/responder.key "$DIR"/permissions_responder.*
fi
# Certificates are valid for 10 years; the permissions' validity the same.
DAYS=3650
log() { echo "[security] $*" >&2; }
command -v openssl >/dev/null || { echo "[security] error: openssl is not installed" >&2; exit 1; }

mkdir -p "$DIR"
chmod 700 "$DIR"
cd "$DIR"
if (( FORCE )); then rm -f ./*.pem ./*.key ./*.xml ./*.p7s ./*.csr ./*.srl; fi

# Subject names: the permissions documents name these exactly.
subject() { echo "/C=PT/O=xvert-hitl/CN=xvert_$1"; }
# As Fast DDS compares them: RFC 2253 order, the most specific first.
subject_dn() { echo "CN=xvert_$1, O=xvert-hitl, C=PT"; }

# 1. The CA.
if [[ ! -f ca.pem ]]; then
  [[ -f ca.key ]] || openssl ecparam -name prime256v1 -genkey -noout -out ca.key 2>/dev/null
  openssl req -x509 -new -key ca.key -sha256 -days "$DAYS" -subj "/C=PT/O=xvert-hitl/CN=xvert_rig_ca" \
    -addext basicConstraints=critical,CA:TRUE -addext keyUsage=critical,keyCertSign,cRLSign,digitalSignature -out ca.pem
  log "made the CA in $DIR"
fi
[[ -f ca.key ]] || { echo "[security] error: $DIR/ca.pem without ca.key: cannot sign" >&2; exit 1; }
chmod 600 ca.key

# 2. One identity per role.
for r in "${ROLES[@]}"; do
  [[ -f "$r.pem" && -f "$r.key" ]] && continue
  openssl ecparam -name prime256v1 -genkey -noout -out "$r.key" 2>/dev/null
  chmod 600 "$r.key"
  openssl req -new -key "$r.key" -sha256 -subj "$(subject "$r")" -out "$r.csr"
  openssl x509 -req -in "$r.csr" -CA ca.pem -CAkey ca.key -CAcreateserial -sha256 -days "$DAYS" -out "$r.pem" 2>/dev/null
  rm -f "$r.csr"
  log "made the identity of $r ($(subject "$r"))"
done

# 3. Governance: every domain (0..232). Unauthenticated participants (Cyclone
# DDS without security, tools without credentials) may join, but only to
# the topics without access control; discovery, liveliness and RTPS
# messages are not protected, so that they can. Commands: read and write
# access control, payload encrypted, submessages signed. The 200 Hz frames
# and ground truth, the telemetry and the statistics: write access control
# (only the role whose permissions say so publishes them), not encrypted,
# readable by every authenticated role. The DDS Security specification
# matches no unauthenticated participant on a topic with read or write
# access control, in either direction: a lab that wants a reader without
# credentials on some of them (Cyclone DDS, which has no security plugins
# here) lists those topics in XVERT_SECURITY_OPEN_TOPICS, which leaves them
# with no access control at all: anyone may then read and write them, so
# never the frames or the commands, which the loop acts on. (Only a Fast
# DDS that honours allow_unauthenticated_participants, 2.10 on, serves
# them; Debian's 2.9.1 talks to no unauthenticated participant at all.)
OPEN_TOPICS="${XVERT_SECURITY_OPEN_TOPICS:-}"
for t in $OPEN_TOPICS; do
  case "$t" in
    xvert_sensor_frame|xvert_actuator_command) echo "[security] error: $t cannot be open: the loop acts on it" >&2; exit 2 ;;
    xvert_vehicle_state|xvert_fc_telemetry|xvert_loop_stats|xvert_link_stats) ;;
    *) echo "[security] error: XVERT_SECURITY_OPEN_TOPICS: unknown topic '$t'" >&2; exit 2 ;;
  esac
done
write_governance() {
  local t ac
  {
    cat <<'EOF'
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <allow_unauthenticated_participants>true</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>NONE</discovery_protection_kind>
      <liveliness_protection_kind>NONE</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>xvert_actuator_command</topic_expression>
          <enable_discovery_protection>false</enable_discovery_protection>
          <enable_liveliness_protection>false</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>SIGN</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
EOF
    for t in xvert_sensor_frame xvert_vehicle_state xvert_fc_telemetry xvert_loop_stats xvert_link_stats; do
      ac=true
      [[ " $OPEN_TOPICS " == *" $t "* ]] && ac=false
      cat <<EOF
        <topic_rule>
          <topic_expression>$t</topic_expression>
          <enable_discovery_protection>false</enable_discovery_protection>
          <enable_liveliness_protection>false</enable_liveliness_protection>
          <enable_read_access_control>false</enable_read_access_control>
          <enable_write_access_control>$ac</enable_write_access_control>
          <metadata_protection_kind>NONE</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>
EOF
    done
    cat <<'EOF'
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>false</enable_discovery_protection>
          <enable_liveliness_protection>false</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>NONE</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
  } >governance.xml.new
}

# 4. Permissions: what each role publishes and subscribes (any partition:
# the rig's partition is configuration).
topics_of() {  # role publish|subscribe
  case "$1:$2" in
    simulator:publish) echo "xvert_sensor_frame xvert_vehicle_state xvert_loop_stats" ;;
    simulator:subscribe) echo "xvert_actuator_command" ;;
    server:publish) echo "xvert_actuator_command xvert_fc_telemetry xvert_link_stats" ;;
    server:subscribe) echo "xvert_sensor_frame" ;;
    monitor:publish) echo "" ;;
    monitor:subscribe) echo "xvert_*" ;;
    # xvert_hil_tune works from the server's latency log and report, not
    # from DDS; it may read the statistics and nothing else.
    tuner:publish) echo "" ;;
    tuner:subscribe) echo "xvert_loop_stats xvert_link_stats" ;;
    # rt_sim --responder: the simulator and its in-process stand-in for the
    # server in one participant (tests and the interop run, no FC).
    responder:publish) echo "xvert_sensor_frame xvert_vehicle_state xvert_loop_stats xvert_actuator_command" ;;
    responder:subscribe) echo "xvert_actuator_command xvert_sensor_frame" ;;
  esac
}
write_permissions() {  # role
  local r=$1 nb na
  nb=$(date -u +%Y-%m-%dT%H:%M:%S -d '1 day ago')
  na=$(date -u +%Y-%m-%dT%H:%M:%S -d "$DAYS days")
  {
    cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="xvert_${r}_grant">
      <subject_name>$(subject_dn "$r")</subject_name>
      <validity><not_before>$nb</not_before><not_after>$na</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>232</max></id_range></domains>
EOF
    for kind in publish subscribe; do
      local ts
      ts=$(topics_of "$r" "$kind")
      [[ -n "$ts" ]] || continue
      echo "        <$kind>"
      echo "          <topics>"
      for t in $ts; do echo "            <topic>$t</topic>"; done
      echo "          </topics>"
      echo "          <partitions><partition>*</partition></partitions>"
      echo "        </$kind>"
    done
    cat <<EOF
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  } >"permissions_$r.xml.new"
}

# Keep an XML whose content is unchanged (its validity dates aside), so
# that a second run signs nothing.
settle() {  # name
  local f=$1
  if [[ -f "$f" ]] && diff -q <(grep -v '<validity>' "$f") <(grep -v '<validity>' "$f.new") >/dev/null; then
    rm -f "$f.new"
  else
    mv "$f.new" "$f"
  fi
}
sign() {  # xml p7s
  if [[ ! -f "$2" || "$1" -nt "$2" || ca.pem -nt "$2" ]]; then
    openssl smime -sign -in "$1" -text -out "$2" -signer ca.pem -inkey ca.key
    log "signed $2"
  fi
}
write_governance
settle governance.xml
sign governance.xml governance.p7s
for r in "${ROLES[@]}"; do
  write_permissions "$r"
  settle "permissions_$r.xml"
  sign "permissions_$r.xml" "permissions_$r.p7s"
done
log "security files ready in $DIR"
