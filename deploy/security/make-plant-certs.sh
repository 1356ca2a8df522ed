#!/usr/bin/env bash
# Issues the DDS Security files of one crane plant into OUT_DIR (openssl only, no network):
#
#   ca.cert.pem, ca.key.pem           the plant CA (ECDSA P-256, self-signed)
#   governance.xml, governance.p7s    the domain governance, and its signed copy
#   ROLE.cert.pem, ROLE.key.pem       each role's identity, issued by the CA
#   ROLE.permissions.xml, .p7s        each role's permissions, and their signed copy
#
# for the roles dispatcher, planner, controller, simulator, mes (the plant's MES: submits, cancels,
# emergency-stops) and operator (a person: cancels, emergency-stops and alone may reset an
# emergency stop). Point the plant file's dds.security_dir at OUT_DIR: each service takes its own
# role's files, cranectl and the client library take mes (cranectl reset: operator; or
# --identity ROLE). A governance.xml issued before interface version 5 lacks crane/reset_command:
# delete governance.xml and every ROLE.permissions.xml to issue them again.
#
#   deploy/security/make-plant-certs.sh [--owner [ROLE=]UID:GID]... OUT_DIR
#
# Every key is mode 0600: readable by its owner only. Without --owner that is whoever ran the
# script; `--owner UID:GID` hands every role's key to UID:GID (chown, so run it as root), e.g.
# `--owner 10001:10001` for the containers of deploy/docker-compose.yml, whose services run as
# the image's user `crane` (uid 10001), and `--owner ROLE=UID:GID` hands one role's key to
# another account (e.g. `--owner mes=1000:1000` for an MES client running as uid 1000); the
# later option wins for a role. ca.key.pem always stays the invoking user's. A key's owner is
# kept when the script runs again without --owner. OUT_DIR, when the script creates it, is mode
# 0755 (the owners must reach their keys; nothing in it but the keys is secret).
#
# Idempotent: a file that exists is kept (a second run changes nothing; delete a file to issue it
# again, e.g. a role's certificate before it expires). A second OUT_DIR gets a CA of its own,
# unrelated to the first: a participant with its files cannot join the first plant's bus.
#
# Environment: CRANE_CERT_DAYS (validity of the role certificates, default 825),
# CRANE_CA_DAYS (the CA's, default 3650), CRANE_PLANT_NAME (the O= of every subject, default
# "Crane Plant"), CRANE_DOMAINS ("MIN-MAX", the DDS domains the documents cover, default 0-232).
#
# ca.key.pem signs everything else: keep it off the crane hosts once the files are issued
# (copy OUT_DIR without it), and never hand a host another role's key.
#
# What the documents say (least privilege, one rule per topic, every topic of idl/crane.idl):
#   governance: join access control on, discovery, liveliness and RTPS messages encrypted, every
#   topic's data encrypted, read and write access control on every topic;
#   permissions: each role publishes and subscribes exactly what its service does, default DENY.
set -euo pipefail

usage="usage: make-plant-certs.sh [--owner [ROLE=]UID:GID]... OUT_DIR"
die() { echo "make-plant-certs: $*" >&2; exit 1; }
owners=()  # the --owner values, in order
while [ $# -gt 0 ]; do
  case "$1" in
    --owner) [ $# -ge 2 ] || die "--owner needs [ROLE=]UID:GID ($usage)"; owners+=("$2"); shift 2 ;;
    --owner=*) owners+=("${1#--owner=}"); shift ;;
    -h|--help) echo "$usage"; exit 0 ;;
    -*) die "unknown option '$1' ($usage)" ;;
    *) break ;;
  esac
