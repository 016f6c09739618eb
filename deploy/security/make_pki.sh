#!/usr/bin/env bash
# The DDS Security PKI of a run (docs/security.md): CAs, identities, governance, permissions, CRL.
#   deploy/security/make_pki.sh init DIR [--hosts "H1 H2 ..."] [--partitions PATTERN]
#                                        [--domains MIN-MAX] [--days N] [--no-monitor]
#   deploy/security/make_pki.sh add-worker DIR HOST   a certificate and permissions for a new host
#   deploy/security/make_pki.sh revoke DIR NAME       puts NAME's certificate on the CRL
#   deploy/security/make_pki.sh crl DIR               re-signs the CRL (before its next update)
#   deploy/security/make_pki.sh check DIR             verifies every certificate and signature
# init makes an identity CA and a permissions CA (EC P-256), one identity (certificate, key,
# signed permissions) per role: learner, expert, monitor (read-only) and worker-HOST for each
# host of --hosts (default: this host), the two governance documents (encrypted and signed-only)
# signed by the permissions CA, and an empty CRL. Grants name the partitions matching PATTERN
# (default '*': any run name; give the run's name to tie the identities to one run) on domains
# MIN-MAX (default 0-230: Cyclone's governance parser refuses 231 and 232). Certificates,
# permissions and the CRL last N days (default 365), the CAs five times as long, so that
# identities can be reissued without a rotation. Refuses to overwrite an existing DIR/ca (use
# add-worker, revoke, or a new DIR to rotate). docs/security.md is the operator's guide.
set -euo pipefail

usage() { sed -n '2,17p' "$0" >&2; exit 2; }
die() { echo "make_pki.sh: $*" >&2; exit 2; }
command -v openssl > /dev/null || die "openssl not found (apt-get install openssl)"

# What each role may write and read: the topic names of common/transport/topics.h. The learner
# reads LearnerStatus (a second learner on the run refuses to start) and the workers read it
# too (which learner to follow, which batch it misses, when it is finished); it reads RunInfo
# back to see a second writer claim its incarnation (docs/operations.md, "Contested streams").
role_publish() {
  case "$1" in
    learner) echo "PolicyWeights RunInfo LearnerStatus" ;;
    worker) echo "Trajectory UavState WorkerStatus" ;;
    expert) echo "ExpertSamples ExpertStatus" ;;
    monitor) echo "" ;;
  esac
}
role_subscribe() {
  case "$1" in
    learner) echo "Trajectory ExpertSamples WorkerStatus LearnerStatus RunInfo" ;;
    worker) echo "PolicyWeights RunInfo UavState LearnerStatus" ;;
    expert) echo "RunInfo LearnerStatus" ;;
    monitor) echo "RunInfo LearnerStatus WorkerStatus ExpertStatus" ;;
  esac
}

# --- the openssl CA database (index, serial, CRL number) behind issuing and revoking ---
ca_conf() {  # ca_conf DIR NAME: DIR/ca/NAME.cnf for `openssl ca`
  local d=$1/ca name=$2
  mkdir -p "$d/$name.db"
  [ -f "$d/$name.db/index.txt" ] || : > "$d/$name.db/index.txt"
  [ -f "$d/$name.db/serial" ] || openssl rand -hex 16 > "$d/$name.db/serial"
  [ -f "$d/$name.db/crlnumber" ] || echo 01 > "$d/$name.db/crlnumber"
  cat > "$d/$name.cnf" << EOF
[ ca ]
default_ca = this
[ this ]
dir = $d/$name.db
database = \$dir/index.txt
serial = \$dir/serial
crlnumber = \$dir/crlnumber
new_certs_dir = \$dir
certificate = $d/$name.pem
private_key = $d/$name.key
default_md = sha256
policy = any
unique_subject = no
copy_extensions = none
x509_extensions = leaf
[ any ]
organizationName = supplied
organizationalUnitName = optional
commonName = supplied
[ leaf ]
basicConstraints = critical, CA:FALSE
keyUsage = critical, digitalSignature, keyAgreement
subjectKeyIdentifier = hash
authorityKeyIdentifier = keyid
EOF
}

make_ca() {  # make_ca DIR NAME SUBJECT DAYS
  local d=$1/ca
  # digitalSignature: the permissions CA signs the S/MIME documents itself, and PKCS7_verify
  # checks the signer for the S/MIME signing purpose ("unsuitable certificate purpose").
  openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes -sha256 \
    -keyout "$d/$2.key" -out "$d/$2.pem" -days "$4" -subj "$3" \
    -addext "basicConstraints=critical,CA:TRUE" \
    -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature" 2> /dev/null
  chmod 600 "$d/$2.key"
  cp "$d/$2.pem" "$1/$2.pem"
  ca_conf "$1" "$2"
}

