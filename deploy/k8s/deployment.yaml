# Stateless gRPC replicas serving the shared, read-only model repository (the PVC).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: posetransfer-server
  labels: {app.kubernetes.io/name: posetransfer, app.kubernetes.io/component: server}
spec:
  replicas: 2
  selector:
    matchLabels: {app.kubernetes.io/name: posetransfer, app.kubernetes.io/component: server}
  strategy:
    type: RollingUpdate
    rollingUpdate: {maxUnavailable: 0, maxSurge: 1}
  template:
    metadata:
      labels: {app.kubernetes.io/name: posetransfer, app.kubernetes.io/component: server}
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9090"
        prometheus.io/path: /metrics
    spec:
      # Longer than --drain_seconds plus the preStop pause, so SIGTERM can drain.
      terminationGracePeriodSeconds: 40
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile: {type: RuntimeDefault}
      initContainers:
        # Seeds an empty repository with the models shipped in the image (never overwrites).
        - name: seed-models
          image: localhost/posetransfer:latest
          imagePullPolicy: IfNotPresent
          command: ["/bin/sh", "-c", "cp -Rn /models/. /repository/"]
          volumeMounts:
            - {name: models, mountPath: /repository}
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: ["ALL"]}
      containers:
        - name: server
          image: localhost/posetransfer:latest
          imagePullPolicy: IfNotPresent
          # Plaintext inside the pod network (TLS: add --tls_cert/--tls_key from a Secret).
          args: ["--address=0.0.0.0:50051", "--allow_insecure", "--metrics_address=0.0.0.0:9090",
                 "--model_root=/models", "--default_model=humanoid", "--drain_seconds=25",
                 "--worker_threads=2"]
          ports:
            - {name: grpc, containerPort: 50051, protocol: TCP}
            - {name: metrics, containerPort: 9090, protocol: TCP}
          # Native gRPC health probes (grpc.health.v1): ready when the service can serve,
          # alive while the process answers at all.
          readinessProbe:
            grpc: {port: 50051, service: posetransfer.v1.PoseTransfer}
            periodSeconds: 5
            failureThreshold: 2
          livenessProbe:
            grpc: {port: 50051}
            periodSeconds: 10
            failureThreshold: 6
          startupProbe:
            grpc: {port: 50051}
            periodSeconds: 5
            failureThreshold: 60
          lifecycle:
            # Lets endpoint removal reach clients before the server stops accepting calls.
            preStop:
              exec: {command: ["sleep", "5"]}
          resources:
            requests: {cpu: "1", memory: 1Gi}
            limits: {cpu: "2", memory: 3Gi}
          volumeMounts:
            - {name: models, mountPath: /models, readOnly: true}
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: ["ALL"]}
      volumes:
        - name: models
          persistentVolumeClaim: {claimName: posetransfer-models}
