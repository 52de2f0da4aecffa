# A pod that only holds the shared volume open at /data: copy scenes in,
# watch the shards' files grow, copy the summary out (docs/cluster.md).
#
#     kubectl apply -f deploy/kubernetes/edmik-shell-pod.yaml
#     kubectl wait --for=condition=Ready pod/edmik-shell
#     kubectl cp my-scenes edmik-shell:/data/scenes
#     kubectl exec edmik-shell -- ls /data/scenes /data/scenes/robots
#     kubectl exec edmik-shell -- sh -c 'wc -l /data/results/run-1/shard-*.jsonl | tail -n 1'
#     kubectl cp edmik-shell:/data/results/run-1/summary.json summary.json
#     kubectl delete pod edmik-shell
apiVersion: v1
kind: Pod
metadata:
  name: edmik-shell
  labels:
    app: edmik
spec:
  containers:
    - name: shell
      image: edmik:latest          # placeholder: the image built from deploy/Dockerfile
      imagePullPolicy: IfNotPresent
      command: ["sleep", "infinity"]
      resources:
        requests:
          cpu: 100m
          memory: 64Mi
      volumeMounts:
        - name: data
          mountPath: /data
  volumes:
    - name: data
      persistentVolumeClaim:
        claimName: edmik-results
