#!/usr/bin/env bash
# tools/aero secure: a lab with one identity per role and per controller id, each certificate
# verifying against the identity CA, each permissions document and the governance against the
# permissions CA; what each may publish is what the issue asks; a DIR with anything in it is
# never written over; add, renew and revoke do what they say; aero run checks the lab first.
source "$(dirname "$0")/lib.sh"
lab="$TMP/lab"
make_lab "$lab" --controller extra_1

# Every role, every controller of deploy/config, and the one asked for.
want="controller.cascade controller.cascade_tuned controller.extra_1 controller.lqr controller.lqr_thesis controller.lqr_tuned controller.mpc controller.mpc_tuned controller.mrac controller.mrac_fixed controller.mrac_mit controller.mrac_normalized controller.mrac_tuned estimator operator plant recorder setpoint"
have=$(ls "$lab/identities" | tr '\n' ' ' | sed 's/ $//')
[[ "$have" == "$want" ]] || fail "identities: $have"
for id in $want; do
  openssl verify -CAfile "$lab/ca/identity_ca.pem" -crl_check -CRLfile "$lab/ca/identity_crl.pem" \
    "$lab/identities/$id/cert.pem" >/dev/null 2>&1 || fail "$id's certificate does not verify"
  openssl smime -verify -in "$lab/identities/$id/permissions.p7s" -CAfile "$lab/ca/permissions_ca.pem" \
    -out "$TMP/$id.xml" 2>/dev/null || fail "$id's permissions do not verify"
  [[ $(stat -c %a "$lab/identities/$id/key.pem") == 600 ]] || fail "$id's key is readable by others"
done
openssl smime -verify -in "$lab/governance.p7s" -CAfile "$lab/ca/permissions_ca.pem" \
  -out "$TMP/governance.xml" 2>/dev/null || fail "the governance does not verify"
grep -q "<allow_unauthenticated_participants>false" "$TMP/governance.xml" || fail "unauthenticated allowed"
grep -q "<discovery_protection_kind>SIGN" "$TMP/governance.xml" || fail "discovery not protected"
grep -q "<liveliness_protection_kind>SIGN" "$TMP/governance.xml" || fail "liveliness not protected"
grep -q "<enable_write_access_control>true" "$TMP/governance.xml" || fail "writes not controlled"
# The subject in each grant is its certificate's.
subject=$(openssl x509 -in "$lab/identities/plant/cert.pem" -noout -subject -nameopt RFC2253 | sed 's/^subject=//')
grep -q "<subject_name>$subject</subject_name>" "$TMP/plant.xml" || fail "plant's grant is for another subject"

# Who publishes what (the publish blocks of each grant).
publishes() { sed -n 's:.*<publish><topics>\(.*\)</topics>.*:\1:p' "$TMP/$1.xml" | tr -d '\n' | sed 's:</\?topic>: :g' | tr -s ' ' | sed 's/^ //; s/ $//'; }
[[ $(publishes plant) == "aero/sensors aero/applied aero/status aero/peers" ]] || fail "plant publishes $(publishes plant)"
[[ $(publishes estimator) == "aero/state aero/peers" ]] || fail "estimator publishes $(publishes estimator)"
[[ $(publishes operator) == "aero/select" ]] || fail "operator publishes $(publishes operator)"
[[ $(publishes recorder) == "aero/peers" ]] || fail "recorder publishes $(publishes recorder)"
grep -q "<topic>aero/command</topic></topics><partitions><partition>aero.controller.cascade</partition>" \
  "$TMP/controller.cascade.xml" || fail "cascade may not publish its own commands"
grep -c "<publish>" "$TMP/controller.cascade.xml" | grep -qx 2 || fail "cascade publishes more than peers and its commands"
for id in plant estimator setpoint recorder operator controller.lqr; do
  if grep -q "<topic>aero/command</topic></topics><partitions><partition>aero.controller.cascade<" "$TMP/$id.xml"; then
    fail "$id may publish cascade's commands"
  fi
done

