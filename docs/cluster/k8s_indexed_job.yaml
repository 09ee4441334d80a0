# A sweep as a Kubernetes Indexed Job: each of the 16 completions runs shard
# JOB_COMPLETION_INDEX of 16 (--shard-count must equal `completions`), writing to a volume
# every pod mounts; a failed index is retried and skips the cells it already finished.
# When the job has completed, the second Job merges the summary:
#
#   kubectl apply -f docs/cluster/k8s_indexed_job.yaml   # both Jobs
#   kubectl wait --for=condition=complete --timeout=24h job/fuzzy-sweep-merge
#   kubectl logs job/fuzzy-sweep-merge
#
# The image holds `fuzzy-swarm` and the sweep and scene files (here under /work).
apiVersion: batch/v1
kind: Job
metadata:
  name: fuzzy-sweep
spec:
  completions: 16
  parallelism: 16
  completionMode: Indexed
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: fuzzy-swarm:latest
          workingDir: /work
          command:
            - fuzzy-swarm
            - sweep
            - sweeps/seeds_and_safe_distance.ron
            - --out
            - /results/seeds-and-safe-distance
            - --shard-count
            - "16"
            - --jobs
            - "4"
            - --quiet
          resources:
            requests: {cpu: "4", memory: 2Gi}
          volumeMounts:
            - {name: results, mountPath: /results}
      volumes:
        - name: results
          persistentVolumeClaim: {claimName: sweep-results}
---
# The merge needs no access to the Kubernetes API: it is retried until `fuzzy-swarm merge`
# finds no cell missing (exit 0; exit 1 lists the missing ones, and the pod runs again).
apiVersion: batch/v1
kind: Job
metadata:
  name: fuzzy-sweep-merge
spec:
  backoffLimit: 100
  template:
    spec:
      restartPolicy: OnFailure
      containers:
        - name: merge
          image: fuzzy-swarm:latest
          command: ["sh", "-c", "sleep 60; fuzzy-swarm merge /results/seeds-and-safe-distance"]
          volumeMounts:
            - {name: results, mountPath: /results}
      volumes:
        - name: results
          persistentVolumeClaim: {claimName: sweep-results}
