#!/usr/bin/env bash
# tools/aero secure: a lab's DDS-Security material, made with openssl (docs/DESIGN.md,
# "DDS-Security"; README, "Security"). Two CAs: the identity CA certifies who a process is,
# the permissions CA signs what each identity may do (and the domain's governance). One
# identity per role: plant, estimator, setpoint, recorder, operator, controller.<id>.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
CONFIG="${AERO_CONFIG_DIR:-$ROOT/deploy/config}"
# Who may do what, and which identities a lab holds, are the planner's (common/plan/topology.h).
PLAN_TOOL="${AERO_BUILD_DIR:-$ROOT/build}/tools/cli/aero_plan"
DOMAINS_MIN=0 DOMAINS_MAX=232  # AERO_DOMAIN_ID's range

die() { echo "aero secure: $*" >&2; exit 2; }

usage() {
  cat <<'USAGE'
usage: tools/aero secure init --out DIR [--controller ID]... [--days N] [--ca-days N] [--lab NAME] [--force]
       tools/aero secure add --dir DIR --controller ID [--days N]
       tools/aero secure renew --dir DIR NAME... | --all [--days N]
       tools/aero secure revoke --dir DIR NAME...
       tools/aero secure show --dir DIR

  init     a new lab in DIR: an identity CA and a permissions CA (EC P-256), the signed
           governance, and for every role (plant, estimator, setpoint, recorder, operator)
           and every controller id (those of deploy/config/controllers/*.pbtxt and each
           --controller ID) a key, a certificate and signed permissions. DIR must not exist
           or be empty; --force replaces an existing lab (a DIR with ca/identity_ca.pem),
           never anything else.
  add      a new controller identity in an existing lab
  renew    a new key and certificate for NAME (same subject), its permissions signed again
           for the new validity; the old certificate is revoked
  revoke   NAME's certificate on the lab's revocation list (ca/identity_crl.pem): every
           process that loads the new list refuses it
  show     every identity, its certificate's validity and whether it verifies

  --days N     validity of certificates and permissions (default 365)
  --ca-days N  validity of the two CAs and of the revocation list (default 3650)
  --lab NAME   the organizational unit of every subject (default: aero-lab)

Keep DIR/ca/private (the CAs' keys and database) off the machines that run the loop: they
need DIR/ca/*.pem, DIR/governance.p7s and their own DIR/identities/NAME only.
USAGE
}

# ---- the CAs ----

ca_config() {  # name dir: an `openssl ca` configuration for one CA
  cat <<EOF
[ ca ]
default_ca = lab_ca
[ lab_ca ]
dir = $2
database = \$dir/index.txt
new_certs_dir = \$dir/newcerts
serial = \$dir/serial
crlnumber = \$dir/crlnumber
certificate = $2/$1.pem
private_key = $2/$1.key
default_md = sha256
policy = by_name
unique_subject = no
copy_extensions = none
default_crl_days = ${CA_DAYS}
[ by_name ]
organizationName = supplied
organizationalUnitName = supplied
commonName = supplied
[ leaf ]
basicConstraints = critical, CA:FALSE
keyUsage = critical, digitalSignature, keyAgreement
subjectKeyIdentifier = hash
authorityKeyIdentifier = keyid
[ req ]
distinguished_name = req_dn
prompt = no
[ req_dn ]
[ ca_ext ]
basicConstraints = critical, CA:TRUE
# digitalSignature: the permissions CA signs S/MIME documents itself (Fast DDS verifies the
# governance and the permissions against it as their signer).
keyUsage = critical, keyCertSign, cRLSign, digitalSignature
subjectKeyIdentifier = hash
EOF
}

new_key() { openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$1" 2>/dev/null; chmod 600 "$1"; }

make_ca() {  # name ("identity_ca" or "permissions_ca")
  local name="$1" priv="$DIR/ca/private/$1"
  mkdir -p "$priv/newcerts"
  : > "$priv/index.txt"
  echo 1000 > "$priv/serial"
  echo 1000 > "$priv/crlnumber"
  ca_config "$name" "$priv" > "$priv/openssl.cnf"
  new_key "$priv/$name.key"
  openssl req -new -x509 -config "$priv/openssl.cnf" -extensions ca_ext -days "$CA_DAYS" \
    -key "$priv/$name.key" -subj "/O=AERO/OU=$LAB/CN=$LAB $name" -out "$priv/$name.pem" 2>/dev/null
  cp "$priv/$name.pem" "$DIR/ca/$name.pem"
}

crl() {  # the identity CA's revocation list, made again
  local priv="$DIR/ca/private/identity_ca"
  openssl ca -batch -config "$priv/openssl.cnf" -gencrl -out "$DIR/ca/identity_crl.pem" 2>/dev/null \
    || die "cannot make the revocation list"
}

# ---- documents ----

utc() { date -u -d "$1" +%Y-%m-%dT%H:%M:%S; }

domains() {
  echo "<domains><id_range><min>$DOMAINS_MIN</min><max>$DOMAINS_MAX</max></id_range></domains>"
}

topics() { printf "<topic>%s</topic>" "$@"; }

# publish TOPICS / subscribe TOPICS inside one allow_rule, in the default partition.
rule() {  # "pub topics" "sub topics"
  echo "      <allow_rule>"
  echo "        $(domains)"
  if [[ -n "$1" ]]; then echo "        <publish><topics>$(topics $1)</topics></publish>"; fi
  if [[ -n "$2" ]]; then echo "        <subscribe><topics>$(topics $2)</topics></subscribe>"; fi
  echo "      </allow_rule>"
}

# aero/command in partitions matching `pattern`, as a publisher or a subscriber. A rule of its
# own: Fast DDS decides by the first rule naming the topic, and checks the partitions of
# every criterion of that rule, so no other topic may share it.
command_rule() {  # publish|subscribe pattern
  echo "      <allow_rule>"
  echo "        $(domains)"
  echo "        <$1><topics><topic>aero/command</topic></topics><partitions><partition>$2</partition></partitions></$1>"
  echo "      </allow_rule>"
}

# What each role may do, as the planner grants it (aero_plan grant): only the plant writes
# sensors, applied and status; only the estimator state; only the operator select; controller
# X commands in aero.controller.X only.
grant_rules() {  # name
  [[ -x "$PLAN_TOOL" ]] || die "$PLAN_TOOL is not built (tools/aero build)"
  local g pub sub part
  g=$("$PLAN_TOOL" grant "$1") || exit 2
  pub=$(jq -r '.publish | join(" ")' <<< "$g")
  sub=$(jq -r '.subscribe | join(" ")' <<< "$g")
  rule "$pub" "$sub"
  part=$(jq -r '.command_publish // empty' <<< "$g")
  if [[ -n "$part" ]]; then command_rule publish "$part"; fi
  part=$(jq -r '.command_subscribe // empty' <<< "$g")
  if [[ -n "$part" ]]; then command_rule subscribe "$part"; fi
}

permissions_xml() {  # name subject not_before not_after rules
  cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- $1's permissions in the AERO lab $LAB; made by tools/aero secure, signed by the permissions CA. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$1">
      <subject_name>$2</subject_name>
      <validity><not_before>$3</not_before><not_after>$4</not_after></validity>
$5
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
}

# The domain's rules (docs/DESIGN.md, "DDS-Security"): no unauthenticated participant, every
# topic read- and write-controlled, discovery and liveliness signed, every submessage signed
# (AES-GMAC: the payload, its sequence number and the reliability messages; integrity, not
# secrecy). Not SIGN_WITH_ORIGIN_AUTHENTICATION: it made a secured lockstep run 1.7x slower
# again (measured), and what it adds (a certified reader cannot forge its writer's samples to
# the other readers) is about insiders, not the outsiders this keeps out.
governance_xml() {
  local rule_of
  rule_of() {  # expression metadata
    cat <<EOF
        <topic_rule>
          <topic_expression>$1</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>$2</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>
EOF
  }
  cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- The AERO lab $LAB's DDS-Security governance; made by tools/aero secure, signed by the permissions CA. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      $(domains)
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>SIGN</discovery_protection_kind>
      <liveliness_protection_kind>SIGN</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
$(rule_of '*' SIGN)
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
}

sign() {  # in.xml out.p7s: S/MIME, clear-signed by the permissions CA, as Fast DDS reads it
  local priv="$DIR/ca/private/permissions_ca"
  openssl smime -sign -text -in "$1" -out "$2" -signer "$priv/permissions_ca.pem" \
    -inkey "$priv/permissions_ca.key" 2>/dev/null || die "cannot sign $1"
}

# ---- identities ----

subject_of() { openssl x509 -in "$1" -noout -subject -nameopt RFC2253 | sed 's/^subject=//'; }

issue() {  # name: a new key, a certificate from the identity CA, signed permissions
  local name="$1" id="$DIR/identities/$1" priv="$DIR/ca/private/identity_ca"
  local rules
  rules=$(grant_rules "$name") || exit 2  # a role without permissions stops here, not in a document
  mkdir -p "$id"
  new_key "$id/key.pem"
  openssl req -new -config "$priv/openssl.cnf" -key "$id/key.pem" \
    -subj "/O=AERO/OU=$LAB/CN=$name" -out "$id/request.pem" 2>/dev/null
  openssl ca -batch -config "$priv/openssl.cnf" -extensions leaf -days "$DAYS" \
    -in "$id/request.pem" -out "$id/cert.pem" -notext 2>/dev/null || die "cannot certify $name"
  rm -f "$id/request.pem"
  local start end
  start=$(utc "$(openssl x509 -in "$id/cert.pem" -noout -startdate | cut -d= -f2)")
  end=$(utc "$(openssl x509 -in "$id/cert.pem" -noout -enddate | cut -d= -f2)")
  permissions_xml "$name" "$(subject_of "$id/cert.pem")" "$start" "$end" "$rules" > "$id/permissions.xml"
  sign "$id/permissions.xml" "$id/permissions.p7s"
}

check_id() {  # a controller id the planner grants (it names a DDS partition)
  [[ -x "$PLAN_TOOL" ]] || die "$PLAN_TOOL is not built (tools/aero build)"
  "$PLAN_TOOL" grant "controller.$1" >/dev/null || exit 2
}

lab_of() {  # DIR: the lab's name, from its identity CA
  openssl x509 -in "$1/ca/identity_ca.pem" -noout -subject -nameopt RFC2253,sep_multiline 2>/dev/null |
    sed -n 's/^ *OU=//p' | head -n1
}

need_lab() {
  [[ -n "$DIR" ]] || die "--dir DIR is required"
  [[ -f "$DIR/ca/identity_ca.pem" && -d "$DIR/ca/private/identity_ca" ]] ||
    die "$DIR is not a lab with its CAs (tools/aero secure init --out DIR)"
  DIR="$(cd "$DIR" && pwd)"
  LAB="$(lab_of "$DIR")"
}

# ---- commands ----

cmd_init() {
  local force=0 controllers=()
  DIR="" DAYS=365 CA_DAYS=3650 LAB=aero-lab
  while [[ $# -gt 0 ]]; do
    case "$1" in
      --out) DIR="$2"; shift 2 ;;
      --controller) check_id "$2"; controllers+=("$2"); shift 2 ;;
      --days) DAYS="$2"; shift 2 ;;
      --ca-days) CA_DAYS="$2"; shift 2 ;;
      --lab) LAB="$2"; shift 2 ;;
      --force) force=1; shift ;;
      --help|-h) usage; exit 0 ;;
      *) die "unknown option '$1' (tools/aero secure --help)" ;;
    esac
  done
  [[ -n "$DIR" ]] || die "init needs --out DIR"
  [[ "$DAYS" =~ ^[0-9]+$ && "$CA_DAYS" =~ ^[0-9]+$ && $DAYS -ge 1 && $CA_DAYS -ge $DAYS ]] ||
    die "--days and --ca-days must be whole days, --ca-days at least --days"
  [[ "$LAB" =~ ^[A-Za-z0-9_.-]{1,40}$ ]] || die "--lab must be 1 to 40 characters of A-Z a-z 0-9 _ . -"
  if [[ -e "$DIR" && ! -d "$DIR" ]]; then die "$DIR exists and is not a directory"; fi
  if [[ -d "$DIR" && -n "$(ls -A "$DIR")" ]]; then
    ((force)) || die "$DIR exists and is not empty: not written over (--force replaces a lab)"
    [[ -f "$DIR/ca/identity_ca.pem" ]] ||
      die "$DIR is not a lab (no ca/identity_ca.pem): not replaced, even with --force"
    rm -rf "${DIR:?}/ca" "${DIR:?}/identities" "${DIR:?}/governance.xml" "${DIR:?}/governance.p7s"
  fi
  command -v openssl >/dev/null || die "openssl is missing (tools/aero setup)"
  mkdir -p "$DIR/ca/private" "$DIR/identities" || die "cannot create $DIR"
  DIR="$(cd "$DIR" && pwd)"
  chmod 700 "$DIR/ca/private"
  umask 077
  make_ca identity_ca
  make_ca permissions_ca
  governance_xml > "$DIR/governance.xml"
  sign "$DIR/governance.xml" "$DIR/governance.p7s"
  crl
  # Every role, and a controller.ID for each controller of the configs (not a self-tuning
  # one: two ids from one participant, which one identity per id cannot secure) and each
  # --controller ID.
  local names name extra=()
  for name in "${controllers[@]}"; do extra+=(--controller "$name"); done
  names=$("$PLAN_TOOL" lab --config-dir "$CONFIG" "${extra[@]}" | jq -r '.identities[]') || exit 2
  for name in $names; do
    [[ -d "$DIR/identities/$name" ]] || issue "$name"
  done
  chmod -R go+rX "$DIR/ca"/*.pem "$DIR/governance.p7s" "$DIR/governance.xml" 2>/dev/null || true
  echo "aero secure: lab '$LAB' in $DIR: $(ls "$DIR/identities" | wc -l) identities, valid $DAYS days" >&2
  echo "  run with: tools/aero run --secure $DIR   (or AERO_SECURE_DIR=$DIR)" >&2
  echo "  keep $DIR/ca/private off the machines that run the loop" >&2
}

cmd_add() {
  local controller=""
  DIR="" DAYS=365
  while [[ $# -gt 0 ]]; do
    case "$1" in
      --dir) DIR="$2"; shift 2 ;;
      --controller) check_id "$2"; controller="$2"; shift 2 ;;
      --days) DAYS="$2"; shift 2 ;;
      *) die "unknown option '$1'" ;;
    esac
  done
  need_lab
  [[ -n "$controller" ]] || die "add needs --controller ID"
  [[ ! -e "$DIR/identities/controller.$controller" ]] ||
    die "controller.$controller exists in $DIR (renew it instead)"
  umask 077
  issue "controller.$controller"
  echo "aero secure: controller.$controller added to $DIR" >&2
}

revoke_one() {  # name
  local cert="$DIR/identities/$1/cert.pem" priv="$DIR/ca/private/identity_ca"
  [[ -f "$cert" ]] || die "no identity '$1' in $DIR"
  openssl ca -batch -config "$priv/openssl.cnf" -revoke "$cert" 2>/dev/null ||
    die "cannot revoke $1 (already revoked?)"
}

cmd_revoke() {
  local names=()
  DIR="" CA_DAYS=3650
  while [[ $# -gt 0 ]]; do
    case "$1" in
      --dir) DIR="$2"; shift 2 ;;
      -*) die "unknown option '$1'" ;;
      *) names+=("$1"); shift ;;
    esac
  done
  need_lab
  ((${#names[@]} > 0)) || die "revoke needs the identities to revoke"
  local n
  for n in "${names[@]}"; do revoke_one "$n"; done
  crl
  echo "aero secure: revoked ${names[*]}; copy $DIR/ca/identity_crl.pem to every machine" >&2
}

cmd_renew() {
  local names=() all=0
  DIR="" DAYS=365 CA_DAYS=3650
  while [[ $# -gt 0 ]]; do
    case "$1" in
      --dir) DIR="$2"; shift 2 ;;
      --days) DAYS="$2"; shift 2 ;;
      --all) all=1; shift ;;
      -*) die "unknown option '$1'" ;;
      *) names+=("$1"); shift ;;
    esac
  done
  need_lab
  ((all)) && mapfile -t names < <(ls "$DIR/identities")
  ((${#names[@]} > 0)) || die "renew needs the identities to renew (or --all)"
  umask 077
  local n
  for n in "${names[@]}"; do
    [[ -d "$DIR/identities/$n" ]] || die "no identity '$n' in $DIR"
    revoke_one "$n"
    issue "$n"
  done
  crl
  echo "aero secure: renewed ${names[*]} for $DAYS days; the old certificates are revoked" >&2
}

cmd_show() {
  DIR=""
  while [[ $# -gt 0 ]]; do
    case "$1" in
      --dir) DIR="$2"; shift 2 ;;
      *) die "unknown option '$1'" ;;
    esac
  done
  [[ -f "$DIR/ca/identity_ca.pem" ]] || die "$DIR is not a lab"
  local id verdict crl=()
  [[ -f "$DIR/ca/identity_crl.pem" ]] && crl=(-crl_check -CRLfile "$DIR/ca/identity_crl.pem")
  printf '%-28s %-26s %s\n' identity "valid until" verifies
  for id in "$DIR"/identities/*/; do
    id=$(basename "$id")
    verdict=$(openssl verify -CAfile "$DIR/ca/identity_ca.pem" "${crl[@]}" \
      "$DIR/identities/$id/cert.pem" 2>&1 || true)
    # "...: OK", or the first error ("error 23 at 0 depth lookup: certificate revoked").
    verdict=$(grep -m1 -E ': OK$|^error' <<< "$verdict" | sed 's/^.*: //')
    printf '%-28s %-26s %s\n' "$id" \
      "$(openssl x509 -in "$DIR/identities/$id/cert.pem" -noout -enddate | cut -d= -f2)" "$verdict"
  done
}

case "${1:-}" in
  init) shift; cmd_init "$@" ;;
  add) shift; cmd_add "$@" ;;
  renew) shift; cmd_renew "$@" ;;
  revoke) shift; cmd_revoke "$@" ;;
  show) shift; cmd_show "$@" ;;
  --help|-h|help) usage ;;
  "") usage >&2; exit 2 ;;
  *) die "unknown command '$1' (tools/aero secure --help)" ;;
esac
