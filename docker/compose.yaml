# docker compose -f docker/compose.yaml up -d --build
# Then open http://127.0.0.1:8080/ (the dashboard) or use the clients with
# ROTORD_URL=http://127.0.0.1:8080.  The store lives in the rotord-data
# volume and survives `docker compose down` (not `down -v`).
services:
  rotord:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: rotord:latest
    ports:
      - "127.0.0.1:8080:8080"   # loopback only; put a TLS proxy in front for more
    volumes:
      - rotord-data:/var/lib/rotord
    environment:
      ROTORD_LOG_LEVEL: info
      # ROTORD_WORKERS: "4"     # default: all cores
      # ROTORD_TOKEN_FILE: /run/secrets/rotord_tokens
    # secrets: [rotord_tokens]  # one token per line; then every /v1/ call needs
    #                           # Authorization: Bearer <token> (ROTORD_TOKEN)
    restart: unless-stopped
    stop_grace_period: 30s
    read_only: true
    tmpfs:
      - /tmp

volumes:
  rotord-data:

# secrets:
#   rotord_tokens:
#     file: ./tokens
