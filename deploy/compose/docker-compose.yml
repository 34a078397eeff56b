# The AERO loop, one service per process (README, "Deploying"). From the repository's root:
#   docker-compose -f deploy/compose/docker-compose.yml up --build
# The scenario: AERO_SCENARIO=hover20 docker-compose ... (default test1), from the shell or a
# .env file beside this one.
# Every container has its own network namespace on the bridge network `aero`, at the address
# deploy/dds/compose.xml lists as its peer: discovery is unicast to those, no multicast.
# Fast DDS's shared memory is not used between containers: it needs the same IPC namespace
# (/dev/shm) and the same network identity (Fast DDS uses it only with participants it sees
# on its own host), which separate containers do not have; the profile is UDP only, so no
# shm_size, ipc: or /dev/shm volume is needed. One host, no containers: deploy/systemd.
version: "3.8"

x-aero: &aero
  image: aero:latest
  env_file: aero.env
  networks: [aero]
  volumes:
    - ../config:/etc/aero/config:ro
    - ../dds:/etc/aero/dds:ro
    - ./lab:/etc/aero/lab:ro
  # Healthy: the process has matched what it needs and its loop turned in the last 5 s.
  healthcheck:
    test: ["CMD-SHELL", "test -n \"$$(find /tmp/aero.health -newermt '-5 seconds' 2>/dev/null)\""]
    interval: 5s
    timeout: 3s
    retries: 3
    start_period: 60s

services:
  plant:
    <<: *aero
    build:
      context: ../..
      dockerfile: deploy/compose/Dockerfile
    command: [aero_plant, --scenario, "${AERO_SCENARIO:-test1}", --controllers, "cascade,lqr", --mode, lockstep]
    # Not restarted: a new plant is a new run (as its systemd unit).
    restart: "no"
    networks:
      aero: {ipv4_address: 10.231.10.10}
  estimator:
    <<: *aero
    command: [aero_estimator, --estimator, passthrough, --mode, lockstep, --period, "0.002"]
    restart: on-failure:3
    networks:
      aero: {ipv4_address: 10.231.10.11}
  setpoint:
    <<: *aero
    command: [aero_setpoint, --scenario, "${AERO_SCENARIO:-test1}"]
    restart: on-failure:3
    networks:
      aero: {ipv4_address: 10.231.10.12}
  recorder:
    <<: *aero
    command: [aero_recorder, --out, /var/lib/aero/run, --scenario, "${AERO_SCENARIO:-test1}", --controllers, "cascade,lqr",
              --controller-configs, "cascade,lqr", --mode, lockstep]
    restart: "no"
    volumes:
      - ../config:/etc/aero/config:ro
      - ../dds:/etc/aero/dds:ro
      - ./lab:/etc/aero/lab:ro
      # A named volume: docker gives it the image's /var/lib/aero, owned by the user aero.
      # The runs: docker cp "$(docker-compose ps -q recorder)":/var/lib/aero/run ./run
      - runs:/var/lib/aero
    networks:
      aero: {ipv4_address: 10.231.10.13}
  # One service per controller; the plant's --controllers is their failover order. A
  # restarted controller rejoins the running loop as a shadow. on-failure:3 (estimator and
  # setpoint too): compose cannot spare exit 2, a configuration error, as systemd's
  # RestartPreventExitStatus does, so a service that fails three times stays exited, its
  # reason in `docker-compose logs`.
  controller-cascade:
    <<: *aero
    command: [aero_controller, --controller, cascade, --mode, lockstep, --period, "0.002"]
    restart: on-failure:3
    networks:
      aero: {ipv4_address: 10.231.10.20}
  controller-lqr:
    <<: *aero
    command: [aero_controller, --controller, lqr, --mode, lockstep, --period, "0.002"]
    restart: on-failure:3
    networks:
      aero: {ipv4_address: 10.231.10.21}

volumes:
  runs:

networks:
  aero:
    driver: bridge
    ipam:
      config:
        - subnet: 10.231.10.0/24
