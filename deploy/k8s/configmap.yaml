# Configuration of every replica (server/README.md lists each variable).
apiVersion: v1
kind: ConfigMap
metadata:
  name: glory-server
  labels:
    app.kubernetes.io/name: glory-server
data:
  GLORY_LISTEN: "0.0.0.0:8080"
  # The shared store: every replica reads what any replica computed. Entries are immutable and
  # content-addressed; a table being computed is claimed there with a conditional create (the
  # store must honour If-None-Match: AWS S3, R2, MinIO and SeaweedFS do), so one pod computes it
  # and every pod answers for its job.
  GLORY_STORE: "s3://glory-tables/prod"
  AWS_REGION: "eu-west-1"
  # Only for S3-compatible servers (MinIO, SeaweedFS, Ceph, R2); leave out for AWS S3.
  # GLORY_S3_ENDPOINT: "http://seaweedfs-s3.storage.svc:8333"
  GLORY_MEMORY_BUDGET_BYTES: "536870912"
  GLORY_WORKERS: "2"
  GLORY_MAX_QUEUE: "16"
  GLORY_COMPUTE_BUDGET_SECONDS: "3600"
  GLORY_INLINE_SECONDS: "2"
  GLORY_REQUEST_TIMEOUT_S: "30"
  # Seconds a connection may take to send a request head; idle connections close after it too,
  # so an Ingress's idle upstream keep-alive should be shorter.
  GLORY_HEADER_READ_TIMEOUT_S: "10"
  GLORY_SHUTDOWN_GRACE_S: "30"
  # A pod's claim on a table it computes holds this long without renewal: a killed pod's
  # computation is taken over by another this long after its last renewal.
  GLORY_LEASE_S: "15"
  # A job nobody waits for or polls for this long is cancelled.
  GLORY_JOB_GRACE_S: "60"
  # Who may compute: behind the Ingress every connection comes from it, so budgets are keyed by
  # the X-Forwarded-For it appends. Budgets are per replica (a client may spend one on each).
  GLORY_TRUST_FORWARDED_FOR: "true"
  GLORY_CLIENT_BUDGET_SECONDS: "3600"
  GLORY_BUDGET_WINDOW_S: "3600"
  GLORY_COMPUTE_MEMORY_BUDGET_BYTES: "1073741824"
  GLORY_LOG_FORMAT: "json"
  RUST_LOG: "info"
