# The AERO loop's image (README, "Deploying"): built from the source tree, then only the
# installed programs and configs on a small Debian runtime. From the repository's root:
#   docker-compose -f deploy/compose/docker-compose.yml build
# Stage 1: build with Debian 12's own packages (the ones tools/aero setup installs to build).
FROM debian:12 AS build
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      cmake ninja-build g++ pkg-config libfastrtps-dev libfastcdr-dev fastddsgen \
      libeigen3-dev libprotobuf-dev protobuf-compiler libspdlog-dev libgtest-dev \
      libssl-dev libsystemd-dev \
 && rm -rf /var/lib/apt/lists/*
COPY . /src
# Only the programs a deployment runs (not the tests, not the offline tools), installed to
# /opt/aero as `cmake --install` lays them out: bin/, etc/aero/, share/.
RUN cmake -S /src -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release \
 && cmake --build /build --target aero_plant aero_estimator aero_controller aero_setpoint \
      aero_recorder aero_ctl \
 && cmake --install /build --prefix /opt/aero

# Stage 2: the runtime libraries of those programs, nothing to build with.
FROM debian:12-slim
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libfastrtps2.9 libfastcdr1 libprotobuf32 libspdlog1.10 libfmt9 libssl3 libsystemd0 \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10231 --user-group --home-dir /var/lib/aero --create-home aero
COPY --from=build /opt/aero /opt/aero
ENV PATH=/opt/aero/bin:$PATH
# A fixed uid: the lab's keys (mode 600) mounted from the host must be readable by it
# (chown -R 10231 deploy/compose/lab).
USER aero
WORKDIR /var/lib/aero