done
[ $# -eq 1 ] || die "$usage"
out="$1"
command -v openssl >/dev/null || die "openssl missing (apt-get install openssl)"
[ -d "$out" ] || mkdir -p -m 0755 "$out"
out="$(cd "$out" && pwd)"
cert_days="${CRANE_CERT_DAYS:-825}"
ca_days="${CRANE_CA_DAYS:-3650}"
plant="${CRANE_PLANT_NAME:-Crane Plant}"
domains="${CRANE_DOMAINS:-0-232}"
dmin="${domains%-*}"
dmax="${domains#*-}"
umask 077

say() { echo "make-plant-certs: $*"; }

# What each role publishes and subscribes (the services' writers and readers).
declare -A publish subscribe
publish[dispatcher]="crane/job_status crane/plan_request crane/execute crane/dispatcher_status crane/stop_command crane/load_handling"
subscribe[dispatcher]="crane/job_request crane/stop_command crane/reset_command crane/plan crane/planner_status crane/controller_status crane/telemetry_monitor crane/load_handling"
publish[planner]="crane/plan crane/planner_status"
subscribe[planner]="crane/plan_request"
publish[controller]="crane/actuator_command crane/controller_status"
subscribe[controller]="crane/execute crane/stop_command crane/reset_command crane/telemetry crane/dispatcher_status"
publish[simulator]="crane/telemetry crane/telemetry_monitor"
subscribe[simulator]="crane/actuator_command crane/load_handling"
# The MES (an automated system) submits, cancels and emergency-stops, but never releases a latch:
# only a person, as the operator, resets (crane/reset_command). The MES and an operator confirm
# a transport order's load attached or released (crane/load_handling).
publish[mes]="crane/job_request crane/stop_command crane/load_handling"
subscribe[mes]="crane/job_status crane/telemetry crane/telemetry_monitor crane/controller_status crane/dispatcher_status"
publish[operator]="crane/stop_command crane/reset_command crane/load_handling"
subscribe[operator]="crane/job_status crane/telemetry crane/telemetry_monitor crane/controller_status crane/dispatcher_status"
roles="dispatcher planner controller simulator mes operator"
topics="crane/job_request crane/job_status crane/stop_command crane/reset_command crane/plan_request crane/plan crane/execute
        crane/controller_status crane/planner_status crane/dispatcher_status crane/telemetry crane/telemetry_monitor
        crane/actuator_command crane/load_handling"

# Who gets each role's key (--owner, checked before anything is issued).
declare -A key_owner
for spec in "${owners[@]}"; do
  case "$spec" in
    *=*) role="${spec%%=*}"; owner="${spec#*=}" ;;
    *) role=""; owner="$spec" ;;
  esac
  [[ "$owner" =~ ^[^:=[:space:]]+:[^:=[:space:]]+$ ]] || die "--owner '$spec': not [ROLE=]UID:GID"
  if [ -z "$role" ]; then
    for r in $roles; do key_owner[$r]="$owner"; done
  elif [[ " $roles " == *" $role "* ]]; then
    key_owner[$role]="$owner"
  else
    die "--owner '$spec': no role '$role' (roles: $roles)"
  fi
done

# Signs $1 (XML) into $2 as S/MIME, the form Fast DDS 2.9 reads (smime -sign -text).
sign() {
  openssl smime -sign -text -in "$1" -out "$2" -signer "$out/ca.cert.pem" -inkey "$out/ca.key.pem"
}

# --- the CA
if [ ! -f "$out/ca.key.pem" ]; then
  openssl ecparam -name prime256v1 -genkey -noout -out "$out/ca.key.pem"
  rm -f "$out/ca.cert.pem"
fi
if [ ! -f "$out/ca.cert.pem" ]; then
  openssl req -new -x509 -sha256 -days "$ca_days" -key "$out/ca.key.pem" -out "$out/ca.cert.pem" \
    -subj "/O=$plant/OU=crane-automation/CN=$plant CA $(openssl rand -hex 4)" \
    -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature"
  say "issued the plant CA: $(openssl x509 -in "$out/ca.cert.pem" -noout -subject -nameopt RFC2253)"
fi

# --- governance
if [ ! -f "$out/governance.xml" ]; then
  {
    cat <<XML
<?xml version="1.0" encoding="UTF-8"?>
<!-- Governance of the crane plant's DDS domains $dmin-$dmax (deploy/security/make-plant-certs.sh).
     Element order is the schema's: Fast DDS 2.9 reads it strictly. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range><min>$dmin</min><max>$dmax</max></id_range>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
      <topic_access_rules>
XML
    for t in $topics; do
      cat <<XML
        <topic_rule>
          <topic_expression>$t</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
XML
    done
    cat <<XML
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
XML
  } >"$out/governance.xml"
  rm -f "$out/governance.p7s"
