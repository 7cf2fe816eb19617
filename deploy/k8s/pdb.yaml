apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: posetransfer-server
spec:
  minAvailable: 1
  selector:
    matchLabels: {app.kubernetes.io/name: posetransfer, app.kubernetes.io/component: server}
