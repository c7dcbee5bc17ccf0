# docker compose -f docker/compose.yaml up --build
services:
  sprung:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    ports:
      - "127.0.0.1:8080:8080"
    environment:
      SPRUNG_WORKERS: "2"
      RUST_LOG: "sprung=info,tower_http=info"
    volumes:
      - sprung-data:/data
    stop_grace_period: 30s
    restart: unless-stopped

volumes:
  sprung-data:
