# Trains a model on freshly generated data and publishes it as the next version of
# `humanoid` in the shared repository; the servers pick it up without a restart.
apiVersion: batch/v1
kind: Job
metadata:
  name: posetransfer-train
  labels: {app.kubernetes.io/name: posetransfer, app.kubernetes.io/component: trainer}
spec:
  backoffLimit: 2
  ttlSecondsAfterFinished: 86400
  template:
    metadata:
      labels: {app.kubernetes.io/name: posetransfer, app.kubernetes.io/component: trainer}
    spec:
      restartPolicy: OnFailure
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile: {type: RuntimeDefault}
      containers:
        - name: train
          image: localhost/posetransfer:latest
          imagePullPolicy: IfNotPresent
          command: ["/bin/sh", "-c"]
          # Checkpoints live in /work/train: a restarted pod on the same node resumes.
          args:
            - >-
              posetransfer-synth --out /work/data --preset default &&
              posetransfer-train --data /work/data --species humanoid --preset default
              --model_root /models --name humanoid --work_dir /work/train
          resources:
            requests: {cpu: "2", memory: 4Gi}
            limits: {cpu: "4", memory: 8Gi}
          volumeMounts:
            - {name: models, mountPath: /models}
            - {name: work, mountPath: /work}
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: ["ALL"]}
      volumes:
        - name: models
          persistentVolumeClaim: {claimName: posetransfer-models}
        - name: work
          emptyDir: {sizeLimit: 10Gi}
