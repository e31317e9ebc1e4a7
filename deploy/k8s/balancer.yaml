# The nginx balancer in front of the StatefulSet (server.yaml), with the
# same config as the loopback test and the benchmark: the ConfigMap below is
# deploy/nginx/scn-balancer.conf.in rendered by deploy/nginx/render_conf.py
# with the arguments in its annotation (tests/scaleout/k8s_check.py renders
# it again and requires the same text; after editing the template run
# `deploy/nginx/render_conf.py --refresh deploy/k8s/balancer.yaml
# deploy/nginx/compose.conf`). Never applied to a cluster here.
#
# Upstreams are the replicas' stable names scn-N.scn (the headless Service,
# resolved in this namespace). Open-source nginx resolves them when it
# starts: after a replica's pod gets a new address, roll this Deployment
# (kubectl rollout restart deployment/scn-balancer), and after scaling the
# StatefulSet render the ConfigMap for the new replica count.
apiVersion: v1
kind: ConfigMap
metadata:
  name: scn-balancer
  annotations:
    scn.render-args: >-
      --listen 0.0.0.0:50051 --server scn-0.scn:50051 --server scn-1.scn:50051 --server scn-2.scn:50051 --run-dir /tmp --error-log /dev/stderr --access-log /dev/stdout --workers auto --user ""
data:
  nginx.conf: |
    # nginx as the L7 gRPC balancer in front of scn_server replicas.
    # Template: deploy/nginx/render_conf.py fills the placeholders (at-signs around a name) and
    # repeats the line holding scn-0.scn:50051 once per replica. The loopback scale-out
    # repeats the line holding scn-1.scn:50051 once per replica. The loopback scale-out
    # repeats the line holding scn-2.scn:50051 once per replica. The loopback scale-out
    # test, scripts/bench_balancer.sh, the Kubernetes ConfigMap
    # (deploy/k8s/balancer.yaml) and the compose config (compose.conf) are all
    # rendered from this one file.
    #
    # Routing: `hash $http_x_scn_route_key consistent` (ketama, 160 points per
    # replica) keeps every upload and query of one route key on one replica, so
    # its encoding cache stays warm; removing a replica moves only its keys.
    # Health: passive. A replica that refuses or breaks a connection is skipped
    # for fail_timeout after max_fails failures (open-source nginx has no active
    # gRPC health checks); grpc_next_upstream sends the call to the next replica
    # on the ring, which answers NOT_FOUND for scenes it has not seen and the
    # client re-uploads (every call of scn.collision.v1 is idempotent).
    worker_processes auto;
    pid /tmp/nginx.pid;
    error_log /dev/stderr warn;


    events {
      worker_connections 4096;
    }

    http {
      log_format scn '$remote_addr "$request" $status grpc=$upstream_http_grpc_status '
                     'key=$http_x_scn_route_key upstream=$upstream_addr '
                     'rt=$request_time urt=$upstream_response_time';
      access_log /dev/stdout scn;

      client_body_temp_path /tmp/client_body;
      proxy_temp_path /tmp/proxy;
      fastcgi_temp_path /tmp/fastcgi;
      uwsgi_temp_path /tmp/uwsgi;
      scgi_temp_path /tmp/scgi;

      upstream scn_replicas {
        hash $http_x_scn_route_key consistent;
        server scn-0.scn:50051 max_fails=1 fail_timeout=10s;
        server scn-1.scn:50051 max_fails=1 fail_timeout=10s;
        server scn-2.scn:50051 max_fails=1 fail_timeout=10s;
        # Idle HTTP/2 connections kept open to each replica (after `hash`).
        keepalive 32;
      }

      server {
        # HTTP/2 without TLS from clients (gRPC plaintext); upstream connections
        # are HTTP/2 as well (grpc_pass).
        listen 0.0.0.0:50051 http2;

        # Uploads carry clouds of up to --max-message-bytes (64 MiB by default).
        client_max_body_size 64m;
        # Streams (StreamQuery) stay open as long as a planner runs.
        client_body_timeout 1h;
        grpc_read_timeout 1h;
        grpc_send_timeout 1h;
        grpc_connect_timeout 2s;
        keepalive_timeout 1h;
        keepalive_requests 1000000;

        location / {
          grpc_pass grpc://scn_replicas;
          grpc_next_upstream error timeout http_502 http_503 http_504 non_idempotent;
          grpc_next_upstream_tries 3;
          # The route key and bearer token pass through untouched.
          grpc_set_header x-scn-route-key $http_x_scn_route_key;
        }
      }
    }
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: scn-balancer
  labels: {app.kubernetes.io/name: scn-balancer}
spec:
  replicas: 2
  selector:
    matchLabels: {app.kubernetes.io/name: scn-balancer}
  template:
    metadata:
      labels: {app.kubernetes.io/name: scn-balancer}
    spec:
      terminationGracePeriodSeconds: 20
      containers:
        - name: nginx
          # Debian 12's nginx is 1.22, the version the loopback test runs.
          image: nginx:1.22
          command: ["nginx", "-c", "/etc/scn-balancer/nginx.conf", "-g", "daemon off;"]
          ports:
            - {name: grpc, containerPort: 50051}
          readinessProbe:
            tcpSocket: {port: grpc}
            periodSeconds: 5
          livenessProbe:
            tcpSocket: {port: grpc}
            periodSeconds: 10
          # nginx proxying 64-pose requests: a few MB resident; CPU well under
          # the replicas' (deploy/README.md, balancer overhead).
          resources:
            requests: {cpu: 250m, memory: 32Mi}
            limits: {memory: 128Mi}
          volumeMounts:
            - {name: config, mountPath: /etc/scn-balancer, readOnly: true}
            - {name: tmp, mountPath: /tmp}
      volumes:
        - name: config
          configMap: {name: scn-balancer}
        - name: tmp
          emptyDir: {}
---
apiVersion: v1
kind: Service
metadata:
  name: scn-balancer
  labels: {app.kubernetes.io/name: scn-balancer}
spec:
  selector: {app.kubernetes.io/name: scn-balancer}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc}
