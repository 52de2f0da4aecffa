# The shared volume of an edmik run: the scenes (scenes/ with its robots/)
# and the shards' results. Every pod of the batch Job mounts it at once, on
# any node, so it needs a storage class with ReadWriteMany (NFS, CephFS, a
# cloud file store). Size: a few hundred bytes a goal of JSONL (measure one
# shard, docs/cluster.md), so 10^7 goals take a few GB.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: edmik-results
  labels:
    app: edmik
spec:
  accessModes: [ReadWriteMany]
  # storageClassName: my-rwx-class   # a class with ReadWriteMany, if not the default
  resources:
    requests:
      storage: 20Gi
