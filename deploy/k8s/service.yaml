# Headless: DNS returns every ready pod, so gRPC clients balance per call on their side
# (e.g. dns:///posetransfer.NAMESPACE.svc.cluster.local:50051 with round_robin).
apiVersion: v1
kind: Service
metadata:
  name: posetransfer
  labels: {app.kubernetes.io/name: posetransfer}
spec:
  clusterIP: None
  selector: {app.kubernetes.io/name: posetransfer, app.kubernetes.io/component: server}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc, protocol: TCP, appProtocol: grpc}
    - {name: metrics, port: 9090, targetPort: metrics, protocol: TCP}
