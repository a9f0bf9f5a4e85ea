//! The `--database` and `--storage` URLs: parsing, where they may come from, and printing
//! them without their secrets.

use std::fmt;
use std::path::{Path, PathBuf};

/// The environment variable that holds the database URL (password and all).
pub const DATABASE_ENV: &str = "WAKEY_DATABASE_URL";
/// The environment variable that may hold the storage URL.
pub const STORAGE_ENV: &str = "WAKEY_STORAGE_URL";

/// A PostgreSQL URL, `postgres://user[:password]@host[:port]/database[?options]`.
///
/// Its `Display` and `Debug` replace the password with `***`: only [`DatabaseUrl::expose`]
/// gives it, to the database client.
#[derive(Clone, PartialEq, Eq)]
pub struct DatabaseUrl(String);

/// The part of a URL between `scheme://` and the path or query.
fn authority(rest: &str) -> &str {
    rest.split(['/', '?', '#']).next().unwrap_or("")
}

impl DatabaseUrl {
    /// Checks the form; a URL with a password is accepted here (from the environment or a
    /// file), see [`choose_database`] for the command line.
    pub fn parse(s: &str) -> Result<DatabaseUrl, String> {
        let s = s.trim();
        let Some(rest) = s.strip_prefix("postgres://").or_else(|| s.strip_prefix("postgresql://")) else {
            return Err("a database URL starts with postgres:// or postgresql:// (e.g. postgres://wakey@db.internal:5432/wakey)".into());
        };
        if authority(rest).rsplit('@').next().unwrap_or("").is_empty() {
            return Err("the database URL names no host (postgres://USER@HOST:PORT/DATABASE)".into());
        }
        if s.chars().any(char::is_control) {
            return Err("the database URL has a control character in it".into());
        }
        Ok(DatabaseUrl(s.to_string()))
    }

    /// Whether the URL carries a password (`user:password@`, or `password=` in its query).
    pub fn has_password(&self) -> bool {
        let rest = self.0.split_once("://").map_or("", |(_, r)| r);
        let auth = authority(rest);
        let user_info = auth.rsplit_once('@').map(|(u, _)| u);
        user_info.is_some_and(|u| u.contains(':')) || self.query_has_password()
    }

    fn query_has_password(&self) -> bool {
        self.0.split_once('?').is_some_and(|(_, q)| q.split('&').any(|kv| kv.starts_with("password=")))
    }

    /// The URL as it is, password included: for the database client only, never a log.
    pub fn expose(&self) -> &str {
        &self.0
    }

    /// The URL with any password replaced by `***`.
    pub fn redacted(&self) -> String {
        let (scheme, rest) = self.0.split_once("://").unwrap_or(("postgres", &self.0));
        let auth = authority(rest);
        let after = &rest[auth.len()..];
        let auth = match auth.rsplit_once('@') {
            Some((user_info, host)) => match user_info.split_once(':') {
                Some((user, _)) => format!("{user}:***@{host}"),
                None => auth.to_string(),
            },
            None => auth.to_string(),
        };
        let after = match after.split_once('?') {
            Some((path, query)) => {
                let q: Vec<String> = query
                    .split('&')
                    .map(|kv| if kv.starts_with("password=") { "password=***".to_string() } else { kv.to_string() })
                    .collect();
                format!("{path}?{}", q.join("&"))
            }
            None => after.to_string(),
        };
        format!("{scheme}://{auth}{after}")
    }
}

impl fmt::Display for DatabaseUrl {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.redacted())
    }
}

impl fmt::Debug for DatabaseUrl {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "DatabaseUrl({})", self.redacted())
    }
}

/// Where uploaded files go: `file:///DIR` or `s3://BUCKET[/PREFIX]`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum StorageUrl {
    /// A local folder (absolute).
    File(PathBuf),
    /// An S3 bucket (AWS or any S3-compatible server), with keys under `prefix`.
    S3 {
        /// The bucket.
        bucket: String,
        /// The key prefix, without leading or trailing `/`; may be empty.
        prefix: String,
    },
}

