#!/usr/bin/env bash
# Real time: kill -9 the estimator. Every controller loses its state at once: a common cause.
# The plant fails over nobody, holds the last applied command up to the hold limit (20 ms, 10
# periods) and then gives the safe output; nothing answers again, so it stays.
source "$(dirname "$0")/lib.sh"
start_run "$TMP/run" --scenario hover20 --realtime --active cascade --shadow lqr
sleep 3
victim=$(pid_of "$TMP/run" aero_estimator)
# Its data-sharing segments (its state history, its sensors reader's, the plant's it reads): a
# kill -9 leaves its own in /dev/shm, and the other processes sweep them (dds/data_sharing.h).
segments=$(grep -o 'fast_datasharing_[^ ]*' "/proc/$victim/maps" | sort -u || true)
[[ -n "$segments" ]] || fail "the estimator maps no data-sharing segment: it does not read its sensors so"
kill -9 "$victim"
wait_run; rc=$RC
[[ $rc != 0 ]] || fail "a run that went safe must not exit 0"
s="$TMP/run/summary.json"
has_event "$s" "no controller of the order answered within the hold limit .*: safe output 0 V" ||
  fail "no safe output at the hold limit: $(events "$s")"
export_applied "$TMP/run" "$TMP/applied.csv"
"$AERO_BUILD_DIR/tools/cli/aero_export" --log "$TMP/run/run.log" --out "$TMP/cmd.csv" --topic command
last_cmd=$(awk -F, 'NR > 1 { if ($2 > m) m = $2 } END { print m }' "$TMP/cmd.csv")  # column 2: k
# The kill is judged from the last command on. Before it the machine is shared: one
# controller's own stall (CI had cascade late alone at k=1221, lqr answering) is failed over,
# and a stall of the whole machine past the hold limit is the safe output and the way back.
# Neither is the kill's.
since_kill=$(json "$s" '.events[]' | awk -v c="$last_cmd" '{ k = $1; sub(/^k=/, "", k); sub(/:$/, "", k) } k + 0 >= c + 0')
before=$(($(json "$s" .failovers) - $(grep -c ": failover:" <<<"$since_kill" || true)))
grep -q ": failover:\|: auto-return:" <<<"$since_kill" &&
  fail "failed over or returned after the kill: $(tr '\n' ';' <<<"$since_kill")"
first_safe=$(awk -F, -v c="$last_cmd" 'NR > 1 && $6 == 1 && $2 > c { print $2; exit }' "$TMP/applied.csv")
[[ -n "$first_safe" ]] || fail "no safe period after the last command ($last_cmd)"
gap=$((first_safe - last_cmd))
# The last command is applied one more period (its window), then held 10, then 0 V.
((gap <= 12)) || fail "safe output $gap periods after the last command (> 1 + 10 + 1)"
after=$(awk -F, -v s="$first_safe" 'NR > 1 && $2 >= s && $6 != 1' "$TMP/applied.csv" | wc -l)
[[ $after == 0 ]] || fail "$after periods with a controller after the safe output"
grep -q "no state from the estimator" "$TMP/run/logs/controller-cascade.log" \
  || fail "the controller did not say the state stopped"
for f in $segments; do
  [[ ! -e "/dev/shm/$f" ]] || fail "the killed estimator's data-sharing segment $f is still in /dev/shm"
done
pass "estimator killed (its $(echo $segments | wc -w) data-sharing segments swept): safe output $gap period(s) after the last command (k=$last_cmd), nobody failed over ($before failover(s) of the machine's own before the kill)"
