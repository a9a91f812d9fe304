#!/usr/bin/env bash
# Where CI's time goes: clones the repository (REV, default HEAD) into a fresh directory and runs
# scripts/test there as CI does, ccache disabled (CI has none), with every compile, link and test
# timed by tools/ci_cpu_time. Prints
#   - wall and CPU seconds per phase (scripts/test's own table) and the load average around it,
#   - per build tree: compile CPU by directory, the heaviest translation units and links,
#   - per test run: the CPU of the costliest tests and per suite, and the fuzz executions.
# CPU seconds are the figure to compare on a shared machine (wall on an idle 2-core machine is
# about CPU / 2 for the parallel phases); contention inflates CPU too, so compare runs made at a
# similar load (printed).
# Usage: tools/ci_profile.sh [--dir DIR] [--top N] [REV]
#        tools/ci_profile.sh --report DIR [--top N]     (the report of an earlier profile)
#   --dir DIR  clone into DIR (default /tmp/ci-profile-<date>-<time>), kept afterwards
#   --top N    rows per list (default 15)
set -euo pipefail
src="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
dir="/tmp/ci-profile-$(date +%Y%m%d-%H%M%S)"
top=15
run=1
rev=HEAD
while [ $# -gt 0 ]; do
  case "$1" in
    --dir) dir="$2"; shift 2 ;;
    --top) top="$2"; shift 2 ;;
    --report) dir="$2"; run=0; shift 2 ;;
    -h|--help) sed -n '2,16p' "$0"; exit 0 ;;
    -*) echo "ci_profile: unknown option '$1'" >&2; exit 2 ;;
    *) rev="$1"; shift ;;
  esac
done

if [ "$run" -eq 1 ]; then
  [ ! -e "$dir" ] || { echo "ci_profile: $dir exists" >&2; exit 2; }
  commit=$(git -C "$src" rev-parse "$rev")
  git clone -q "$src" "$dir"
  git -C "$dir" checkout -q "$commit"
  echo "== ci_profile: $(git -C "$dir" log -1 --format='%h %s') in $dir"
  uptime | tee "$dir/load.txt"
  # The launcher of this checkout (REV's may be older), outside the clone's build trees.
  launcher="$dir/.ci_cpu_time"
  cp "$src/tools/ci_cpu_time" "$launcher"
  status=0
  (cd "$dir" && CCACHE_DISABLE=1 QUADNAV_PROFILE_LAUNCHER="$launcher" QUADNAV_CI_TIMES="$dir/phases.txt" \
     QUADNAV_CLK_TCK="$(getconf CLK_TCK)" bash -c 'time scripts/test' >"$dir/ci.log" 2>&1) || status=$?
  uptime | tee -a "$dir/load.txt"
  echo "== ci_profile: scripts/test exit $status (log: $dir/ci.log)"
fi

cd "$dir"
echo
echo "== phases: wall and CPU s (load average before / after: $(awk -F'load average: ' '{ printf "%s%s", sep, $2; sep = " / " }' load.txt 2>/dev/null || true))"
printf '%-18s %8s %8s %8s %8s\n' phase wall cpu user sys
if [ -f phases.txt ]; then
  awk '{ print } { w += $2; c += $3; u += $4; s += $5 }
       END { printf "%-18s %8.1f %8.1f %8.1f %8.1f\n", "total", w, c, u, s }' phases.txt
fi
grep -E '^(real|user|sys)[[:space:]]' ci.log | tr '\n' ' ' | sed 's/^/scripts\/test as a whole (bash time): /; s/$/\n/' || true

# Lines: cpu_ms start end what.
build_report() {  # tree
  local log=$1/cpu_time.log
  [ -f "$log" ] || return 0
  echo
  echo "== $1: CPU s and count of the compiles and links, by directory"
  awk '{ d = $4; sub(/\/CMakeFiles\/.*/, "", d); if ($4 !~ /\.(o|gch|pch)$/) d = d " (links)"; c[d] += $1 / 1000; n[d]++ }
       END { for (d in c) printf "  %8.1f  %4d  %s\n", c[d], n[d], d }' "$log" | sort -rn | head -n "$top"
  awk '{ t += $1 / 1000; if (min == "" || $2 < min) min = $2; if ($3 > max) max = $3 }
       END { printf "  %8.1f  %4d  all (first start to last end: %.0f s wall)\n", t, NR, max - min }' "$log"
  echo "== $1: top $top compiles and links (CPU s, wall s)"
  sort -rn "$log" | head -n "$top" |
    awk '{ o = $4; sub(/CMakeFiles\/[^\/]*\.dir\//, "", o); printf "  %8.1f %8.1f  %s\n", $1 / 1000, $3 - $2, o }'
}
test_report() {  # tree
  local logs
  logs=$(find "$1/tests" -name cpu_time.log 2>/dev/null | sort)
  [ -n "$logs" ] || return 0
  echo
  # shellcheck disable=SC2086
  awk '$4 ~ /^discover:/ { t += $1 / 1000; n++ } END { printf "== %s: test discovery (gtest_discover_tests, part of the build): %.1f CPU s, %d runs\n", dir, t, n }' dir="$1" $logs
  echo "== $1: top $top tests (CPU s, wall s)"
  # shellcheck disable=SC2086
  awk '$4 ~ /^test:/ { sub(/^test:/, "", $4); printf "  %8.2f %8.2f  %s\n", $1 / 1000, $3 - $2, $4 }' $logs | sort -rn | head -n "$top"
  echo "== $1: CPU s per test suite (top $top), count"
  # shellcheck disable=SC2086
  awk '$4 ~ /^test:/ { s = $4; sub(/^test:/, "", s); sub(/\..*/, "", s); t[s] += $1 / 1000; n[s]++ }
       END { for (s in t) printf "  %8.1f  %4d  %s\n", t[s], n[s], s }' $logs | sort -rn | head -n "$top"
  # shellcheck disable=SC2086
  awk '$4 ~ /^test:/ { t += $1 / 1000; n++; if ($1 < 200) { q += $1 / 1000; m++ } }
       END { printf "  %8.1f  %4d  all tests (of which %d under 0.2 s: %.1f s)\n", t, n, m, q }' $logs
}
for b in build build-fuzz; do build_report "$b"; test_report "$b"; done
echo
echo "== fuzz"
sed -n '/^target *executions/,/^== fuzz: .* s of fuzzing/p' ci.log
