# horseback: the HTTP service in a container. Untested here (no Docker engine in the
# workplace); kept simple on purpose.
#
#   docker build -f docker/Dockerfile -t horseback .
#   docker run -p 8080:8080 -v horseback-data:/data horseback
#
# Stage 1 builds the release binary; stage 2 is a slim runtime with a non-root user and
# the SQLite database on a volume (/data). SQLite is bundled into the binary (sqlx's
# `bundled`), so the runtime needs no libsqlite3.

FROM rust:1.89-bookworm AS build
WORKDIR /src
COPY Cargo.toml Cargo.lock ./
COPY src ./src
COPY migrations ./migrations
COPY data ./data
COPY benches ./benches
# Declared test targets must exist for cargo to read the manifest.
COPY tests ./tests
RUN cargo build --release --locked --bin horseback

FROM debian:bookworm-slim
RUN apt-get update \
 && apt-get install -y --no-install-recommends ca-certificates curl \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --home-dir /data --shell /usr/sbin/nologin horseback \
 && mkdir -p /data && chown horseback:horseback /data
COPY --from=build /src/target/release/horseback /usr/local/bin/horseback
USER horseback
WORKDIR /data
VOLUME ["/data"]
ENV HORSEBACK_DATABASE_URL=sqlite:///data/horseback.db \
    HORSEBACK_BIND=0.0.0.0:8080 \
    HORSEBACK_LOG=info \
    HORSEBACK_LOG_FORMAT=json
EXPOSE 8080
HEALTHCHECK --interval=30s --timeout=3s --start-period=10s \
  CMD curl -fsS http://127.0.0.1:8080/readyz >/dev/null || exit 1
# SIGTERM (docker stop) stops gracefully: running jobs finish or return to the queue.
STOPSIGNAL SIGTERM
ENTRYPOINT ["horseback", "serve"]
