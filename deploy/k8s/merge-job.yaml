# The merge step after simip-generate (generate-job.yaml) has completed.
apiVersion: batch/v1
kind: Job
metadata:
  name: simip-merge
spec:
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: simip:latest
          command: ["sh", "-c", "simip merge /data/ds --out /data/ds --quiet && simip verify /data/ds --quiet"]
          resources:
            requests: {cpu: "1", memory: 1Gi}
          volumeMounts:
            - {name: data, mountPath: /data}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: simip-datasets}
