#!/bin/sh
# The README-style end-to-end timing: `havsim replay` of 10 min at 10 kHz, bare + two gloves,
# W_h at the handle and three sites each, alternating two binaries (the machine is shared: compare
# within one session), then the FMA peak the figures are measured against.
#
#   crates/havsim-sim/benches/replay_timing.sh OLD_HAVSIM NEW_HAVSIM [RUNS]
#
# Prints per run wall and user seconds, best and median wall per binary, glove-samples/s
# (600 s × 10 kHz × 3 models = 18 M) and `perf stat` CPUs utilised when perf is present.
set -eu
old=$1 new=$2 runs=${3:-7}
dir=${TMPDIR:-/tmp}/havsim-replay-timing
mkdir -p "$dir"
wav=$dir/grinder600.wav
[ -f "$wav" ] || "$new" synth grinder --duration 600 --fs 10000 --ahv 4 -o "$wav" 2>/dev/null
uptime
for i in $(seq "$runs"); do
  for b in old new; do
    eval bin=\$$b
    /usr/bin/time -o "$dir/t" -f "%e %U %M" "$bin" replay "$wav" > "$dir/$b.out" 2>/dev/null
    echo "$b $(cat "$dir/t")" | tee -a "$dir/times.$$"
  done
done
cmp -s "$dir/old.out" "$dir/new.out" && echo "stdout: byte-identical" || echo "stdout: DIFFERS"
for b in old new; do
  grep "^$b " "$dir/times.$$" | sort -n -k2 | awk -v b=$b '{w[NR]=$2} END {
    m = (NR % 2) ? w[(NR+1)/2] : (w[NR/2] + w[NR/2+1]) / 2;
    printf "%s: best %.2f s (%.1f M glove-samples/s), median %.2f s (%.1f M glove-samples/s)\n",
      b, w[1], 18/w[1], m, 18/m }'
done
rm -f "$dir/times.$$"
if command -v perf > /dev/null; then
  for b in old new; do
    eval bin=\$$b
    printf "%s: " $b
    perf stat -e task-clock "$bin" replay "$wav" 2>&1 > /dev/null | grep -o "[0-9.]* CPUs utilized"
  done
fi
uptime
