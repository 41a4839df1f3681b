# startle in a container: the same setup script as a bare Debian 12 machine, so the two cannot
# drift. Build from the repository root: docker build -f docker/Dockerfile -t startle .
FROM debian:bookworm
RUN apt-get update -qq && apt-get install -y -qq --no-install-recommends sudo make && rm -rf /var/lib/apt/lists/*
WORKDIR /opt/startle
COPY . .
RUN ./scripts/setup.sh && make build web && rm -rf /var/lib/apt/lists/*
RUN useradd --create-home --uid 10001 startle && mkdir -p /var/lib/startle && chown startle /var/lib/startle
USER startle
ENV STARTLE_HOME=/opt/startle
EXPOSE 8080
# Bind to all interfaces inside the container; publish the port to the host's loopback only
# unless the lab wants the dashboard on its network (see compose.yaml).
CMD ["build/server/startle", "serve", "--config", "config/default.json", "--bind", "0.0.0.0", \
     "--set", "server.data_dir=/var/lib/startle"]
