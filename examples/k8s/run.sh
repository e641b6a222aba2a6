#!/bin/sh
# Runs the shards, waits for all of them, then the merge. The volume must hold the scenario and
# recordings first (e.g. kubectl cp into a pod that mounts havsim-data).
set -eu
here=$(dirname "$0")
kubectl apply -f "$here/shards.yaml"
kubectl wait --for=condition=complete --timeout=24h job/havsim-shards
kubectl apply -f "$here/merge.yaml"
kubectl wait --for=condition=complete --timeout=1h job/havsim-merge
kubectl logs job/havsim-merge
