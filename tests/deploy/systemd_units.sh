# The installed units: `systemd-analyze verify` on each (it needs no systemd as PID 1), their
# hardening as `systemd-analyze security --offline` scores it (the drop-in that carries it is
# applied), and bad input: a unit naming a program that is not there fails verify; a missing
# config, certificate, DDS profile or an out-of-range domain, given through the units' own
# environment file and ExecStart, or a config directory that is not there, stops the process
# at once with exit 2 (no restart: RestartPreventExitStatus=2) naming the file or field.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
install_prefix
U="$PREFIX/lib/systemd/system"
units=(aero.target aero-plant.service aero-estimator.service aero-controller@cascade.service
       aero-setpoint.service aero-recorder.service)
# The template is verified as an instance, the way it is started.
for u in "${units[@]}"; do
  out=$(cd "$U" && SYSTEMD_UNIT_PATH="$U:" systemd-analyze verify "$U/$u" 2>&1) ||
    fail "systemd-analyze verify $u: $out"
  [[ -z "$out" ]] || fail "systemd-analyze verify $u warned: $out"
done
pass "systemd-analyze verify: ${units[*]}"

for u in "${units[@]:1}"; do
  score=$(SYSTEMD_UNIT_PATH="$U:" systemd-analyze security --offline=true "$U/$u" 2>/dev/null |
          sed -n 's/.*Overall exposure level for [^:]*: \([0-9.]*\).*/\1/p')
  [[ -n "$score" ]] || fail "no exposure score for $u"
  # Without the drop-in's hardening a service scores 9.6 (UNSAFE).
  awk -v s="$score" 'BEGIN { exit !(s <= 5.0) }' || fail "$u: exposure $score, hardening not applied?"
  scores+="$u $score; "
done
pass "systemd-analyze security --offline: ${scores}"

# A unit with a wrong path fails.
sed "s|^ExecStart=$PREFIX/bin/aero_plant|ExecStart=$PREFIX/bin/aero_plant_missing|" \
  "$U/aero-plant.service" >"$U/aero-broken.service"
! out=$(SYSTEMD_UNIT_PATH="$U:" systemd-analyze verify "$U/aero-broken.service" 2>&1) ||
  fail "verify passed a unit whose program is missing"
grep -q "aero_plant_missing" <<<"$out" || fail "verify did not name the missing program: $out"
rm "$U/aero-broken.service"
pass "a unit naming a missing program fails verify: $(head -n1 <<<"$out")"

# bad KEY VALUE UNIT INSTANCE PATTERN: the unit's ExecStart (for INSTANCE, a template) with
# that one setting changed in its environment file exits 2 at once, saying PATTERN.
bad() {
  cp "$PREFIX/etc/aero/aero.env" "$TMP/bad.env"
  set_env "$TMP/bad.env" "$1" "$2"
  local cmd rc=0
  mapfile -t cmd < <(set -a; source "$TMP/bad.env"; set +a; unit_command "$U/$3" "$4")
  env -i PATH=/usr/bin:/bin $(env_file "$TMP/bad.env") timeout 20 "${cmd[@]}" >"$TMP/bad.log" 2>&1 || rc=$?
  ((rc == 2)) || fail "$3 with $1=$2 exited $rc, not 2: $(tail -3 "$TMP/bad.log")"
  grep -q -- "$5" "$TMP/bad.log" || fail "$3 with $1=$2 did not say '$5': $(tail -3 "$TMP/bad.log")"
  echo "  $3 ${4:+($4) }$1=$2: $(grep -m1 error "$TMP/bad.log" | sed 's/^\[[^]]*\] //')"
}
bad AERO_SCENARIO nope aero-plant.service "" "scenarios/nope.pbtxt"
bad AERO_MODE lockstep aero-controller@.service nope "controllers/nope.pbtxt"
bad AERO_CONFIG_DIR /nonexistent/aero aero-plant.service "" "AERO_CONFIG_DIR /nonexistent/aero: no such directory"
bad AERO_DOMAIN_ID 233 aero-estimator.service "" "AERO_DOMAIN_ID must be an integer in \[0, 232\]"
bad AERO_DDS_PROFILE /nonexistent/lab.xml aero-setpoint.service "" "AERO_DDS_PROFILE /nonexistent/lab.xml"
bad AERO_SECURE_DIR "$TMP/no-lab" aero-recorder.service "" "$TMP/no-lab"
pass "bad input stops the process at start, exit 2, naming the file or field"
