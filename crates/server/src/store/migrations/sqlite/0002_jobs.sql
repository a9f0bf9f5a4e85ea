-- Version 2: the job queue (crates/server/src/jobs.rs), as in PostgreSQL. A job is
-- `queued`, then `running` under a lease (`owner` until `lease_until`, ms since the Unix
-- epoch), then `done` (with its project), `failed` (with its error) or `cancelled`. A
-- running job whose lease has expired (its process died) is taken again.
CREATE TABLE jobs (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    state TEXT NOT NULL DEFAULT 'queued',
    request TEXT NOT NULL,
    progress REAL NOT NULL DEFAULT 0,
    stage TEXT,
    owner TEXT,
    lease_until INTEGER,
    attempts INTEGER NOT NULL DEFAULT 0,
    cancel INTEGER NOT NULL DEFAULT 0,
    project_id INTEGER,
    error TEXT,
    created_at INTEGER NOT NULL,
    updated_at INTEGER NOT NULL
);
CREATE INDEX jobs_open ON jobs (state, id);
