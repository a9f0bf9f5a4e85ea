-- Version 1: uploads and projects, as in SQLite. Times are ms since the Unix epoch.
CREATE TABLE uploads (
    id TEXT PRIMARY KEY,
    kind TEXT NOT NULL,
    name TEXT NOT NULL,
    bytes BIGINT NOT NULL,
    width BIGINT, height BIGINT, frames BIGINT, family TEXT,
    created_at BIGINT NOT NULL
);
CREATE TABLE projects (
    id BIGSERIAL PRIMARY KEY,
    title TEXT NOT NULL,
    gif TEXT NOT NULL,
    font TEXT NOT NULL,
    json TEXT NOT NULL,
    created_at BIGINT NOT NULL,
    updated_at BIGINT NOT NULL
);
CREATE INDEX uploads_recent ON uploads (kind, created_at);
CREATE INDEX projects_recent ON projects (updated_at);
