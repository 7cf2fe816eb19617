# The model repository: ROOT/<name>/<version>/, written by the trainer Job, read by every
# server replica (ReadWriteMany: NFS, CephFS, EFS, ... ).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: posetransfer-models
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests: {storage: 2Gi}
