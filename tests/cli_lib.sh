# Shared by the command-line contract tests (tests/*/cli_test.sh, tests/dns/run_dns_cli_test.sh), sourced
# after `set -u`: a scratch directory $tmp (removed on exit), the pass/fail counters and
#   check NAME CONDITION...   counts CONDITION's success, prints "FAIL: NAME" otherwise
#   run COMMAND...            runs it with stdout, stderr and the exit code in $tmp/out, err, rc
#   rc N, one_line_err, err_has TEXT   conditions on the last run
#   finish [LABEL]            prints the counts; the script's exit status is 0 only if nothing failed
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0 passes=0
check() {  # check NAME CONDITION...
  local name=$1; shift
  if "$@"; then passes=$((passes + 1)); else echo "FAIL: $name"; fails=$((fails + 1)); fi
}
run() { "$@" >"$tmp/out" 2>"$tmp/err"; echo $? >"$tmp/rc"; }
rc() { [ "$(cat "$tmp/rc")" = "$1" ]; }
one_line_err() { [ "$(wc -l <"$tmp/err")" = 1 ]; }
err_has() { grep -q -- "$1" "$tmp/err"; }
finish() {
  echo "${1:+$1: }$passes passed, $fails failed"
  [ "$fails" = 0 ]
}
