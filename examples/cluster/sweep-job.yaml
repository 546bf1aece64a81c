# A sweep split over a Kubernetes Indexed Job: pod k (0-based) runs shard k+1 of 8 into a shared
# volume; merge afterwards with `honker sweep merge /data/shards/* --out /data/sweep`.
# The image is any image with the `honker` binary and the project's assets/ at /work.
apiVersion: batch/v1
kind: Job
metadata:
  name: honker-sweep
spec:
  completions: 8
  parallelism: 8
  completionMode: Indexed
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: sweep
          image: honker:latest
          workingDir: /work
          command: ["sh", "-c"]
          args:
            - honker sweep assets/sweeps/thousand.toml --shard $((JOB_COMPLETION_INDEX + 1))/8 --threads 2 --out /data/shards/$JOB_COMPLETION_INDEX
          resources:
            requests: { cpu: "2", memory: "1Gi" }
          volumeMounts:
            - { name: data, mountPath: /data }
      volumes:
        - name: data
          persistentVolumeClaim: { claimName: honker-sweeps }
