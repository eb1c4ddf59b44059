# horseback with its SQLite database on a named volume. Untested here (no Docker engine
# in the workplace).
#
#   docker compose -f docker/compose.yaml up --build
#   curl http://127.0.0.1:8080/readyz
services:
  horseback:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    ports:
      - "127.0.0.1:8080:8080"
    volumes:
      - horseback-data:/data
    environment:
      HORSEBACK_DATABASE_URL: sqlite:///data/horseback.db
      HORSEBACK_BIND: 0.0.0.0:8080
      # HORSEBACK_WORKERS: "4"        # default: the number of cores
      # HORSEBACK_NO_DEMO: "true"     # skip the demo set on an empty database
      HORSEBACK_LOG: info
      HORSEBACK_LOG_FORMAT: json
    # Give running jobs time to finish on `docker compose stop` (the server waits 30 s).
    stop_grace_period: 40s
    restart: unless-stopped

volumes:
  horseback-data:
