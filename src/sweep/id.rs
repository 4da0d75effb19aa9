//! Job ids: a short hash of what a job runs, so that the same job always has the same id
//! and the same directory, whatever else changed in the sweep.
//!
//! The hash covers the job's plan JSON and its seed, less what does not change what runs:
//! `source` (the root file's hash covers the whole file, the sweep block included, so it
//! would tie every job to every axis value), doc comments, and the source positions in
//! provenance (moving a declaration is not a new experiment). Everything else — reward
//! programs, stage lengths, parameters, transitions, transfer, the provenance's rule arms
//! and similarities — is in.

use crate::plan::{Origin, Plan, Source};
use sha2::{Digest, Sha256};
use std::fmt;

/// Hex digits kept: 48 bits, ample for grids of thousands of jobs.
pub const JOB_ID_HEX_LEN: usize = 12;

#[derive(
    Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(transparent)]
pub struct JobId(pub String);

impl fmt::Display for JobId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl JobId {
    /// Is this the shape of a job id (lowercase hex of the right length)?
    pub fn is_well_formed(text: &str) -> bool {
        text.len() == JOB_ID_HEX_LEN
            && text
                .bytes()
                .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
    }
}

/// The plan as hashed: `source`, docs and provenance positions cleared.
pub fn identity_view(plan: &Plan) -> Plan {
    let mut p = plan.clone();
    p.source = Source {
        file: String::new(),
        sha256: String::new(),
    };
    p.doc = None;
    for c in &mut p.components {
        c.doc = None;
    }
    for t in &mut p.tasks {
        t.doc = None;
    }
    for stage in &mut p.stages {
        for prov in &mut stage.provenance {
            match &mut prov.origin {
                Origin::Explicit { line, file } => {
                    *line = 0;
                    *file = None;
                }
                Origin::Derived {
                    line, file, doc, ..
                } => {
                    *line = 0;
                    *file = None;
                    *doc = None;
                }
                Origin::Default { line, file } => {
                    *line = None;
                    *file = None;
                }
            }
        }
    }
    p
}

/// The id of running `plan` with `seed`.
pub fn job_id(plan: &Plan, seed: u64) -> JobId {
    let json = serde_json::to_string(&identity_view(plan)).expect("a plan always serialises");
    let mut h = Sha256::new();
    h.update(json.as_bytes());
    h.update(b"\nseed=");
    h.update(seed.to_string().as_bytes());
    let digest = h.finalize();
    JobId(hex::encode(digest)[..JOB_ID_HEX_LEN].to_string())
}
