#!/usr/bin/env bash
# The systemd units as systemd itself judges them (issue: hardened services):
#   systemd-analyze security --offline=true: sweepd <= 2.5, sweep-bridge <= 4.0;
#   systemd-analyze verify: clean (ExecStart pointed at this build's binaries, which exist);
#   neither runs as root, both have UMask=0077 and a system-call filter.
# Usage: check_units.sh SOURCE_DIR BIN_DIR. Exit 77 (skipped) without systemd-analyze.
set -euo pipefail
SRC=$1 BIN=$2
command -v systemd-analyze >/dev/null || { echo "systemd-analyze not installed: skipped"; exit 77; }
fail=0
declare -A LIMIT=([sweepd]=2.5 [sweep-bridge]=4.0)
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
for u in sweepd sweep-bridge; do
  unit=$SRC/systemd/$u.service
  out=$(systemd-analyze security --offline=true "$unit" 2>&1)
  score=$(sed -n "s/.*Overall exposure level for $u.service: \([0-9.]*\).*/\1/p" <<<"$out")
  [[ -n "$score" ]] || { echo "$u: no exposure level in: $out"; fail=1; continue; }
  if awk -v s="$score" -v l="${LIMIT[$u]}" 'BEGIN { exit !(s <= l) }'; then
    echo "$u: exposure $score (goal <= ${LIMIT[$u]})"
  else
    echo "$u: exposure $score is above the goal ${LIMIT[$u]}:"; grep "✗" <<<"$out" || true; fail=1
  fi
  grep -q '^UMask=0077$' "$unit" || { echo "$u: no UMask=0077"; fail=1; }
  grep -q '^SystemCallFilter=' "$unit" || { echo "$u: no SystemCallFilter"; fail=1; }
  user=$(sed -n 's/^User=//p' "$unit")
  [[ -n "$user" && "$user" != root ]] || { echo "$u: runs as '${user:-root}'"; fail=1; }
  sed "s|/usr/local/bin/|$BIN/|" "$unit" >"$TMP/$u.service"
done
if ! verr=$(cd "$TMP" && systemd-analyze verify ./sweepd.service ./sweep-bridge.service 2>&1) || [[ -n "$verr" ]]; then
  echo "systemd-analyze verify is not clean:"; echo "$verr"; fail=1
else
  echo "systemd-analyze verify: clean"
fi
exit $fail
