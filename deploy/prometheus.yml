# Scrapes the collision service's /metrics (scn_server --metrics-listen).
global:
  scrape_interval: 5s
  evaluation_interval: 15s

scrape_configs:
  - job_name: scn-server
    metrics_path: /metrics
    static_configs:
      - targets: ["scn-server:9090"]
    # Behind the scale-out setup (docker-compose.scaleout.yml), list every
    # replica instead:
    #   - targets: ["scn-server-1:9090", "scn-server-2:9090", "scn-server-3:9090"]
