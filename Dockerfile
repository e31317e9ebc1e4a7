# The SceneCollisionNet service and tools on Debian 12. Installs with the
# same script as README and CI, and builds the same way, so the three stay
# in lockstep by construction.
FROM debian:12

WORKDIR /src
COPY scripts/install_deps.sh scripts/install_deps.sh
RUN bash scripts/install_deps.sh && rm -rf /var/lib/apt/lists/*
COPY . .
RUN bash scripts/build.sh -DSCN_BUILD_TESTS=OFF \
 && install -m 755 build/tools/scn/scn build/server/scn_server build/client/scn_client \
      build/client/scn_loadtest /usr/local/bin/

ENV OMP_NUM_THREADS=2
ENTRYPOINT ["scn"]
CMD ["demo", "--out", "/tmp/demo"]
# The service: docker run -p 50051:50051 -p 9090:9090 --entrypoint scn_server IMAGE \
#   --checkers learned --model /src/models/compact-v1/model.scnmodel
