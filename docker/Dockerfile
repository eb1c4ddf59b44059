# horseback: the HTTP service in a container.
#
#   docker build -f docker/Dockerfile -t horseback .
#   docker run --network host -e HORSEBACK_BIND=127.0.0.1:8080 -v horseback-data:/data horseback
#   (or with a bridge network: docker run -p 127.0.0.1:8080:8080 -v horseback-data:/data horseback)
#
# Stage `runtime-base` is a slim Debian with a non-root user and the SQLite database on a
# volume (/data); stage `build` builds the release binary; stage `runtime` (the default
# target) is runtime-base plus that binary and nothing else. SQLite is bundled into the
# binary (sqlx's `bundled`), so the runtime needs no libsqlite3.
#
# The base images are build arguments, the official images by default:
#   --build-arg BUILD_IMAGE=rust:1.89-bookworm --build-arg RUNTIME_IMAGE=debian:bookworm-slim
# CI (.ci/docker.sh) cannot pull images: it gives RUNTIME_IMAGE a Debian bookworm root made
# with debootstrap, builds `--target runtime-base`, and adds the binary its tests built to
# that (so the image it tests is this file's runtime stage with another binary). It checks
# the build stage by building the binary from exactly the files the COPY lines below take,
# without Docker; .ci/docker.sh reads these lines and refuses any form it does not know, so
# keep them plain (`COPY path... dest`).
#
# runtime-base must stay the first stage: the classic builder (no BuildKit) builds every
# stage before the target, and `--target runtime-base` must not need the Rust image.

ARG BUILD_IMAGE=rust:1.89-bookworm
ARG RUNTIME_IMAGE=debian:bookworm-slim

FROM ${RUNTIME_IMAGE} AS runtime-base
# curl for the HEALTHCHECK (horseback has no probe of its own); a base that has it and the
# CA certificates already (CI's) needs no apt.
RUN set -eu; \
    if ! command -v curl >/dev/null || [ ! -e /etc/ssl/certs/ca-certificates.crt ]; then \
      apt-get update; \
      apt-get install -y --no-install-recommends ca-certificates curl; \
      rm -rf /var/lib/apt/lists/*; \
    fi; \
    useradd --system --uid 10001 --home-dir /data --shell /usr/sbin/nologin horseback; \
    mkdir -p /data; \
    chown horseback:horseback /data
USER horseback
WORKDIR /data
VOLUME ["/data"]
ENV HORSEBACK_DATABASE_URL=sqlite:///data/horseback.db \
    HORSEBACK_BIND=0.0.0.0:8080 \
    HORSEBACK_LOG=info \
    HORSEBACK_LOG_FORMAT=json
EXPOSE 8080
# The port is HORSEBACK_BIND's, so the check follows a container bound elsewhere.
HEALTHCHECK --interval=30s --timeout=3s --start-period=10s \
  CMD curl -fsS "http://127.0.0.1:${HORSEBACK_BIND##*:}/readyz" >/dev/null || exit 1
# SIGTERM (docker stop) stops gracefully: running jobs finish or return to the queue. The
# server waits up to HORSEBACK_SHUTDOWN_GRACE_S (30 s) for them: give `docker stop -t 40`.
STOPSIGNAL SIGTERM
ENTRYPOINT ["horseback", "serve"]

FROM ${BUILD_IMAGE} AS build
WORKDIR /src
COPY Cargo.toml Cargo.lock ./
COPY src ./src
# askama compiles the web pages' templates into the binary.
COPY templates ./templates
COPY migrations ./migrations
COPY data ./data
COPY benches ./benches
# Declared test targets must exist for cargo to read the manifest; src includes one of
# tests/fixtures too.
COPY tests ./tests
RUN cargo build --release --locked --bin horseback

FROM runtime-base AS runtime
COPY --from=build /src/target/release/horseback /usr/local/bin/horseback
