#!/usr/bin/env bash
# Installs every Debian package the build, the tests and the demo need.
# Idempotent: packages already present are left alone, and apt is not touched at all
# when nothing is missing. Run as root (or with sudo available) on Debian 12.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config
  # compiler cache: CI and rebuilds on the same machine reuse objects (CMakeLists.txt uses it when
  # present; a build without it is the same build, only slower)
  ccache
  # core libraries
  libeigen3-dev libyaml-cpp-dev libasio-dev
  # DDS middleware and its IDL compiler and tools
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  # command-line and JSON helpers
  libcli11-dev nlohmann-json3-dev
  # the services' log (spdlog; its libfmt comes with it)
  libspdlog-dev
  # the dispatcher's job store (SQLite) and the sqlite3 shell that opens it
  libsqlite3-dev sqlite3
  # tests and benchmarks
  googletest libgtest-dev libgmock-dev libbenchmark-dev
  # sanitizer build and libFuzzer targets
  clang libclang-rt-14-dev
  # container deployment test (tests/deploy): Podman with runc, the Docker-API compose client,
  # debootstrap for the local base image, jq for cranectl's JSON
  podman runc docker-compose debootstrap jq
  # multi-host test (tests/deploy): network namespaces, packet counters, ping
  iproute2 iptables iputils-ping
  # DDS Security: certificates and signed documents (deploy/security), the loopback capture of
  # the security tests
  openssl tcpdump
  # the MES interop test (tests/interop): a client on Eclipse Cyclone DDS and its IDL compiler
  cyclonedds-dev cyclonedds-tools
  # Prometheus metrics (--metrics): the client library, the server and curl for the metrics test
  prometheus-cpp-dev prometheus curl
  # figures of cranectl --plot (gnuplot without X11; any other gnuplot on PATH will do as well)
  gnuplot-nox
)

missing=()
for p in "${packages[@]}"; do
  # gnuplot-nox is there when a gnuplot binary is, whichever variant (gnuplot-qt, -x11) brought it.
  if [ "$p" = gnuplot-nox ] && command -v gnuplot >/dev/null 2>&1; then continue; fi
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
