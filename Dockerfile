# The SceneCollisionNet service and tools on Debian 12. Installs with the
# same script as README and CI, and builds the same way, so the three stay
# in lockstep by construction.
#
#   docker build -t scenecollisionnet .                         # tools + service (default)
#   docker build --target service -t scenecollisionnet-service .  # the service alone
FROM debian:12 AS build

WORKDIR /src
COPY scripts/install_deps.sh scripts/install_deps.sh
RUN bash scripts/install_deps.sh && rm -rf /var/lib/apt/lists/*
COPY . .
# A compiler cache only when one is mounted for the build (scripts/
# container_check.sh: podman build -v HOST_CCACHE:/ccache --build-arg
# SCN_CCACHE_DIR=/ccache); without it ccache stays off, so that no cache is
# left in the image.
ARG SCN_CCACHE_DIR=
RUN if [ -n "$SCN_CCACHE_DIR" ]; then export CCACHE_DIR="$SCN_CCACHE_DIR" CCACHE_BASEDIR=/src; \
    else export CCACHE_DISABLE=1; fi \
 && bash scripts/build.sh -DSCN_BUILD_TESTS=OFF \
 && install -m 755 build/tools/scn/scn build/server/scn_server build/client/scn_client \
      build/bench/load/scn_loadtest /usr/local/bin/ \
 && mkdir -p /usr/local/share/scn \
 && bash scripts/runtime_packages.sh /usr/local/bin/scn_server /usr/local/bin/scn_client \
      /usr/local/bin/scn_loadtest > /usr/local/share/scn/service-packages.txt

# The service alone. scn_server, scn_client and scn_loadtest link no
# libtorch (checked by ctest), so this stage carries only their run-time
# libraries. The package list is derived in the build stage from what the
# binaries load (scripts/runtime_packages.sh: ldd, then dpkg -S), not
# written by hand: a hand-written list once lacked prometheus-cpp and the
# image could not start.
FROM debian:12 AS service-root
COPY --from=build /usr/local/share/scn/service-packages.txt /usr/local/share/scn/
# Documentation, manual pages, translations and apt's lists and caches are
# dropped (the licence notices, /usr/share/doc/*/copyright, stay); dpkg's
# excludes keep them out of packages installed later in derived images too.
RUN printf '%s\n' 'path-exclude=/usr/share/doc/*' 'path-include=/usr/share/doc/*/copyright' \
      'path-exclude=/usr/share/man/*' 'path-exclude=/usr/share/info/*' \
      'path-exclude=/usr/share/locale/*' 'path-exclude=/usr/share/lintian/*' \
      > /etc/dpkg/dpkg.cfg.d/scn-nodoc \
 && apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      $(cat /usr/local/share/scn/service-packages.txt) \
 && apt-get clean \
 && find /usr/share/doc -type f ! -name copyright -delete \
 && find /usr/share/doc -type d -empty -delete \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/* /var/cache/debconf/*-old /var/lib/dpkg/*-old \
      /var/log/apt /var/log/dpkg.log /usr/share/man /usr/share/info /usr/share/locale \
      /usr/share/lintian
COPY --from=build /usr/local/bin/scn_server /usr/local/bin/scn_client /usr/local/bin/scn_loadtest \
     /usr/local/bin/
# The image refuses to build when a binary would not start.
RUN if ldd /usr/local/bin/scn_server /usr/local/bin/scn_client /usr/local/bin/scn_loadtest \
        | grep 'not found'; then echo "service image: libraries missing" >&2; exit 1; fi
COPY models /models

# One layer: what the base image's own layers held and the step above
# deleted (its documentation) is not carried underneath.
FROM scratch AS service
COPY --from=service-root / /
ENV PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
    OMP_NUM_THREADS=2
EXPOSE 50051 9090
ENTRYPOINT ["scn_server"]
CMD ["--checkers", "learned,point-distance", "--model", "/models/compact-v2/model.scnmodel"]

# The default image: the offline tool, the service and every dependency
# (training needs libtorch).
FROM build AS tools
ENV OMP_NUM_THREADS=2
ENTRYPOINT ["scn"]
CMD ["demo", "--out", "/tmp/demo"]
# The service from this image: docker run -p 50051:50051 -p 9090:9090 --entrypoint scn_server \
#   IMAGE --checkers learned --model /src/models/compact-v2/model.scnmodel
