# The collision service as a StatefulSet: stable pod names (scn-0, scn-1,
# scn-2) give stable DNS names (scn-N.scn.<namespace>.svc.cluster.local)
# for the balancer's consistent hash and the replica name in ServerInfo.
# Built from the repository's Dockerfile (binaries in /src/build).
# Checked structurally by tests/scaleout/k8s_check.py; never applied to a
# cluster here (see deploy/README.md).
apiVersion: v1
kind: Service
metadata:
  name: scn
  labels: {app.kubernetes.io/name: scn}
spec:
  # Headless: one DNS A record per pod, for the balancer's upstreams and
  # for clients that keep their own ring (ResolveReplicas on scn:50051).
  clusterIP: None
  # Records exist before the pods are ready, so nginx can resolve every
  # upstream name when it starts.
  publishNotReadyAddresses: true
  selector: {app.kubernetes.io/name: scn}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc}
    - {name: metrics, port: 9090, targetPort: metrics}
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: scn
  labels: {app.kubernetes.io/name: scn}
spec:
  serviceName: scn
  replicas: 3
  # Replicas are independent (each its own cache): start and stop them
  # together rather than one by one.
  podManagementPolicy: Parallel
  selector:
    matchLabels: {app.kubernetes.io/name: scn}
  template:
    metadata:
      labels: {app.kubernetes.io/name: scn}
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9090"
        prometheus.io/path: /metrics
    spec:
      # SIGTERM starts the drain: NOT_SERVING at once, answers for
      # --drain-grace-ms (5 s), then in-flight work gets up to
      # --shutdown-timeout-ms (10 s). 20 s covers both with margin, so the
      # kubelet's SIGKILL never cuts a drain short. No preStop hook: the
      # server drains by itself, and Kubernetes takes a terminating pod out
      # of the Service endpoints at the same time.
      terminationGracePeriodSeconds: 20
      containers:
        - name: scn-server
          image: scenecollisionnet:latest
          command: ["/src/build/server/scn_server"]
          args:
            - --listen=0.0.0.0:50051
            - --metrics-listen=0.0.0.0:9090
            - --checkers=point-distance
            - --replica-name=$(POD_NAME)
            - --workers=2
            - --cache-bytes=536870912
            - --drain-grace-ms=5000
            - --shutdown-timeout-ms=10000
          env:
            - name: POD_NAME
              valueFrom: {fieldRef: {fieldPath: metadata.name}}
          ports:
            - {name: grpc, containerPort: 50051}
            - {name: metrics, containerPort: 9090}
          # Kubernetes' own gRPC probe (1.24+) calls grpc.health.v1; the
          # server answers NOT_SERVING while draining, so readiness drops
          # at once on SIGTERM.
          readinessProbe:
            grpc: {port: 50051}
            periodSeconds: 2
            failureThreshold: 1
          livenessProbe:
            grpc: {port: 50051}
            initialDelaySeconds: 5
            periodSeconds: 10
            failureThreshold: 3
          # Sized from scripts/bench_balancer.sh (deploy/README.md): a
          # point-distance replica under load reached 182 MB resident with
          # one scene cached; plus the --cache-bytes budget (512 MiB) the
          # cache may fill. Two workers, one core each.
          resources:
            requests: {cpu: "2", memory: 768Mi}
            limits: {memory: 1Gi}
