# The crane system's container image: the four DDS services and cranectl, with the plant files
# and the loopback profile as default configuration. Build from the repository root:
#
#   docker build -f deploy/Dockerfile -t crane-automation .
#   podman build --network host --build-arg BASE_IMAGE=localhost/bookworm-base \
#       -f deploy/Dockerfile -t localhost/crane-automation .        # no registry: local base
#
# BASE_IMAGE is any Debian 12 (bookworm) image; both stages use it.
ARG BASE_IMAGE=debian:bookworm-slim

# ---- build stage: compilers, headers, fastddsgen (Java); never shipped ----
FROM ${BASE_IMAGE} AS build
ARG BUILD_JOBS=2
ENV DEBIAN_FRONTEND=noninteractive
RUN apt-get update -q \
 && apt-get install -y -q --no-install-recommends \
      build-essential cmake ninja-build pkg-config ccache \
      libeigen3-dev libyaml-cpp-dev libasio-dev \
      libfastrtps-dev libfastcdr-dev fastddsgen \
      libspdlog-dev \
      libcli11-dev nlohmann-json3-dev prometheus-cpp-dev libsqlite3-dev \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY CMakeLists.txt ./
COPY common common
COPY idl idl
COPY services services
COPY configs configs
# RelWithDebInfo (-O2, the flags CI tests; stripped at install); warnings do not fail this build
# (CRANE_WERROR is off by default). A compiler cache only where the builder mounts a writable
# directory at /ccache (`podman build -v DIR:/ccache`, as tests/deploy/container_test.sh does):
# a rebuild after a source change then recompiles only what changed. Without it, no ccache.
RUN if [ -d /ccache ] && [ -w /ccache ]; then export CCACHE_DIR=/ccache; cache=ON; else cache=OFF; fi \
 && cmake -S /src -B /build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DCRANE_BUILD_TESTS=OFF -DCRANE_BUILD_BENCH=OFF -DCRANE_CCACHE="$cache" \
 && cmake --build /build --parallel "${BUILD_JOBS}" \
 && cmake --install /build --prefix /opt/crane --strip

# ---- runtime stage: shared libraries, binaries, configs; runs as an unprivileged user ----
FROM ${BASE_IMAGE} AS runtime
# The services' user. Should a plant profile add Fast DDS's shared-memory transport, its segments
# are writable by their owner only, so a client on the host that talks to the containers over
# shared memory (ipc: host) must run with this uid; pick the plant's client account's uid here.
ARG CRANE_UID=10001
ARG CRANE_GID=10001
ENV DEBIAN_FRONTEND=noninteractive
RUN apt-get update -q \
 && apt-get install -y -q --no-install-recommends \
      libspdlog1.10 libfmt9 \
      libfastrtps2.9 libfastcdr1 libyaml-cpp0.7 libprometheus-cpp-core1.0 libprometheus-cpp-pull1.0 libsqlite3-0 \
 && rm -rf /var/lib/apt/lists/* \
 && groupadd --system --gid "${CRANE_GID}" crane \
 && useradd --system --uid "${CRANE_UID}" --gid crane --home-dir /var/lib/crane --shell /usr/sbin/nologin crane \
 && install -d -o crane -g crane -m 0750 /var/lib/crane
COPY --from=build /opt/crane /opt/crane
COPY deploy/crane-healthcheck.sh /opt/crane/bin/crane-healthcheck
# The configs live at /opt/crane/share/crane/configs; compose mounts the plant's own at /etc/crane.
# SKIP_DEFAULT_XML_FILE: a stray ./DEFAULT_FASTRTPS_PROFILES.xml must never replace the profile.
ENV PATH=/opt/crane/bin:/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
    SKIP_DEFAULT_XML_FILE=1
# /var/lib/crane: the dispatcher's job store directory; compose mounts a named volume there (no
# VOLUME here: the other services would each get an anonymous volume they never use).
USER crane:crane
WORKDIR /var/lib/crane
CMD ["cranectl", "--help"]
