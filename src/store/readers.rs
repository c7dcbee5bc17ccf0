//! Read-only connections beside the one writer. SQLite in WAL mode lets readers see the last
//! committed state while the writer writes, so reads (job pages, results, key lookups) neither
//! wait for a fit being stored nor for each other. Each reader is opened read-only
//! (`SQLITE_OPEN_READ_ONLY`), so a bug cannot make it a second writer.

use std::ops::{Deref, DerefMut};
use std::path::{Path, PathBuf};
use std::sync::{Condvar, Mutex, MutexGuard};

use rusqlite::{Connection, OpenFlags};

use super::StoreError;

/// Most read connections: twice the machine's two cores, so reads on the blocking pool rarely
/// wait for one, and few enough that idle ones cost nothing worth counting (one file handle and
/// a page cache each).
pub const MAX_READERS: usize = 4;

/// A pool of up to [`MAX_READERS`] read-only connections, opened on demand.
pub(crate) struct Readers {
    /// The database file (`None`: an in-memory database, which only the writer sees).
    path: Option<PathBuf>,
    state: Mutex<PoolState>,
    returned: Condvar,
}

struct PoolState {
    idle: Vec<Connection>,
    opened: usize,
}

impl Readers {
    /// Readers of the database at `path`; none for `:memory:`.
    pub(crate) fn new(path: &Path) -> Self {
        let memory = path.as_os_str() == ":memory:" || path.as_os_str().is_empty();
        Self {
            path: (!memory).then(|| path.to_path_buf()),
            state: Mutex::new(PoolState {
                idle: Vec::new(),
                opened: 0,
            }),
            returned: Condvar::new(),
        }
    }

    /// Whether the database has readers (a file) rather than only its writer (in memory).
    pub(crate) fn enabled(&self) -> bool {
        self.path.is_some()
    }

    fn lock(&self) -> MutexGuard<'_, PoolState> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// An idle reader, a newly opened one, or the next one returned.
    pub(crate) fn get(&self) -> Result<Reader<'_>, StoreError> {
        let path = self.path.as_deref().expect("readers of a file database");
        let mut st = self.lock();
        loop {
            if let Some(conn) = st.idle.pop() {
                return Ok(Reader {
                    conn: Some(conn),
                    pool: self,
                });
            }
            if st.opened < MAX_READERS {
                st.opened += 1;
                drop(st);
                return match open_reader(path) {
                    Ok(conn) => Ok(Reader {
                        conn: Some(conn),
                        pool: self,
                    }),
                    Err(e) => {
                        self.lock().opened -= 1;
                        self.returned.notify_one();
                        Err(e)
                    }
                };
            }
            st = self.returned.wait(st).unwrap_or_else(|e| e.into_inner());
        }
    }
}

fn open_reader(path: &Path) -> Result<Connection, StoreError> {
    let conn = Connection::open_with_flags(
        path,
        OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX,
    )?;
    conn.busy_timeout(std::time::Duration::from_secs(10))?;
    Ok(conn)
}

/// A read-only connection borrowed from the pool; returned when dropped.
pub(crate) struct Reader<'a> {
    conn: Option<Connection>,
    pool: &'a Readers,
}

impl Deref for Reader<'_> {
    type Target = Connection;
    fn deref(&self) -> &Connection {
        self.conn.as_ref().expect("held until dropped")
    }
}

impl DerefMut for Reader<'_> {
    fn deref_mut(&mut self) -> &mut Connection {
        self.conn.as_mut().expect("held until dropped")
    }
}

impl Drop for Reader<'_> {
    fn drop(&mut self) {
        if let Some(conn) = self.conn.take() {
            // A reader left inside a transaction (a panic mid-read) would pin an old snapshot
            // and keep the WAL from being checkpointed: close it instead of reusing it.
            let mut st = self.pool.lock();
            if conn.is_autocommit() {
                st.idle.push(conn);
            } else {
                st.opened -= 1;
            }
            drop(st);
            self.pool.returned.notify_one();
        }
    }
}

#[cfg(test)]
mod tests {
    use std::sync::mpsc;
    use std::time::Duration;

    use super::super::*;

    fn db_with_a_job(dir: &tempfile::TempDir) -> (Db, i64) {
        let db = Db::open(&dir.path().join("r.db")).unwrap();
        let req = serde_json::json!({});
        let (job, _) = db
            .create_job(&NewJob {
                team_id: None,
                model: "m",
                request: &req,
                seed: 1,
                samples_total: 1,
                idempotency: None,
                max_unfinished: None,
                plan: None,
                measurements: None,
            })
            .unwrap();
        (db, job.id)
    }

    #[test]
    fn a_reader_sees_the_last_commit_while_a_write_is_open_and_cannot_write() {
        let dir = tempfile::tempdir().unwrap();
        let (db, id) = db_with_a_job(&dir);
        let w = db.lock();
        w.execute_batch(&format!(
            "BEGIN IMMEDIATE; UPDATE jobs SET status = 'failed' WHERE id = {id};"
        ))
        .unwrap();
        // The writer holds its lock and an open transaction: a read neither waits nor sees it.
        let seen = std::thread::scope(|s| s.spawn(|| db.job(id)).join().unwrap()).unwrap();
        assert_eq!(seen.status, JobStatus::Queued);
        w.execute_batch("COMMIT").unwrap();
        drop(w);
        assert_eq!(db.job(id).unwrap().status, JobStatus::Failed);
        let r = db.read().unwrap();
        let e = r.execute("DELETE FROM jobs", []).unwrap_err();
        assert_eq!(e.sqlite_error_code(), Some(rusqlite::ErrorCode::ReadOnly));
    }

    #[test]
    fn at_most_max_readers_are_lent_and_the_next_waits_for_one_back() {
        let dir = tempfile::tempdir().unwrap();
        let (db, id) = db_with_a_job(&dir);
        let mut held: Vec<_> = (0..MAX_READERS).map(|_| db.read().unwrap()).collect();
        std::thread::scope(|s| {
            let (tx, rx) = mpsc::channel();
            let db = &db;
            s.spawn(move || tx.send(db.job(id).map(|j| j.id)).unwrap());
            assert!(
                rx.recv_timeout(Duration::from_millis(200)).is_err(),
                "waits"
            );
            held.pop();
            let got = rx.recv_timeout(Duration::from_secs(10)).expect("served");
            assert_eq!(got.unwrap(), id);
        });
    }
}
