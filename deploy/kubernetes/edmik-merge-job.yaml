# Merges the shards of edmik-batch-job.yaml into /results/summary.json: the
# same document as one unsharded `edmik batch --json` run of the same scenes
# with the same flags (every field but the times). The per-scene table goes
# to the pod's log. Apply it once the batch Job is complete:
#
#     kubectl wait --for=condition=complete job/edmik-batch --timeout=24h
#     kubectl apply -f deploy/kubernetes/edmik-merge-job.yaml
#     kubectl wait --for=condition=complete job/edmik-merge --timeout=1h
#     kubectl logs job/edmik-merge
#
# SHARDS and the results subPath must match edmik-batch-job.yaml.
apiVersion: batch/v1
kind: Job
metadata:
  name: edmik-merge
  labels:
    app: edmik
spec:
  backoffLimit: 1
  template:
    metadata:
      labels:
        app: edmik
    spec:
      restartPolicy: Never
      containers:
        - name: edmik
          image: edmik:latest      # placeholder: the image built from deploy/Dockerfile
          imagePullPolicy: IfNotPresent
          env:
            - name: SHARDS
              value: "100"         # N of the batch Job
          command: ["/bin/sh", "-c"]
          args:
            - |
              set -e
              set -- /results/shard-*.jsonl
              [ -e "$1" ] || set --
              if [ "$#" -ne "$SHARDS" ]; then
                echo "edmik-merge: $# shard files in /results, expected $SHARDS" >&2
                exit 2
              fi
              # Status 2 with a summary: a scene could not run (its error is in
              # the summary's "errors"). Status 2 without: a file could not be read.
              status=0
              edmik merge "$@" --json > /results/summary.json.part || status=$?
              if [ -s /results/summary.json.part ]; then
                mv /results/summary.json.part /results/summary.json
                edmik merge "$@" || true
              fi
              exit "$status"
          resources:
            requests:
              cpu: "1"
              memory: 512Mi        # about 20 bytes a goal (40 with the ablation): 10^7 goals, 200-400 MB
            limits:
              memory: 2Gi
          volumeMounts:
            - name: data
              mountPath: /results
              subPath: results/run-1   # = edmik-batch-job.yaml
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: edmik-results