# Never written over: the same DIR again, even with --force when it is not a lab.
sum_before=$(find "$lab" -type f -exec md5sum {} + | sort | md5sum)
rc=0; "$SECURE" init --out "$lab" >"$TMP/o" 2>&1 || rc=$?
[[ $rc == 2 ]] && grep -q "not written over" "$TMP/o" || fail "init over a lab: exit $rc, $(cat "$TMP/o")"
[[ "$(find "$lab" -type f -exec md5sum {} + | sort | md5sum)" == "$sum_before" ]] || fail "the lab was changed"
mkdir -p "$TMP/mine" && echo "keep me" > "$TMP/mine/notes.txt"
rc=0; "$SECURE" init --out "$TMP/mine" --force >"$TMP/o" 2>&1 || rc=$?
[[ $rc == 2 ]] && grep -q "is not a lab" "$TMP/o" || fail "init --force over a user's DIR: exit $rc"
[[ $(cat "$TMP/mine/notes.txt") == "keep me" && $(ls "$TMP/mine") == notes.txt ]] || fail "a user's file was touched"
rc=0; "$SECURE" init --out "$TMP/bad" --controller 'a*' >"$TMP/o" 2>&1 || rc=$?
[[ $rc == 2 ]] && grep -q "must be 1 to 32 characters" "$TMP/o" || fail "a wildcard id was taken: exit $rc"
[[ ! -e "$TMP/bad" ]] || fail "a refused init left $TMP/bad"
# --force replaces a lab: new CAs.
cp -r "$lab" "$TMP/lab2"
"$SECURE" init --out "$TMP/lab2" --force 2>/dev/null
cmp -s "$lab/ca/identity_ca.pem" "$TMP/lab2/ca/identity_ca.pem" && fail "--force did not make a new CA"

# add, renew, revoke.
"$SECURE" add --dir "$lab" --controller newone 2>/dev/null
openssl verify -CAfile "$lab/ca/identity_ca.pem" "$lab/identities/controller.newone/cert.pem" >/dev/null 2>&1 ||
  fail "the added controller does not verify"
old=$(openssl x509 -in "$lab/identities/plant/cert.pem" -noout -serial | cut -d= -f2)
cp "$lab/identities/plant/cert.pem" "$TMP/old_plant.pem"
"$SECURE" renew --dir "$lab" plant 2>/dev/null
new=$(openssl x509 -in "$lab/identities/plant/cert.pem" -noout -serial | cut -d= -f2)
[[ "$old" != "$new" ]] || fail "renew kept the certificate"
openssl verify -CAfile "$lab/ca/identity_ca.pem" -crl_check -CRLfile "$lab/ca/identity_crl.pem" \
  "$lab/identities/plant/cert.pem" >/dev/null 2>&1 || fail "the renewed certificate does not verify"
verdict=$(openssl verify -CAfile "$lab/ca/identity_ca.pem" -crl_check -CRLfile "$lab/ca/identity_crl.pem" \
  "$TMP/old_plant.pem" 2>&1 || true)
grep -q "certificate revoked" <<< "$verdict" || fail "the renewed-away certificate is not revoked: $verdict"
"$SECURE" revoke --dir "$lab" controller.newone 2>/dev/null
"$SECURE" show --dir "$lab" > "$TMP/show"
grep -qE "^controller.newone .*revoked" "$TMP/show" || fail "show does not say revoked: $(cat "$TMP/show")"
grep -qE "^plant .* OK$" "$TMP/show" || fail "show does not say the plant is OK: $(cat "$TMP/show")"

# aero run checks the lab before anything runs.
expect2() {  # pattern command...
  local pattern="$1"; shift
  local rc=0; "$@" >"$TMP/o" 2>&1 || rc=$?
  [[ $rc == 2 ]] && grep -q -- "$pattern" "$TMP/o" || { cat "$TMP/o" >&2; fail "exit $rc, no '$pattern': $*"; }
}
expect2 "is not a lab" aero_run --scenario short --secure "$TMP/mine" --out "$TMP/r1"
sed 's/^id: .*/id: "custom"/' "$AERO_CONFIG_DIR/controllers/lqr.pbtxt" > "$TMP/custom.pbtxt"
expect2 "has no identity 'controller.custom'" aero_run --scenario short --secure "$lab" \
  --shadow "$TMP/custom.pbtxt" --out "$TMP/r2"
pass "lab: $(echo $want | wc -w) identities verify, permissions as asked, nothing written over, add/renew/revoke work"
