-- Version 1: uploads and projects. IF NOT EXISTS, so that a database made before versioned
-- migrations (same tables, no schema_version) is taken over as it is.
CREATE TABLE IF NOT EXISTS uploads (
    id TEXT PRIMARY KEY,
    kind TEXT NOT NULL,
    name TEXT NOT NULL,
    bytes INTEGER NOT NULL,
    width INTEGER, height INTEGER, frames INTEGER, family TEXT,
    created_at INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS projects (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    title TEXT NOT NULL,
    gif TEXT NOT NULL,
    font TEXT NOT NULL,
    json TEXT NOT NULL,
    created_at INTEGER NOT NULL,
    updated_at INTEGER NOT NULL
);
CREATE INDEX IF NOT EXISTS uploads_recent ON uploads (kind, created_at);
CREATE INDEX IF NOT EXISTS projects_recent ON projects (updated_at);
