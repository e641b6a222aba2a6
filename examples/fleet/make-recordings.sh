#!/bin/sh
# Synthetic stand-ins for a fleet's logger files: four grinders, 2 s at 10 kHz each.
set -eu
cd "$(dirname "$0")"
mkdir -p recordings
for i in 1 2 3 4; do
    havsim synth grinder --seed "$i" --ahv "$((2 + i))" --duration 2 --fs 10000 -o "recordings/grinder-$i.wav"
done
