# Reading a run's summary.json in the tests (sourced by integration/lib.sh and deploy/lib.sh).

# json FILE EXPR: one value with jq.
json() { jq -r "$2" "$1"; }

# problems SUMMARY: why the run is not ok, one per line.
problems() { json "$1" '.problems[]'; }

# events SUMMARY: the plant's decisions, joined, for messages.
events() { json "$1" '.events | join("; ")'; }

# has_event SUMMARY REGEX, has_problem SUMMARY REGEX: whether one of the run's events
# (problems) matches grep's basic REGEX. Never `json ... | grep -q` under pipefail: grep leaves
# at its first match, and jq, still writing a long list, dies of SIGPIPE and fails the pipeline
# (it did, on a loaded machine's run with 30 events).
has_event() { grep -q -- "$2" <<<"$(json "$1" '.events[]')"; }
has_problem() { grep -q -- "$2" <<<"$(problems "$1")"; }

# stream_missing SUMMARY TOPIC WRITER: how many periods that stream lost.
stream_missing() {
  jq -r --arg t "$2" --arg w "$3" '.streams[] | select(.topic == $t and .writer == $w) | .missing' "$1"
}
