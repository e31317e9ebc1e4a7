# Prometheus from Debian 12's package, for machines that cannot pull
# prom/prometheus (scripts/container_check.sh builds it; SCN_PROMETHEUS_IMAGE
# picks it in docker-compose.yml). Same entry point and arguments as the
# upstream image: the config at /etc/prometheus/prometheus.yml, data in
# /prometheus, the UI and API on 9090.
#   docker build -f deploy/prometheus.Dockerfile -t scn-prometheus deploy
FROM debian:12
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends prometheus \
 && rm -rf /var/lib/apt/lists/* \
 && mkdir -p /prometheus && chown prometheus:prometheus /prometheus
USER prometheus
EXPOSE 9090
ENTRYPOINT ["/usr/bin/prometheus"]
CMD ["--config.file=/etc/prometheus/prometheus.yml", "--storage.tsdb.path=/prometheus"]
