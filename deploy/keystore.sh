#!/usr/bin/env bash
# Makes a DDS Security keystore for deformd with openssl, in the layout `ros2 security` (sros2)
# creates, so deformd, deformctl and ROS 2 nodes can share it:
#   KEYSTORE/public/ca.cert.pem (+ identity_ca.cert.pem, permissions_ca.cert.pem links to it)
#   KEYSTORE/private/ca.key.pem (+ identity_ca.key.pem, permissions_ca.key.pem links to it)
#   KEYSTORE/enclaves/governance.xml, governance.p7s
#   KEYSTORE/enclaves/<enclave>/{identity_ca.cert.pem, permissions_ca.cert.pem, governance.p7s}
#     (links) and cert.pem, key.pem, permissions.xml, permissions.p7s
#
#   deploy/keystore.sh create KEYSTORE [--domain ID]
#   deploy/keystore.sh enclave KEYSTORE ENCLAVE ROLE [--domain ID] [--publish TOPIC]...
#                                                   [--subscribe TOPIC]...
#
# create: one CA (prime256v1, as DDS Security §9.3.1 and sros2) that is both identity and
#   permissions CA, and a governance that admits only authenticated participants, encrypts
#   discovery, liveliness and every topic's data and metadata, and checks every topic's readers and
#   writers against their permissions.
# enclave: a key and a certificate (CN=ENCLAVE) signed by the CA, and permissions for ROLE:
#   deformd  what deformd itself reads and writes: maps, requests and (for a standby) the
#            primary's replies in; replies, trajectories, status and ros_discovery_info out
#   client   send plan requests, read replies, status and trajectories; no map publishing
#   mapper   publish maps (rt/octomap_binary), read status
#   cell     client and mapper together: everything a cell's client does
#   none     nothing but ros_discovery_info (an authenticated participant with no rights)
# --publish / --subscribe add DDS topic names (e.g. rt/arm/joint_trajectory, a controller topic set
# in an object's ros2 section) to the role's. --domain restricts governance or permissions to one
# DDS domain id; by default they hold for 0..232.
# Signing is `openssl smime -sign -text` (cleartext S/MIME, as sros2 signs). Needs only openssl.
set -euo pipefail

usage() {
  sed -n '10,12p' "$0" | sed 's/^# \{0,1\}//' >&2
  exit 2
}
die() {
  echo "keystore.sh: error: $*" >&2
  exit 1
}

domains_xml() {  # $1: a domain id, or empty for all
  if [[ -n "$1" ]]; then
    printf '<domains><id>%s</id></domains>' "$1"
  else
    printf '<domains><id_range><min>0</min><max>232</max></id_range></domains>'
  fi
}

check_domain() {
  [[ "$1" =~ ^[0-9]+$ ]] && (("$1" <= 232)) || die "--domain must be a DDS domain id 0..232, got '$1'"
}

sign() {  # $1: ca dir (keystore), $2: in, $3: out
  openssl smime -sign -text -in "$2" -out "$3" -signer "$1/public/permissions_ca.cert.pem" \
    -inkey "$1/private/permissions_ca.key.pem" 2>/dev/null || die "could not sign $2"
}

create() {
  local ks="$1" domain="$2"
  [[ -e "$ks/enclaves/governance.p7s" ]] && die "$ks already holds a keystore (enclaves/governance.p7s)"
  mkdir -p "$ks/public" "$ks/private" "$ks/enclaves"
  chmod 700 "$ks/private"
  openssl ecparam -name prime256v1 -genkey -noout -out "$ks/private/ca.key.pem" 2>/dev/null
  chmod 600 "$ks/private/ca.key.pem"
  openssl req -new -x509 -sha256 -days 3650 -key "$ks/private/ca.key.pem" \
    -subj "/CN=deformd keystore CA" -addext "basicConstraints=critical,CA:TRUE,pathlen:1" \
    -out "$ks/public/ca.cert.pem" 2>/dev/null || die "openssl could not make the CA certificate"
  local name
  for name in identity_ca permissions_ca; do
    ln -sfn ca.cert.pem "$ks/public/$name.cert.pem"
    ln -sfn ca.key.pem "$ks/private/$name.key.pem"
  done
  local all_topics=(rt/octomap_binary "rq/deformd/*" "rr/deformd/*" "rt/deformd/*" ros_discovery_info "*")
  {
    cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
    xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      $(domains_xml "$domain")
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>SIGN</rtps_protection_kind>
      <topic_access_rules>
EOF
    local t
    for t in "${all_topics[@]}"; do
      cat <<EOF
        <topic_rule>
          <topic_expression>$t</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
EOF
    done
    cat <<EOF
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
  } >"$ks/enclaves/governance.xml"
  sign "$ks" "$ks/enclaves/governance.xml" "$ks/enclaves/governance.p7s"
  echo "keystore.sh: made keystore $ks"
}

