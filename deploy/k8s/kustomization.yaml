apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - pvc.yaml
  - deployment.yaml
  - service.yaml
  - hpa.yaml
  - pdb.yaml
# The trainer Job is applied on its own: kubectl apply -f deploy/k8s/trainer-job.yaml
