# simip generate as a Kubernetes Indexed Job: pod i runs shard i of NUM_SHARDS (the shard
# index comes from JOB_COMPLETION_INDEX), all pods write into one ReadWriteMany volume, then
# the merge Job (below, apply it after this one completes:
#   kubectl wait --for=condition=complete job/simip-generate --timeout=24h
#   kubectl apply -f merge-job.yaml)
# writes annotations.json and manifest.json. A pod that fails is retried and resumes.
apiVersion: batch/v1
kind: Job
metadata:
  name: simip-generate
spec:
  completionMode: Indexed
  completions: 8          # = --num-shards
  parallelism: 8
  backoffLimitPerIndex: 3
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: generate
          image: simip:latest   # built from this repository (build/ on PATH: simip and its plugins)
          command: ["simip", "generate", "--out", "/data/ds", "--scenes", "2000", "--seed", "1",
                    "--num-shards", "8", "--jobs", "2", "--quiet"]
          resources:
            requests: {cpu: "2", memory: 1Gi}
            limits: {memory: 2Gi}
          volumeMounts:
            - {name: data, mountPath: /data}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: simip-datasets}