topics_xml() {  # $1: publish|subscribe, rest: topics
  local kind="$1"
  shift
  (($# > 0)) || return 0
  printf '        <%s><topics>' "$kind"
  local t
  for t in "$@"; do printf '<topic>%s</topic>' "$t"; done
  printf '</topics></%s>\n' "$kind"
}

enclave() {
  local ks="$1" name="$2" role="$3" domain="$4"
  shift 4
  local -a pub sub
  case "$role" in
    deformd)
      pub=(rr/deformd/planReply "rt/deformd/*")
      sub=(rt/octomap_binary rq/deformd/planRequest rr/deformd/planReply rt/deformd/status) ;;
    client)
      pub=(rq/deformd/planRequest)
      sub=(rr/deformd/planReply "rt/deformd/*") ;;
    mapper)
      pub=(rt/octomap_binary)
      sub=(rt/deformd/status) ;;
    cell)
      pub=(rq/deformd/planRequest rt/octomap_binary)
      sub=(rr/deformd/planReply "rt/deformd/*") ;;
    none)
      pub=()
      sub=() ;;
    *) die "unknown role '$role': use deformd, client, mapper, cell or none" ;;
  esac
  pub+=(ros_discovery_info)
  sub+=(ros_discovery_info)
  while (($# > 0)); do
    case "$1" in
      --publish) (($# >= 2)) || usage; pub+=("$2"); shift 2 ;;
      --subscribe) (($# >= 2)) || usage; sub+=("$2"); shift 2 ;;
      *) usage ;;
    esac
  done
  [[ -f "$ks/enclaves/governance.p7s" && -f "$ks/private/permissions_ca.key.pem" ]] ||
    die "$ks is not a keystore (no enclaves/governance.p7s or private/permissions_ca.key.pem): run 'create' first"
  [[ "$name" =~ ^(/[A-Za-z_][A-Za-z0-9_]*)+$ ]] ||
    die "enclave must be an absolute ROS 2 name such as /deformd or /cell/client, got '$name'"
  local dir="$ks/enclaves${name}"
  mkdir -p "$dir"
  local rel
  rel="$(realpath --relative-to="$dir" "$ks")"
  ln -sfn "$rel/public/identity_ca.cert.pem" "$dir/identity_ca.cert.pem"
  ln -sfn "$rel/public/permissions_ca.cert.pem" "$dir/permissions_ca.cert.pem"
  ln -sfn "$rel/enclaves/governance.p7s" "$dir/governance.p7s"
  openssl ecparam -name prime256v1 -genkey -noout -out "$dir/key.ec.pem" 2>/dev/null
  openssl pkcs8 -topk8 -nocrypt -in "$dir/key.ec.pem" -out "$dir/key.pem"
  rm -f "$dir/key.ec.pem"
  chmod 600 "$dir/key.pem"
  openssl req -new -sha256 -key "$dir/key.pem" -subj "/CN=${name//\//\\/}" -out "$dir/cert.csr" 2>/dev/null
  openssl x509 -req -sha256 -days 3650 -in "$dir/cert.csr" -CA "$ks/public/identity_ca.cert.pem" \
    -CAkey "$ks/private/identity_ca.key.pem" -CAcreateserial -CAserial "$ks/private/ca.srl" \
    -extfile <(echo "basicConstraints=critical,CA:FALSE") -out "$dir/cert.pem" 2>/dev/null ||
    die "openssl could not sign the certificate of $name"
  rm -f "$dir/cert.csr"
  # A day back, as sros2 does, so a peer whose clock is a little behind accepts the grant.
  local not_before not_after
  not_before="$(date -u -d '-1 day' +%Y-%m-%dT%H:%M:%S)"
  not_after="$(date -u -d '+10 years' +%Y-%m-%dT%H:%M:%S)"
  cat >"$dir/permissions.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
    xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="${name}">
      <subject_name>CN=${name}</subject_name>
      <validity>
        <not_before>${not_before}</not_before>
        <not_after>${not_after}</not_after>
      </validity>
      <allow_rule>
        $(domains_xml "$domain")
$(topics_xml publish "${pub[@]}")
$(topics_xml subscribe "${sub[@]}")
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  sign "$ks" "$dir/permissions.xml" "$dir/permissions.p7s"
  echo "keystore.sh: made enclave $name ($role) in $ks"
}

command -v openssl >/dev/null || die "openssl is not installed (deploy/bootstrap.sh installs it)"
(($# >= 2)) || usage
verb="$1"
ks="$2"
shift 2
domain=""
args=()
while (($# > 0)); do
  case "$1" in
    --domain) (($# >= 2)) || usage; check_domain "$2"; domain="$2"; shift 2 ;;
    *) args+=("$1"); shift ;;
  esac
done
case "$verb" in
  create) ((${#args[@]} == 0)) || usage; create "$ks" "$domain" ;;
  enclave)
    ((${#args[@]} >= 2)) || usage
    enclave "$ks" "${args[0]}" "${args[1]}" "$domain" "${args[@]:2}" ;;
  *) usage ;;
esac
