# N shards of a havsim batch as a Kubernetes Indexed Job: pod K gets JOB_COMPLETION_INDEX = K
# (0 .. N-1), which is havsim's --shard K/N as it is. Every pod reads the scenario and recordings
# from, and writes its partial to, one shared volume (ReadWriteMany), mounted at /data.
# Set N in three places: completions, parallelism (at most N) and SHARDS.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: havsim-data
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 20Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: havsim-shards
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 2      # a failed shard is retried on its own (Kubernetes 1.29+)
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: havsim
          image: havsim:latest   # any image with havsim on PATH (cargo install --path .)
          workingDir: /data      # the scenario's relative paths resolve here
          env:
            - name: SHARDS
              value: "8"
            - name: SCENARIO
              value: fleet/fleet.toml
          command: ["sh", "-c"]
          args:
            - havsim batch "$SCENARIO" --shard "$JOB_COMPLETION_INDEX/$SHARDS" --out "parts/$JOB_COMPLETION_INDEX" --jobs 4
          resources:
            requests: {cpu: "4", memory: 512Mi}
          volumeMounts:
            - {name: data, mountPath: /data}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: havsim-data}
