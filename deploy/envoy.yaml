# Envoy as the L7 gRPC load balancer in front of several scn_server
# replicas. Requests are routed by a ring hash of the "x-scn-route-key"
# header (the C++ client's ClientOptions::route_key, scn_client --route-key),
# so one planner's uploads and queries land on one replica and its encoding
# cache stays warm; requests without the header are spread at random.
# Active gRPC health checks take a draining replica (NOT_SERVING) out of the
# ring before it closes its streams.
static_resources:
  listeners:
    - name: grpc
      address:
        socket_address: { address: 0.0.0.0, port_value: 50051 }
      filter_chains:
        - filters:
            - name: envoy.filters.network.http_connection_manager
              typed_config:
                "@type": type.googleapis.com/envoy.extensions.filters.network.http_connection_manager.v3.HttpConnectionManager
                stat_prefix: scn
                codec_type: AUTO
                stream_idle_timeout: 0s    # StreamQuery streams live long
                route_config:
                  name: scn
                  virtual_hosts:
                    - name: scn
                      domains: ["*"]
                      routes:
                        - match: { prefix: "/scn.collision.v1.CollisionService/" }
                          route:
                            cluster: scn_servers
                            timeout: 0s
                            hash_policy:
                              - header: { header_name: x-scn-route-key }
                            retry_policy:
                              retry_on: unavailable
                              num_retries: 2
                        - match: { prefix: "/" }
                          route: { cluster: scn_servers, timeout: 0s }
                http_filters:
                  - name: envoy.filters.http.router
                    typed_config:
                      "@type": type.googleapis.com/envoy.extensions.filters.http.router.v3.Router
  clusters:
    - name: scn_servers
      type: STRICT_DNS
      lb_policy: RING_HASH
      ring_hash_lb_config: { minimum_ring_size: 1024 }
      typed_extension_protocol_options:
        envoy.extensions.upstreams.http.v3.HttpProtocolOptions:
          "@type": type.googleapis.com/envoy.extensions.upstreams.http.v3.HttpProtocolOptions
          explicit_http_config:
            http2_protocol_options: {}
      health_checks:
        - timeout: 1s
          interval: 2s
          unhealthy_threshold: 1
          healthy_threshold: 2
          grpc_health_check: {}
      load_assignment:
        cluster_name: scn_servers
        endpoints:
          - lb_endpoints:
              - endpoint: { address: { socket_address: { address: scn-server-1, port_value: 50051 } } }
              - endpoint: { address: { socket_address: { address: scn-server-2, port_value: 50051 } } }
              - endpoint: { address: { socket_address: { address: scn-server-3, port_value: 50051 } } }

admin:
  address:
    socket_address: { address: 0.0.0.0, port_value: 9901 }
