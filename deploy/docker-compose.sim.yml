# With the simulated workcell (the `sim` profile): the planner also waits
# for the simulated driver to be healthy.
#   docker compose -f deploy/docker-compose.yml -f deploy/docker-compose.sim.yml --profile sim up --build
# In its own file because the main file's planner must also start without
# the profile (a real arm's driver), and only Compose 2.20 and later can say
# "optional dependency" there (`required: false`); Compose 1.29 and older
# 2.x reject it. Checked with the main file by tests/scaleout/compose_check.py.
services:
  planner:
    depends_on:
      sim-driver:
        condition: service_healthy
