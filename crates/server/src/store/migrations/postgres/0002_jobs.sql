-- Version 2: the job queue (crates/server/src/jobs.rs). A job is `queued`, then `running`
-- under a lease (`owner` until `lease_until`, ms since the Unix epoch on the database's
-- clock), then `done` (with its project), `failed` (with its error) or `cancelled`.
-- A running job whose lease has expired is taken again by any server.
CREATE TABLE jobs (
    id BIGSERIAL PRIMARY KEY,
    state TEXT NOT NULL DEFAULT 'queued',
    request TEXT NOT NULL,
    progress DOUBLE PRECISION NOT NULL DEFAULT 0,
    stage TEXT,
    owner TEXT,
    lease_until BIGINT,
    attempts BIGINT NOT NULL DEFAULT 0,
    cancel BOOLEAN NOT NULL DEFAULT FALSE,
    project_id BIGINT,
    error TEXT,
    created_at BIGINT NOT NULL,
    updated_at BIGINT NOT NULL
);
-- What a worker looks for: queued jobs, and running ones whose lease may have expired.
CREATE INDEX jobs_open ON jobs (state, id) WHERE state IN ('queued', 'running');
