# PostgreSQL from Debian's packages, for the compose profile 'postgres' where no image
# registry is reachable (docker.io/library/postgres:16-bookworm is the default image; this
# one reads the same variables and keeps its data in the same place, so either works):
#   podman build -f deploy/postgres/Dockerfile --build-arg BASE=localhost/pam-base:3.12 \
#       -t localhost/pam-postgres deploy/postgres
#   PAM_PG_IMAGE=localhost/pam-postgres docker compose --profile postgres up
# BASE: any Debian image (deploy/make_base.sh makes one from Debian's packages).
ARG BASE=debian:bookworm-slim
FROM ${BASE}
# As deploy/Dockerfile's: deploy/compose_smoke.py removes the untagged images it left.
LABEL org.pam.project=pam
RUN apt-get update \
    && apt-get install -y --no-install-recommends postgresql \
    && rm -rf /var/lib/apt/lists/* \
    && mkdir -p /var/lib/postgresql/data /var/run/postgresql \
    && chown -R postgres:postgres /var/lib/postgresql /var/run/postgresql \
    && chmod 700 /var/lib/postgresql/data
COPY entrypoint.sh /usr/local/bin/pam-postgres
ENV PGDATA=/var/lib/postgresql/data
USER postgres
EXPOSE 5432
STOPSIGNAL SIGINT
ENTRYPOINT ["/usr/local/bin/pam-postgres"]
