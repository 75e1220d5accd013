# The merge step of deploy/cluster/verify_job.yaml: combines every shard directory on the
# shared volume into one report (/data/report), the same files as one unsharded run. The
# image has no matplotlib: plot afterwards with tools/plot/plot_verify.py --dir <report>.
apiVersion: batch/v1
kind: Job
metadata:
  name: skyarm-verify-merge
spec:
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: skyarm:latest
          env:
            - name: SHARDS
              value: "16"
          command: ["/bin/sh", "-c"]
          args:
            - >-
              dirs=""; i=0; while [ "$i" -lt "$SHARDS" ]; do dirs="$dirs /data/shard-$i"; i=$((i + 1)); done;
              exec skyarm verify merge --no-plots --out /data/report $dirs
          volumeMounts:
            - {name: data, mountPath: /data}
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: skyarm-verify-data
