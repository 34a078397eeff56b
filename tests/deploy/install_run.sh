# cmake --install to a temporary prefix, then the loop from the installed programs only: every
# program started on its own (no launcher), in an order of its own, with nothing but the
# prefix, in a mount namespace where the source and build trees are hidden under an empty
# tmpfs, so a run that still reached into them could not start.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
install_prefix

for f in bin/aero_plant bin/aero_estimator bin/aero_controller bin/aero_setpoint \
  bin/aero_recorder bin/aero_ctl etc/aero/plant/nonlinear.pbtxt etc/aero/scenarios/short.pbtxt \
  etc/aero/controllers/lqr.pbtxt etc/aero/dds/lab.xml etc/aero/dds/compose.xml etc/aero/aero.env \
  share/aero/idl/aero.idl share/doc/aero_control/README.md share/doc/aero_control/DESIGN.md \
  lib/systemd/system/aero.target lib/systemd/system/aero-controller@.service \
  lib/systemd/system/aero-.service.d/10-aero.conf lib/sysusers.d/aero.conf; do
  [[ -e "$PREFIX/$f" ]] || fail "not installed: $f"
done
pass "installed: programs, configs, DDS profiles, units, IDL, docs"

# No installed file names the source or the build tree (the build tree is inside the source).
named=$(grep -rlF -e "$ROOT" -e "$AERO_BUILD_DIR" "$PREFIX" || true)
[[ -z "$named" ]] || fail "installed files name the source or build tree: $named"
for exe in "$PREFIX"/bin/*; do
  ! grep -qE 'RPATH|RUNPATH' <<<"$(readelf -d "$exe")" || fail "$exe has a run path: $(readelf -d "$exe" | grep -E 'RPATH|RUNPATH')"
done
pass "no installed file names $ROOT or $AERO_BUILD_DIR; no run paths"

# The run, in any order: plant first, recorder last, the controllers in between.
cat >"$TMP/run.sh" <<'RUN'
set -euo pipefail
mount -t tmpfs -o size=1m tmpfs "$HIDE_SOURCE"
[[ "$HIDE_BUILD" == "$HIDE_SOURCE"/* ]] || mount -t tmpfs -o size=1m tmpfs "$HIDE_BUILD"
cd "$RUN_DIR"
run() { env -i PATH="$PREFIX/bin:/usr/bin:/bin" AERO_DOMAIN_ID=7 "$@"; }
pids=()
run aero_plant --scenario short --controllers cascade,lqr >plant.log 2>&1 & pids+=($!)
run aero_controller --controller lqr >controller-lqr.log 2>&1 & pids+=($!)
run aero_estimator >estimator.log 2>&1 & pids+=($!)
run aero_controller --controller cascade >controller-cascade.log 2>&1 & pids+=($!)
run aero_setpoint --scenario short >setpoint.log 2>&1 & pids+=($!)
run aero_recorder --out out --scenario short --controllers cascade,lqr \
  --controller-configs cascade,lqr >recorder.log 2>&1 & pids+=($!)
trap 'kill -9 "${pids[@]}" 2>/dev/null || true' EXIT
rc=0
for i in "${!pids[@]}"; do
  r=0
  wait "${pids[$i]}" || r=$?
  ((r == 0)) || { echo "process $i exited $r" >&2; rc=$r; }
done
exit $rc
RUN
mkdir -p "$TMP/run"
rc=0
HIDE_SOURCE="$ROOT" HIDE_BUILD="$AERO_BUILD_DIR" RUN_DIR="$TMP/run" PREFIX="$PREFIX" \
  timeout 240 unshare -m --propagation private bash "$TMP/run.sh" || rc=$?
summary="$TMP/run/out/summary.json"
[[ -f "$summary" ]] || fail "no summary (exit $rc): $(tail -3 "$TMP"/run/*.log)"
[[ $(json "$summary" .ok) == true ]] || fail "the installed loop's run is not ok: $(json "$summary" '.problems | join("; ")')"
((rc == 0)) || fail "a process exited $rc: $(grep -h error "$TMP"/run/*.log | head -5)"
[[ $(json "$summary" .lost_samples) == 0 ]] || fail "lost samples"
[[ $(json "$summary" .controllers.lqr.role) == shadow ]] || fail "lqr was not a shadow"
grep -q "configs from $PREFIX/etc/aero" "$TMP/run/plant.log" ||
  fail "the plant did not take its configs from the prefix: $(grep -i config "$TMP/run/plant.log" | head -3)"
pass "the installed programs ran the loop from $PREFIX alone, with the trees hidden: ok, digest $(json "$summary" .digest)"
