# Three `wakey serve` replicas behind a proxy, on one PostgreSQL and one S3-compatible store
# (MinIO here; any S3 store works). docs/scale.md says what of this is tested: the replicas'
# behaviour on a shared PostgreSQL and S3 is; this file itself is not run by any test.
#
#   cd deploy
#   printf 'POSTGRES_PASSWORD=%s\nMINIO_ROOT_PASSWORD=%s\n' "$(openssl rand -hex 16)" "$(openssl rand -hex 16)" > .env
#   docker compose up --build        # then http://localhost:8080/
#
# Credentials come from .env through the environment, never from a command line.
name: wakey

x-wakey: &wakey
  build: ..
  image: wakey
  command:
    - serve
    - --host=0.0.0.0
    - --port=8080
    - --storage=s3://wakey/uploads
    - --workers=2
    - --job-lease=30
    # The name clients use to reach the proxy, besides localhost (DNS-rebinding check):
    # - --allow-host=wakey.example.org
  environment:
    WAKEY_DATABASE_URL: postgres://wakey:${POSTGRES_PASSWORD:?set it in .env}@db:5432/wakey
    AWS_ENDPOINT_URL: http://s3:9000
    AWS_ACCESS_KEY_ID: wakey
    AWS_SECRET_ACCESS_KEY: ${MINIO_ROOT_PASSWORD:?set it in .env}
    AWS_REGION: us-east-1
  depends_on:
    db: { condition: service_healthy }
    bucket: { condition: service_completed_successfully }
  healthcheck:
    # Readiness: 200 when the database and the store answer (docs/scale.md).
    test: ["CMD", "bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/8080 && printf 'GET /api/health HTTP/1.0\\r\\nHost: localhost\\r\\n\\r\\n' >&3 && head -1 <&3 | grep -q ' 200 '"]
    interval: 5s
    timeout: 6s
    retries: 3
  restart: unless-stopped

services:
  db:
    image: postgres:15
    environment:
      POSTGRES_USER: wakey
      POSTGRES_DB: wakey
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:?set it in .env}
    volumes: [db:/var/lib/postgresql/data]
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "wakey", "-d", "wakey"]
      interval: 2s
      retries: 30

  s3:
    image: minio/minio
    command: server /data
    environment:
      MINIO_ROOT_USER: wakey
      MINIO_ROOT_PASSWORD: ${MINIO_ROOT_PASSWORD:?set it in .env}
    volumes: [s3:/data]

  # Makes the bucket once, then exits.
  bucket:
    image: minio/mc
    depends_on: [s3]
    environment:
      MINIO_ROOT_PASSWORD: ${MINIO_ROOT_PASSWORD:?set it in .env}
    entrypoint: ["sh", "-c", "until mc alias set s3 http://s3:9000 wakey \"$$MINIO_ROOT_PASSWORD\"; do sleep 1; done && mc mb --ignore-existing s3/wakey"]

  wakey1: *wakey
  wakey2: *wakey
  wakey3: *wakey

  proxy:
    image: nginx:1.27
    ports: ["8080:8080"]
    volumes: ["./nginx.conf:/etc/nginx/conf.d/default.conf:ro"]
    depends_on: [wakey1, wakey2, wakey3]

volumes:
  db:
  s3:
