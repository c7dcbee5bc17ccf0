//! The served bytes of done jobs' stored results, with their entity tags, kept while the store's
//! write generation is unchanged.
//!
//! Results are written only by this process (its one writer), and every release of the writer
//! raises the generation (`Db::write_generation`), so an entry read at generation g is exactly
//! what the database holds while the generation is still g. Any write at all, to any job,
//! empties the cache in effect: this is for reads while nothing is being written (a finished
//! study being looked at), not a general cache. Only done jobs are kept, since only their
//! results are served unconditionally; the caller's team is checked on every hit.

use std::collections::HashMap;
use std::sync::Mutex;

use axum::body::Bytes;
use axum::http::HeaderValue;

use crate::store::ResultPart;

/// Most entries; beyond it the cache starts again empty (the largest body, a front, is about
/// 45 KB, so this stays below 3 MB).
pub const MAX_ENTRIES: usize = 64;

/// One served body.
#[derive(Debug, Clone)]
pub struct Cached {
    /// Write generation read before the body was read.
    pub generation: u64,
    /// The owning team of the job.
    pub team_id: Option<i64>,
    /// The JSON body as served.
    pub body: Bytes,
    /// Its entity tag.
    pub etag: HeaderValue,
}

/// Served bodies by (job, part).
#[derive(Debug, Default)]
pub struct ResultCache {
    entries: Mutex<HashMap<(i64, ResultPart), Cached>>,
}

impl ResultCache {
    /// The entry, if it was read at `generation`.
    pub fn get(&self, job_id: i64, part: ResultPart, generation: u64) -> Option<Cached> {
        let map = self.entries.lock().unwrap_or_else(|e| e.into_inner());
        map.get(&(job_id, part))
            .filter(|c| c.generation == generation)
            .cloned()
    }

    /// Keeps an entry (emptying the cache first when it is full).
    pub fn put(&self, job_id: i64, part: ResultPart, entry: Cached) {
        let mut map = self.entries.lock().unwrap_or_else(|e| e.into_inner());
        if map.len() >= MAX_ENTRIES && !map.contains_key(&(job_id, part)) {
            map.clear();
        }
        map.insert((job_id, part), entry);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(generation: u64) -> Cached {
        Cached {
            generation,
            team_id: None,
            body: Bytes::from_static(b"{}"),
            etag: HeaderValue::from_static("W/\"x\""),
        }
    }

    #[test]
    fn an_entry_is_served_only_at_the_generation_it_was_read_and_the_size_is_bounded() {
        let c = ResultCache::default();
        c.put(1, ResultPart::Front, entry(5));
        assert!(c.get(1, ResultPart::Front, 5).is_some());
        assert!(c.get(1, ResultPart::Front, 6).is_none(), "written since");
        assert!(c.get(1, ResultPart::Surrogates, 5).is_none());
        for id in 0..(MAX_ENTRIES as i64 + 5) {
            c.put(100 + id, ResultPart::Front, entry(5));
        }
        assert!(c.entries.lock().unwrap().len() <= MAX_ENTRIES);
    }
}
