# Scale on CPU, and on the computations waiting for a worker: computing tables is CPU-bound,
# serving cached ones is cheap, and a queue that grows means clients wait. Any replica serves
# what another computed (shared bucket), and a pod's jobs are answered by every pod and taken
# over after its lease when it goes, so scaling in loses nothing but a memory cache.
#
# The queue metric is `glory_compute_queue_depth` from each pod's /metrics, which an adapter
# (prometheus-adapter, KEDA's Prometheus scaler) must expose as the per-pod custom metric
# `glory_compute_queue_depth`; without one, the HPA scales on CPU alone and reports the other
# metric as unavailable. One waiting computation per pod on average adds pods. (Followed jobs,
# those another pod computes, are not in the queue: each table is computed by one pod.)
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: glory-server
  labels:
    app.kubernetes.io/name: glory-server
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: glory-server
  minReplicas: 3
  maxReplicas: 12
  metrics:
    - type: Pods
      pods:
        metric:
          name: glory_compute_queue_depth
        target:
          type: AverageValue
          averageValue: "1"
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    scaleDown:
      # Computations run for seconds to minutes; do not scale in under them.
      stabilizationWindowSeconds: 300
      policies:
        - type: Pods
          value: 1
          periodSeconds: 60
