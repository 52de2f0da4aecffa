# edmik batch as a Kubernetes Indexed Job: pod K of N runs shard K/N of the
# goals and writes /results/shard-K.jsonl. The N shards together are exactly
# one unsharded run; edmik-merge-job.yaml then writes /results/summary.json.
# Step by step, with choosing N and checking the result: docs/cluster.md.
#
# Needs Kubernetes 1.29 or newer (backoffLimitPerIndex, podReplacementPolicy),
# the PVC of edmik-results-pvc.yaml, and the scenes copied onto it under
# scenes/ (a scene's URDF paths are relative to the scene file, so copy its
# robots/ folder beside it).
#
# Before you apply it, set:
#   - N, the number of shards, in TWO places here: `completions` and SHARDS
#     (and SHARDS in edmik-merge-job.yaml);
#   - SCENES, the scene files as the pod sees them (under /scenes);
#   - the results subPath (results/run-1): one folder per run. A shard
#     resumes from the file it finds, so a new run with other scenes or
#     flags needs a new folder;
#   - THREADS equal to the cpu request;
#   - image: the image you built from deploy/Dockerfile and pushed.
#
#     kubectl apply -f deploy/kubernetes/edmik-batch-job.yaml
#     kubectl get job edmik-batch            # COMPLETIONS counts finished shards
#     kubectl wait --for=condition=complete job/edmik-batch --timeout=24h
#
# Failures: a failed pod is replaced (same index, same arguments, same file)
# and the new pod resumes from the file: it keeps the complete records, drops
# a torn last line, and solves only the goals not yet in it.
apiVersion: batch/v1
kind: Job
metadata:
  name: edmik-batch
  labels:
    app: edmik
spec:
  completionMode: Indexed
  completions: 100                 # N, the number of shards (= SHARDS below)
  parallelism: 20                  # pods at once, 1..N
  backoffLimitPerIndex: 3          # reruns of one shard before it counts as failed
  # maxFailedIndexes: 5            # optional: stop the whole Job after this many failed shards
  # A replacement pod starts only once the old one has fully stopped, so a
  # shard's file never has two writers.
  podReplacementPolicy: Failed
  podFailurePolicy:
    rules:
      # Evicted, preempted, node drained: not the shard's fault. Rerun it
      # without counting against backoffLimitPerIndex; it resumes.
      - action: Ignore
        onPodConditions:
          - type: DisruptionTarget
      # Exit status 2: bad input (a scene that cannot load or run, a bad
      # flag) or a results file that cannot be written (disk full).
      # Rerunning gives the same, so fail this index at once; the other
      # shards go on. Fix it, then see docs/cluster.md, "Failures".
      - action: FailIndex
        onExitCodes:
          containerName: edmik
          operator: In
          values: [2]
      # Anything else (OOM kill, 137; a crash; a lost node) counts against
      # backoffLimitPerIndex, and the new pod resumes from the file.
  template:
    metadata:
      labels:
        app: edmik
    spec:
      restartPolicy: Never         # required by podFailurePolicy
      containers:
        - name: edmik
          image: edmik:latest      # placeholder: the image built from deploy/Dockerfile
          imagePullPolicy: IfNotPresent
          env:
            - name: SHARDS
              value: "100"         # N, = completions
            - name: THREADS
              value: "2"           # = the cpu request
            - name: SCENES         # one or more scene files, space-separated
              value: /scenes/iiwa14-free-1e7.toml
            - name: EDMIK_ARGS     # any other batch flags; without --no-ablation a
              value: --no-ablation #   run also does the one-attempt ablation (up to about 3x the work)
          # JOB_COMPLETION_INDEX (0..N-1) is set by Kubernetes in every pod.
          command: ["/bin/sh", "-c"]
          args:
            - >-
              exec edmik batch $SCENES $EDMIK_ARGS
              --threads "$THREADS"
              --shard "${JOB_COMPLETION_INDEX}/${SHARDS}"
              --jsonl "/results/shard-${JOB_COMPLETION_INDEX}.jsonl"
              --quiet
          resources:
            requests:
              cpu: "2"
              memory: 256Mi        # next to constant in the number of goals; measure one shard
            limits:
              memory: 1Gi
          volumeMounts:
            - name: data
              mountPath: /scenes
              subPath: scenes
              readOnly: true
            - name: data
              mountPath: /results
              subPath: results/run-1   # one folder per run (= edmik-merge-job.yaml)
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: edmik-results