impl StorageUrl {
    /// Parses `file:///DIR` or `s3://BUCKET[/PREFIX]`. Credentials are never part of it:
    /// S3's come from `AWS_ACCESS_KEY_ID` and `AWS_SECRET_ACCESS_KEY`.
    pub fn parse(s: &str) -> Result<StorageUrl, String> {
        let s = s.trim();
        if let Some(path) = s.strip_prefix("file://") {
            if !path.starts_with('/') {
                return Err(format!("{s}: a file URL names an absolute folder: file:///srv/wakey/files"));
            }
            return Ok(StorageUrl::File(PathBuf::from(path)));
        }
        let Some(rest) = s.strip_prefix("s3://") else {
            return Err(format!("{s}: storage is s3://BUCKET/PREFIX or file:///DIR"));
        };
        let (bucket, prefix) = rest.split_once('/').unwrap_or((rest, ""));
        if bucket.contains('@') || bucket.contains(':') {
            return Err("the storage URL must not carry credentials: set AWS_ACCESS_KEY_ID and AWS_SECRET_ACCESS_KEY \
                 (and AWS_ENDPOINT_URL for a server other than AWS) in the environment"
                .into());
        }
        let bucket_ok = (3..=63).contains(&bucket.len())
            && bucket.bytes().all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-' || b == b'.');
        if !bucket_ok {
            return Err(format!(
                "{bucket:?} is not an S3 bucket name (3 to 63 of a-z, 0-9, '-' and '.'): s3://BUCKET/PREFIX"
            ));
        }
        let prefix = prefix.trim_matches('/');
        if !prefix.is_empty()
            && (prefix.contains(['?', '#']) || prefix.split('/').any(|p| p.is_empty() || p == "." || p == ".."))
        {
            return Err(format!("{prefix:?} is not a key prefix: parts separated by '/', none empty, '.' or '..'"));
        }
        Ok(StorageUrl::S3 { bucket: bucket.to_string(), prefix: prefix.to_string() })
    }
}

impl fmt::Display for StorageUrl {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StorageUrl::File(p) => write!(f, "file://{}", p.display()),
            StorageUrl::S3 { bucket, prefix } if prefix.is_empty() => write!(f, "s3://{bucket}"),
            StorageUrl::S3 { bucket, prefix } => write!(f, "s3://{bucket}/{prefix}"),
        }
    }
}

/// The database to use: `--database URL` (never with a password), else the URL in the
/// file `--database-file` names, else `WAKEY_DATABASE_URL` (`env`); `None`: SQLite.
pub fn choose_database(
    arg: Option<&str>,
    file: Option<&Path>,
    env: Option<&str>,
) -> Result<Option<DatabaseUrl>, String> {
    if let Some(a) = arg {
        if file.is_some() {
            return Err("give --database or --database-file, not both".into());
        }
        let url = DatabaseUrl::parse(a).map_err(|e| format!("--database: {e}"))?;
        if url.has_password() {
            return Err(format!(
                "--database has a password in it, and the command line is seen by every user of the machine \
                 and kept in shell history: put the URL in the {DATABASE_ENV} environment variable, or in a \
                 file named by --database-file (or set PGPASSWORD)"
            ));
        }
        return Ok(Some(url));
    }
    if let Some(f) = file {
        let text =
            std::fs::read_to_string(f).map_err(|e| format!("cannot read --database-file {}: {e}", f.display()))?;
        // Never echo the file: it holds the password.
        return DatabaseUrl::parse(&text).map(Some).map_err(|e| format!("--database-file {}: {e}", f.display()));
    }
    match env.map(str::trim).filter(|v| !v.is_empty()) {
        Some(v) => DatabaseUrl::parse(v).map(Some).map_err(|e| format!("{DATABASE_ENV}: {e}")),
        None => Ok(None),
    }
}

