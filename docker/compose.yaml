# docker compose -f docker/compose.yaml up --build   → dashboard on http://127.0.0.1:8080
services:
  startle:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    ports:
      - "127.0.0.1:8080:8080"
    volumes:
      - startle-data:/var/lib/startle
    environment:
      # Set to fix the operator token; otherwise one is generated into the data volume.
      STARTLE_TOKEN: ${STARTLE_TOKEN:-}
    restart: unless-stopped
volumes:
  startle-data:
