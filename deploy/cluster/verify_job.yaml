# skyarm verify as a Kubernetes indexed Job: one pod per shard (JOB_COMPLETION_INDEX is the
# shard index), each writing its own directory on a shared volume, then a merge Job.
# docs/verification.md. The image is the project's (docker/), the batch configuration comes
# with it (deploy/verify/). Apply the shard Job, wait for it, then the merge Job:
#   kubectl apply -f deploy/cluster/verify_job.yaml          # PVC + shard Job
#   kubectl wait --for=condition=complete job/skyarm-verify --timeout=2h
#   kubectl apply -f deploy/cluster/verify_merge_job.yaml    # the report into /data/report
# SHARDS below, `completions` and `parallelism` must agree.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: skyarm-verify-data
spec:
  accessModes: [ReadWriteMany]   # every pod writes its shard, the merge reads them all
  resources:
    requests:
      storage: 1Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: skyarm-verify
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimitPerIndex: 2        # a failed shard is retried alone (Kubernetes >= 1.28)
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: skyarm:latest
          env:
            - name: SHARDS
              value: "16"
          command: ["/bin/sh", "-c"]
          args:
            - >-
              exec skyarm verify --config /opt/skyarm/deploy/verify/paper_envelope.yaml
              --shard "${JOB_COMPLETION_INDEX}/${SHARDS}" --jobs 2
              --out "/data/shard-${JOB_COMPLETION_INDEX}"
          resources:
            requests: {cpu: "2", memory: 256Mi}
            limits: {cpu: "2", memory: 512Mi}
          volumeMounts:
            - {name: data, mountPath: /data}
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: skyarm-verify-data