/// The storage to use: `--storage URL`, else `WAKEY_STORAGE_URL` (`env`); `None`: the data
/// folder's `files/`.
pub fn choose_storage(arg: Option<&str>, env: Option<&str>) -> Result<Option<StorageUrl>, String> {
    match arg {
        Some(a) => StorageUrl::parse(a).map(Some).map_err(|e| format!("--storage: {e}")),
        None => match env.map(str::trim).filter(|v| !v.is_empty()) {
            Some(v) => StorageUrl::parse(v).map(Some).map_err(|e| format!("{STORAGE_ENV}: {e}")),
            None => Ok(None),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn passwords_never_print() {
        let u = DatabaseUrl::parse("postgres://wakey:s3cr%40t@db.internal:5432/wakey?sslmode=disable").unwrap();
        assert!(u.has_password());
        for shown in [u.to_string(), format!("{u:?}"), u.redacted()] {
            assert!(!shown.contains("s3cr"), "{shown}");
            assert!(shown.contains("wakey:***@db.internal:5432/wakey?sslmode=disable"), "{shown}");
        }
        let q = DatabaseUrl::parse("postgres://wakey@db/wakey?password=hunter2&application_name=x").unwrap();
        assert!(q.has_password());
        assert!(!q.to_string().contains("hunter2"), "{q}");
        let none = DatabaseUrl::parse("postgresql://wakey@127.0.0.1:5433/wakey").unwrap();
        assert!(!none.has_password());
        assert_eq!(none.to_string(), "postgresql://wakey@127.0.0.1:5433/wakey");
    }

    #[test]
    fn a_password_on_the_command_line_is_refused_naming_the_variable() {
        let e = choose_database(Some("postgres://u:pw@h/db"), None, None).unwrap_err();
        assert!(e.contains(DATABASE_ENV) && !e.contains("pw@"), "{e}");
        let ok = choose_database(Some("postgres://u@h/db"), None, Some("postgres://x:y@z/w")).unwrap().unwrap();
        assert_eq!(ok.expose(), "postgres://u@h/db", "the flag wins over the environment");
        let env = choose_database(None, None, Some("postgres://x:y@z/w")).unwrap().unwrap();
        assert_eq!(env.expose(), "postgres://x:y@z/w", "the environment may hold a password");
        assert_eq!(choose_database(None, None, Some("  ")).unwrap(), None);
        assert!(choose_database(Some("mysql://h/db"), None, None).unwrap_err().contains("postgres://"));
    }

    #[test]
    fn the_database_file_holds_the_url_and_is_never_echoed() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("db");
        std::fs::write(&f, "postgres://u:topsecret@h/db\n").unwrap();
        let u = choose_database(None, Some(&f), None).unwrap().unwrap();
        assert_eq!(u.expose(), "postgres://u:topsecret@h/db");
        std::fs::write(&f, "topsecret-but-no-url").unwrap();
        let e = choose_database(None, Some(&f), None).unwrap_err();
        assert!(!e.contains("topsecret"), "{e}");
        assert!(choose_database(Some("postgres://u@h/db"), Some(&f), None).is_err());
        assert!(choose_database(None, Some(&dir.path().join("none")), None).unwrap_err().contains("cannot read"));
    }

    #[test]
    fn storage_urls() {
        assert_eq!(
            StorageUrl::parse("s3://wakey-test/a/b/").unwrap(),
            StorageUrl::S3 { bucket: "wakey-test".into(), prefix: "a/b".into() }
        );
        assert_eq!(StorageUrl::parse("s3://wakey").unwrap().to_string(), "s3://wakey");
        assert_eq!(StorageUrl::parse("file:///srv/w").unwrap(), StorageUrl::File("/srv/w".into()));
        assert!(StorageUrl::parse("file://rel/dir").unwrap_err().contains("absolute"));
        assert!(StorageUrl::parse("s3://KEY:SECRET@bucket/p").unwrap_err().contains("AWS_SECRET_ACCESS_KEY"));
        assert!(StorageUrl::parse("s3://b/../x").is_err(), "bucket too short and a '..' part");
        assert!(StorageUrl::parse("s3://bucket/a/../x").is_err());
        assert!(StorageUrl::parse("gs://bucket").is_err());
        assert_eq!(choose_storage(None, Some("s3://bucket/p")).unwrap().unwrap().to_string(), "s3://bucket/p");
        assert_eq!(choose_storage(None, None).unwrap(), None);
    }
}
