# The merge of the shards' partials into the batch's outputs, on the same volume. Apply it when
# the Indexed Job is complete (run.sh waits for that).
apiVersion: batch/v1
kind: Job
metadata:
  name: havsim-merge
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: havsim
          image: havsim:latest
          workingDir: /data
          command: ["sh", "-c"]
          args:
            - havsim merge parts/* --out results/fleet
          volumeMounts:
            - {name: data, mountPath: /data}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: havsim-data}
