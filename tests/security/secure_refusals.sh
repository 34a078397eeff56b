#!/usr/bin/env bash
# A process refused by DDS-Security stops at start, exit 2, with an error naming the file and
# why: an expired or revoked certificate, a key that is not the certificate's, permissions or
# governance whose signature does not verify (changed after signing, or signed by another CA),
# a grant out of its validity, an identity the lab does not have. Fast DDS itself refuses the
# same files (a participant that is not ours, without our checks, cannot be created with them).
# Each process runs in a network namespace of its own.
source "$(dirname "$0")/lib.sh"
lab="$TMP/lab"
make_lab "$lab"
make_lab "$TMP/other"  # another lab: another permissions CA
ca_cnf="$lab/ca/private/identity_ca/openssl.cnf"

# variant NAME: a copy of the lab to break.
variant() { cp -r "$lab" "$TMP/$1"; echo "$TMP/$1"; }

# refused LAB PATTERN: the estimator of that lab stops at start, exit 2, saying PATTERN.
refused() {
  local rc=0
  in_netns timeout 20 "$BIN/aero_estimator" --secure "$1" >"$TMP/out" 2>&1 || rc=$?
  [[ $rc == 2 ]] || { cat "$TMP/out" >&2; fail "exit $rc, not 2, for $1 (expected: $2)"; }
  grep -qE -- "$2" "$TMP/out" || { cat "$TMP/out" >&2; fail "no '$2' for $1"; }
}
# dds_refuses LAB [ARGS]: Fast DDS cannot make a participant with the estimator's files of that
# lab (and its revocation list when given).
dds_refuses() {
  local rc=0 lab="$1"; shift
  in_netns timeout 20 "$AERO_ROGUE" --lab "$lab" --as estimator "$@" --seconds 0.5 >"$TMP/rogue" 2>&1 || rc=$?
  [[ $rc == 3 ]] && grep -q '"participant":false' "$TMP/rogue" ||
    { cat "$TMP/rogue" >&2; fail "Fast DDS took the files of $lab (exit $rc)"; }
}

# The lab as made: the estimator starts (it waits for a plant until stopped), and so does a
# participant that is not ours with its files.
rc=0; in_netns timeout 3 "$BIN/aero_estimator" --secure "$lab" >"$TMP/out" 2>&1 || rc=$?
[[ $rc == 124 ]] || { cat "$TMP/out" >&2; fail "the estimator of a good lab did not run (exit $rc)"; }
grep -q "DDS-Security on: identity 'estimator'" "$TMP/out" || fail "the estimator did not say it is secured"
in_netns "$AERO_ROGUE" --lab "$lab" --as estimator --seconds 0.5 | grep -q '"participant":true' ||
  fail "Fast DDS refused a good lab"

# Expired: a certificate of the estimator's subject valid for one day in 2020.
expired=$(variant expired)
id="$expired/identities/estimator"
openssl req -new -config "$ca_cnf" -key "$id/key.pem" -subj "/O=AERO/OU=aero-lab/CN=estimator" \
  -out "$TMP/req.pem" 2>/dev/null
openssl ca -batch -config "$expired/ca/private/identity_ca/openssl.cnf" -extensions leaf \
  -startdate 20200101000000Z -enddate 20200102000000Z -in "$TMP/req.pem" -out "$id/cert.pem" \
  -notext 2>/dev/null || fail "cannot make an expired certificate"
refused "$expired" "identities/estimator/cert.pem: the certificate expired on Jan  2 00:00:00 2020 GMT \(field notAfter\)"
dds_refuses "$expired"

# Revoked.
revoked=$(variant revoked)
"$SECURE" revoke --dir "$revoked" estimator 2>/dev/null
refused "$revoked" "identities/estimator/cert.pem: the certificate is revoked in .*ca/identity_crl.pem"
dds_refuses "$revoked" --crl "$revoked/ca/identity_crl.pem"  # (the others check it: secure_attacks)
# ... and only that one: the plant of the same lab still starts.
rc=0; in_netns timeout 3 "$BIN/aero_setpoint" --scenario short --secure "$revoked" >"$TMP/out" 2>&1 || rc=$?
[[ $rc == 124 ]] || { cat "$TMP/out" >&2; fail "a revocation stopped another identity (exit $rc)"; }

# A key that is not the certificate's.
wrongkey=$(variant wrongkey)
cp "$wrongkey/identities/plant/key.pem" "$wrongkey/identities/estimator/key.pem"
refused "$wrongkey" "identities/estimator/key.pem: is not the key of .*identities/estimator/cert.pem"

# Permissions changed after signing: the estimator gives itself the commands.
tampered=$(variant tampered)
sed -i 's|<topic>aero/state</topic>|<topic>aero/command</topic>|' "$tampered/identities/estimator/permissions.p7s"
grep -q "aero/command" "$tampered/identities/estimator/permissions.p7s" || fail "the permissions were not changed"
refused "$tampered" "identities/estimator/permissions.p7s: the signature does not verify against .*ca/permissions_ca.pem"
dds_refuses "$tampered"

# Permissions signed by another CA (another lab's, for the same subject).
foreign=$(variant foreign)
cp "$TMP/other/identities/estimator/permissions.p7s" "$foreign/identities/estimator/permissions.p7s"
refused "$foreign" "identities/estimator/permissions.p7s: the signature does not verify against"
dds_refuses "$foreign"

# Governance changed after signing: signing turned off.
governance=$(variant governance)
sed -i 's|<metadata_protection_kind>SIGN|<metadata_protection_kind>NONE|' "$governance/governance.p7s"
refused "$governance" "governance.p7s: the signature does not verify against"
dds_refuses "$governance"

# A grant whose validity has passed, signed as it should be.
oldgrant=$(variant oldgrant)
id="$oldgrant/identities/estimator"
sed 's|<not_after>[^<]*</not_after>|<not_after>2021-01-01T00:00:00</not_after>|' "$id/permissions.xml" > "$TMP/old.xml"
openssl smime -sign -text -in "$TMP/old.xml" -out "$id/permissions.p7s" \
  -signer "$oldgrant/ca/private/permissions_ca/permissions_ca.pem" \
  -inkey "$oldgrant/ca/private/permissions_ca/permissions_ca.key" 2>/dev/null
refused "$oldgrant" "identities/estimator/permissions.p7s: the grant expired on 2021-01-01T00:00:00 UTC \(field grant.validity.not_after\)"
dds_refuses "$oldgrant"

# A file missing; an identity the lab has not.
missing=$(variant missing)
rm "$missing/identities/estimator/key.pem"
refused "$missing" "identities/estimator/key.pem: no such file"
rc=0
in_netns timeout 20 "$BIN/aero_controller" --controller cascade --id nobody --secure "$lab" >"$TMP/out" 2>&1 || rc=$?
[[ $rc == 2 ]] && grep -q "no identity 'controller.nobody' in this lab" "$TMP/out" ||
  { cat "$TMP/out" >&2; fail "a controller without an identity: exit $rc"; }
# The operator's tool too.
rc=0; in_netns timeout 20 "$BIN/aero_ctl" status --secure "$expired" --identity estimator >"$TMP/out" 2>&1 || rc=$?
[[ $rc == 2 ]] && grep -q "the certificate expired" "$TMP/out" || { cat "$TMP/out" >&2; fail "aero_ctl: exit $rc"; }
pass "expired, revoked, wrong key, tampered or foreign permissions, tampered governance, an old grant, a missing file or identity: each stops the process at start, naming the file"