sign_smime() {  # sign_smime DIR IN.xml OUT.p7s: S/MIME signed by the permissions CA
  openssl smime -sign -text -in "$2" -out "$3" -signer "$1/ca/permissions_ca.pem" \
    -inkey "$1/ca/permissions_ca.key"
}

subject_of() {  # the certificate subject of identity NAME, as openssl takes it
  echo "/O=uavmec/OU=$run_label/CN=$1"
}

# The subject as the permissions document names it (Cyclone compares it with the certificate's
# subject attribute by attribute, so the order does not matter).
subject_dn() { echo "CN=$1,OU=$run_label,O=uavmec"; }

topics_xml() {  # topics_xml TOPIC...: <topic> lines
  local t
  for t in "$@"; do printf '              <topic>%s</topic>\n' "$t"; done
}

# The document travels in clear in the authentication handshake (as the specification has it), so
# its comment names no topic: the capture test counts topic names outside <topic> elements.
write_permissions() {  # write_permissions DIR NAME ROLE
  local dir=$1 name=$2 role=$3 id=$1/identities/$2
  local now until
  now=$(date -u +%Y-%m-%dT%H:%M:%S)
  until=$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)
  # shellcheck disable=SC2046
  {
    cat << EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- uavmec permissions of identity '$name' (role $role), made by deploy/security/make_pki.sh.
     Only the listed topics, in partitions matching '$partitions' and the stream partitions under
     them ('$partitions/*': one per world, one per UAV), on domains $dmin-$dmax;
     everything else is denied. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="uavmec_$name">
      <subject_name>$(subject_dn "$name")</subject_name>
      <validity>
        <not_before>$now</not_before>
        <not_after>$until</not_after>
      </validity>
      <allow_rule>
        <domains><id_range><min>$dmin</min><max>$dmax</max></id_range></domains>
EOF
    if [ -n "$(role_publish "$role")" ]; then
      cat << EOF
        <publish>
          <topics>
$(topics_xml $(role_publish "$role"))
          </topics>
          <partitions><partition>$partitions</partition><partition>$partitions/*</partition></partitions>
        </publish>
EOF
    fi
    cat << EOF
        <subscribe>
          <topics>
$(topics_xml $(role_subscribe "$role"))
          </topics>
          <partitions><partition>$partitions</partition><partition>$partitions/*</partition></partitions>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  } > "$id/permissions.xml"
  sign_smime "$dir" "$id/permissions.xml" "$id/permissions.p7s"
}

issue() {  # issue DIR NAME ROLE: key, certificate (identity CA) and permissions (permissions CA)
  local dir=$1 name=$2 role=$3 id=$1/identities/$2
  [ ! -e "$id/cert.pem" ] || die "identity '$name' exists already in $dir (revoke it first)"
  mkdir -p "$id"
  openssl req -new -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes -sha256 \
    -keyout "$id/key.pem" -out "$id/request.csr" -subj "$(subject_of "$name")" 2> /dev/null
  chmod 600 "$id/key.pem"
  openssl ca -batch -notext -config "$dir/ca/identity_ca.cnf" -days "$days" \
    -in "$id/request.csr" -out "$id/cert.pem" 2> "$id/issue.log" ||
    { cat "$id/issue.log" >&2; die "openssl ca refused to issue '$name'"; }
  rm -f "$id/request.csr" "$id/issue.log"
  echo "$role" > "$id/role"
  write_permissions "$dir" "$name" "$role"
  echo "issued $name (role $role): $id"
}

governance() {  # governance DIR FILE KIND: KIND ENCRYPT (everything) or SIGN (signed-only)
  local dir=$1 file=$2 kind=$3
  cat > "$dir/$file.xml" << EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- uavmec governance ($kind), made by deploy/security/make_pki.sh: only authenticated
     participants with a grant join domains $dmin-$dmax; discovery, liveliness and every RTPS
     message are protected ($kind), and so is every topic's data; reads and writes are checked
     against each participant's permissions. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>$dmin</min><max>$dmax</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>$kind</discovery_protection_kind>
      <liveliness_protection_kind>$kind</liveliness_protection_kind>
      <rtps_protection_kind>$kind</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>$kind</metadata_protection_kind>
          <data_protection_kind>$kind</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
  sign_smime "$dir" "$dir/$file.xml" "$dir/$file.p7s"
}

make_crl() {  # the identity CA's CRL, valid for $days days
  openssl ca -gencrl -config "$1/ca/identity_ca.cnf" -crldays "$days" -out "$1/crl.pem" 2> /dev/null
}

load_settings() {
  [ -f "$1/pki.conf" ] || die "$1 is not a PKI made by this script (no pki.conf)"
  # shellcheck disable=SC1091
  . "$1/pki.conf"
}

cmd=${1:-}
[ $# -ge 2 ] || usage
dir=$2
shift 2
case "$cmd" in
  init)
    hosts=$(hostname) partitions='*' dmin=0 dmax=230 days=365 monitor=1
    while [ $# -gt 0 ]; do
      case "$1" in
        --hosts) hosts=$2; shift 2 ;;
        --partitions) partitions=$2; shift 2 ;;
        --domains) dmin=${2%-*} dmax=${2#*-}; shift 2 ;;
        --days) days=$2; shift 2 ;;
        --no-monitor) monitor=0; shift ;;
        *) usage ;;
      esac
    done
    [[ "$partitions" =~ ^[A-Za-z0-9_.*?-]+$ ]] || die "--partitions '$partitions': letters, digits, _ - . and the wildcards * ?"
    [[ "$dmin" =~ ^[0-9]+$ && "$dmax" =~ ^[0-9]+$ ]] || die "--domains MIN-MAX, two numbers"
    [ "$dmin" -le "$dmax" ] && [ "$dmax" -le 230 ] ||
      die "--domains $dmin-$dmax: MIN <= MAX <= 230 (Cyclone cannot parse a governance beyond 230)"
    [ ! -e "$dir/ca" ] || die "$dir/ca exists: a PKI is there already (add-worker, revoke, or a new DIR)"
    mkdir -p "$dir/ca" "$dir/identities"
    chmod 700 "$dir/ca"
    run_label="run-$(date -u +%Y%m%d%H%M%S)-$(openssl rand -hex 4)"
    printf 'run_label=%q\npartitions=%q\ndmin=%q\ndmax=%q\ndays=%q\n' \
      "$run_label" "$partitions" "$dmin" "$dmax" "$days" > "$dir/pki.conf"
    make_ca "$dir" identity_ca "/O=uavmec/OU=$run_label/CN=uavmec identity CA" $((5 * days))
    make_ca "$dir" permissions_ca "/O=uavmec/OU=$run_label/CN=uavmec permissions CA" $((5 * days))
    governance "$dir" governance ENCRYPT
    governance "$dir" governance_signed SIGN
    make_crl "$dir"
    issue "$dir" learner learner
    issue "$dir" expert expert
    [ "$monitor" -eq 0 ] || issue "$dir" monitor monitor
    for h in $hosts; do issue "$dir" "worker-$h" worker; done
    echo "PKI in $dir (CA keys in $dir/ca: keep them off the run's hosts)"
    ;;
  add-worker)
    [ $# -eq 1 ] || usage
    [[ "$1" =~ ^[A-Za-z0-9_.-]+$ ]] || die "host name '$1': letters, digits, _ - ."
    load_settings "$dir"
    issue "$dir" "worker-$1" worker
    ;;
  revoke)
    [ $# -eq 1 ] || usage
    load_settings "$dir"
    id=$dir/identities/$1
    [ -f "$id/cert.pem" ] || die "no identity '$1' in $dir/identities"
    openssl ca -config "$dir/ca/identity_ca.cnf" -revoke "$id/cert.pem" 2> /dev/null ||
      die "openssl ca could not revoke $id/cert.pem"
    make_crl "$dir"
    mkdir -p "$dir/revoked"
    mv "$id" "$dir/revoked/$1.$(date -u +%Y%m%d%H%M%S)"
    echo "revoked $1: copy $dir/crl.pem to every host of the run and restart its processes"
    ;;
  crl)
    load_settings "$dir"
    make_crl "$dir"
    echo "new CRL in $dir/crl.pem: copy it to every host"
    ;;
  check)
    load_settings "$dir"
    bad=0
    for id in "$dir"/identities/*/; do
      openssl verify -CAfile "$dir/identity_ca.pem" -CRLfile "$dir/crl.pem" -crl_check \
        "$id/cert.pem" > /dev/null 2>&1 || { echo "BAD certificate $id"; bad=1; }
      openssl smime -verify -in "$id/permissions.p7s" -CAfile "$dir/permissions_ca.pem" \
        > /dev/null 2>&1 || { echo "BAD permissions $id"; bad=1; }
    done
    for g in governance governance_signed; do
      openssl smime -verify -in "$dir/$g.p7s" -CAfile "$dir/permissions_ca.pem" > /dev/null 2>&1 ||
        { echo "BAD $g.p7s"; bad=1; }
    done
    [ "$bad" -eq 0 ] && echo "every certificate, permissions document and governance verifies"
    exit "$bad"
    ;;
  *) usage ;;
esac