fi
[ -f "$out/governance.p7s" ] || { sign "$out/governance.xml" "$out/governance.p7s"; say "signed governance.p7s"; }

# --- the roles
for role in $roles; do
  if [ ! -f "$out/$role.key.pem" ]; then
    openssl ecparam -name prime256v1 -genkey -noout -out "$out/$role.key.pem"
    rm -f "$out/$role.cert.pem"
  fi
  if [ ! -f "$out/$role.cert.pem" ]; then
    openssl req -new -sha256 -key "$out/$role.key.pem" -out "$out/$role.csr.pem" \
      -subj "/O=$plant/OU=crane-automation/CN=$role"
    openssl x509 -req -sha256 -days "$cert_days" -in "$out/$role.csr.pem" -CA "$out/ca.cert.pem" \
      -CAkey "$out/ca.key.pem" -set_serial "0x$(openssl rand -hex 8)" -out "$out/$role.cert.pem" \
      -extfile <(printf 'basicConstraints=critical,CA:FALSE\nkeyUsage=critical,digitalSignature,keyAgreement\n') \
      2>/dev/null
    rm -f "$out/$role.csr.pem" "$out/$role.permissions.xml"
    say "issued $role.cert.pem (valid $cert_days days)"
  fi
  if [ ! -f "$out/$role.permissions.xml" ]; then
    subject="$(openssl x509 -in "$out/$role.cert.pem" -noout -subject -nameopt RFC2253 | sed 's/^subject=//')"
    # The grant is valid exactly as long as the certificate (UTC).
    iso() { date -u -d "$(openssl x509 -in "$out/$role.cert.pem" -noout "-$1" | sed 's/^[a-zA-Z]*=//')" +%Y-%m-%dT%H:%M:%S; }
    not_before="$(iso startdate)"
    not_after="$(iso enddate)"
    {
      cat <<XML
<?xml version="1.0" encoding="UTF-8"?>
<!-- Permissions of the crane plant role '$role' (deploy/security/make-plant-certs.sh). -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="crane_$role">
      <subject_name>$subject</subject_name>
      <validity>
        <not_before>$not_before</not_before>
        <not_after>$not_after</not_after>
      </validity>
XML
      for t in ${publish[$role]}; do
        cat <<XML
      <allow_rule>
        <domains><id_range><min>$dmin</min><max>$dmax</max></id_range></domains>
        <publish><topics><topic>$t</topic></topics></publish>
      </allow_rule>
XML
      done
      for t in ${subscribe[$role]}; do
        cat <<XML
      <allow_rule>
        <domains><id_range><min>$dmin</min><max>$dmax</max></id_range></domains>
        <subscribe><topics><topic>$t</topic></topics></subscribe>
      </allow_rule>
XML
      done
      cat <<XML
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
XML
    } >"$out/$role.permissions.xml"
    rm -f "$out/$role.permissions.p7s"
  fi
  [ -f "$out/$role.permissions.p7s" ] || sign "$out/$role.permissions.xml" "$out/$role.permissions.p7s"
done
chmod 644 "$out"/*.cert.pem "$out"/*.xml "$out"/*.p7s

# --- key owners: every key readable by its owner only; --owner hands role keys over
chmod 600 "$out/ca.key.pem" "$out"/*.key.pem
for role in $roles; do
  [ -n "${key_owner[$role]:-}" ] || continue
  chown "${key_owner[$role]}" "$out/$role.key.pem" ||
    die "cannot hand $role.key.pem to ${key_owner[$role]} (chown needs root)"
done
owned=""
for role in $roles; do owned+="${owned:+, }$role $(stat -c %u:%g "$out/$role.key.pem")"; done
say "$out ready: CA, governance and roles ($roles); keys 0600, owned by uid:gid: $owned"
