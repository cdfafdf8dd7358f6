# A validation campaign as a Kubernetes Indexed Job: pod i runs shard i+1 of
# `completions` and writes its own result file to the shared volume; collect
# the files and combine them with `smcplan merge` (see deploy/README.md).
# Keep `completions`, `parallelism` and SHARDS equal.
apiVersion: batch/v1
kind: Job
metadata:
  name: smcplan-validate
spec:
  completionMode: Indexed
  completions: 3
  parallelism: 3
  backoffLimit: 3
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: validate
          image: smcplan:latest
          imagePullPolicy: IfNotPresent
          env:
            - name: SHARDS
              value: "3"
            - name: TRIALS
              value: "300"
            - name: SEED
              value: "1"
          command: ["/bin/sh", "-c"]
          args:
            - >-
              smcplan validate /worlds/cross-4.toml
              --trials "$TRIALS" --seed "$SEED" --noise 0.5 --mass-error 0.2
              --shard "$((JOB_COMPLETION_INDEX + 1))/$SHARDS"
              --json --out "/results/shard-$JOB_COMPLETION_INDEX.json"
          resources:
            requests:
              cpu: "1"
              memory: 512Mi
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: smcplan-results
---
# Where the shards write; any ReadWriteMany storage class will do.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: smcplan-results
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 1Gi
