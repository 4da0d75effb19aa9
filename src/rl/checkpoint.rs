//! Saving and loading a learner: weights only (safetensors), or a full checkpoint from
//! which an interrupted run resumes bit-identically (same machine and build).
//!
//! A checkpoint directory holds `learner.safetensors` (parameters with Adam moments, target
//! critics, log α, replay-buffer rows) and `learner.json` (configuration, counters, Adam
//! step counts, the RNG position). Each is written through its own temporary file and
//! renamed into place ([`crate::atomic`]).

use std::borrow::Cow;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

use rand_chacha::ChaCha8Rng;
use safetensors::tensor::{Dtype, SafeTensors, View};
use serde::{Deserialize, Serialize};

use super::buffer::{PendingSteps, ReplayBuffer};
use super::error::{Result, RlError};
use super::kernels;
use super::sac::Sac;
use super::SacConfig;

pub const WEIGHTS_FORMAT: &str = "kcac-sac-weights";
pub const CHECKPOINT_FORMAT: &str = "kcac-sac-checkpoint";
pub const FORMAT_VERSION: u32 = 1;
pub const CHECKPOINT_TENSORS: &str = "learner.safetensors";
pub const CHECKPOINT_META: &str = "learner.json";

/// An f32 tensor borrowed or owned as little-endian bytes.
struct F32View<'a> {
    shape: Vec<usize>,
    bytes: Cow<'a, [u8]>,
}

impl<'a> F32View<'a> {
    fn owned(shape: Vec<usize>, data: &[f32]) -> Self {
        let bytes = data
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect::<Vec<u8>>();
        F32View {
            shape,
            bytes: Cow::Owned(bytes),
        }
    }

    fn borrowed(shape: Vec<usize>, data: &'a [f32]) -> Self {
        #[cfg(target_endian = "little")]
        {
            // SAFETY: f32 has no padding and any byte pattern is a valid u8; on a
            // little-endian machine these bytes are exactly the safetensors encoding.
            let bytes =
                unsafe { std::slice::from_raw_parts(data.as_ptr() as *const u8, data.len() * 4) };
            F32View {
                shape,
                bytes: Cow::Borrowed(bytes),
            }
        }
        #[cfg(not(target_endian = "little"))]
        {
            Self::owned(shape, data)
        }
    }
}

impl View for F32View<'_> {
    fn dtype(&self) -> Dtype {
        Dtype::F32
    }
    fn shape(&self) -> &[usize] {
        &self.shape
    }
    fn data(&self) -> Cow<'_, [u8]> {
        Cow::Borrowed(&self.bytes)
    }
    fn data_len(&self) -> usize {
        self.bytes.len()
    }
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> RlError {
    RlError::Io {
        path: path.to_path_buf(),
        what: e.to_string(),
    }
}

fn corrupt(path: &Path, what: impl Into<String>) -> RlError {
    RlError::Corrupt {
        path: path.to_path_buf(),
        what: what.into(),
    }
}

/// Write a whole file so that a crash never leaves half of it ([`crate::atomic`]).
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    crate::atomic::write(path, bytes).map_err(|e| io_err(path, e))
}

/// Stream the tensors to a temporary sibling of `path` and rename it into place.
fn save_tensors(
    path: &Path,
    tensors: Vec<(String, F32View<'_>)>,
    meta: HashMap<String, String>,
) -> Result<()> {
    crate::atomic::write_with(path, |_, tmp| {
        safetensors::tensor::serialize_to_file(tensors, Some(meta), tmp)
            .map_err(std::io::Error::other)
    })
    .map_err(|e| io_err(path, e))
}

/// A safetensors file read into memory.
struct Loaded {
    path: PathBuf,
    bytes: Vec<u8>,
}

impl Loaded {
    fn read(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| io_err(path, e))?;
        SafeTensors::deserialize(&bytes).map_err(|e| corrupt(path, e.to_string()))?;
        Ok(Loaded {
            path: path.to_path_buf(),
            bytes,
        })
    }

    fn meta(&self) -> Result<HashMap<String, String>> {
        let (_, m) = SafeTensors::read_metadata(&self.bytes)
            .map_err(|e| corrupt(&self.path, e.to_string()))?;
        Ok(m.metadata().clone().unwrap_or_default())
    }

    /// The names of every tensor in the file.
    fn names(&self) -> Result<Vec<String>> {
        let st = SafeTensors::deserialize(&self.bytes)
            .map_err(|e| corrupt(&self.path, e.to_string()))?;
        Ok(st.names().into_iter().map(|n| n.to_string()).collect())
    }

    /// The tensor `name` as f32 values, checked against `shape`.
    fn get(&self, name: &str, shape: &[usize]) -> Result<Vec<f32>> {
        let st = SafeTensors::deserialize(&self.bytes)
            .map_err(|e| corrupt(&self.path, e.to_string()))?;
        let t = st.tensor(name).map_err(|_| RlError::MissingTensor {
            path: self.path.clone(),
            name: name.to_string(),
        })?;
        if t.dtype() != Dtype::F32 {
            return Err(corrupt(
                &self.path,
                format!("tensor `{name}` is {:?}, expected F32", t.dtype()),
            ));
        }
        if t.shape() != shape {
            return Err(RlError::ShapeMismatch {
                path: self.path.clone(),
                name: name.to_string(),
                expected: shape.to_vec(),
                got: t.shape().to_vec(),
            });
        }
        Ok(t.data()
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect())
    }
}

fn check_format(loaded: &Loaded, format: &str) -> Result<HashMap<String, String>> {
    let meta = loaded.meta()?;
    match meta.get("format") {
        Some(f) if f == format => {}
        Some(f) => {
            return Err(RlError::Incompatible {
                path: loaded.path.clone(),
                what: format!("file format is `{f}`, expected `{format}`"),
            })
        }
        None => return Err(corrupt(&loaded.path, "no kcac format tag in the metadata")),
    }
    match meta.get("version").map(|v| v.parse::<u32>()) {
        Some(Ok(FORMAT_VERSION)) => Ok(meta),
        Some(Ok(v)) => Err(RlError::Incompatible {
            path: loaded.path.clone(),
            what: format!("format version {v}, this build reads {FORMAT_VERSION}"),
        }),
        _ => Err(corrupt(
            &loaded.path,
            "missing or unreadable format version",
        )),
    }
}

/// Everything in `learner.json`.
#[derive(Debug, Serialize, Deserialize)]
struct Meta {
    format: String,
    version: u32,
    obs_dim: usize,
    act_dim: usize,
    seed: u64,
    config: SacConfig,
    env_steps: u64,
    stage_steps: u64,
    updates: u64,
    ws_updates: u64,
    actor_adam_t: u64,
    critic_adam_t: u64,
    log_alpha_adam_t: u64,
    rng_seed: [u8; 32],
    rng_stream: u64,
    /// u128 as a decimal string (JSON numbers are not that wide).
    rng_word_pos: String,
    buffer_capacity: usize,
    buffer_len: usize,
    buffer_pos: usize,
    /// Steps of the episode in progress not yet stored (n-step returns; 0 without).
    #[serde(default)]
    pending_len: usize,
    /// The demonstration buffer (its capacity is `buffer_size`): rows stored, the row the
    /// next push writes, and its pending n-step steps. Absent (0) without demonstrations,
    /// so those checkpoints are written as before.
    #[serde(default, skip_serializing_if = "is_zero")]
    demo_len: usize,
    #[serde(default, skip_serializing_if = "is_zero")]
    demo_pos: usize,
    #[serde(default, skip_serializing_if = "is_zero")]
    demo_pending_len: usize,
}

fn is_zero(v: &usize) -> bool {
    *v == 0
}

/// The metadata key that marks critics with LayerNorm (absent: none, as before).
const LAYER_NORM_KEY: &str = "critic_layer_norm";

/// Tensors of a replay buffer's stored rows, named `{prefix}.obs` etc.
fn buffer_tensors<'a>(prefix: &str, b: &'a ReplayBuffer) -> Vec<(String, F32View<'a>)> {
    let (n, o, a) = (b.len, b.obs_dim, b.act_dim);
    vec![
        (
            format!("{prefix}.obs"),
            F32View::borrowed(vec![n, o], &b.obs[..n * o]),
        ),
        (
            format!("{prefix}.act"),
            F32View::borrowed(vec![n, a], &b.act[..n * a]),
        ),
        (
            format!("{prefix}.reward"),
            F32View::borrowed(vec![n], &b.reward[..n]),
        ),
        (
            format!("{prefix}.next_obs"),
            F32View::borrowed(vec![n, o], &b.next_obs[..n * o]),
        ),
        (
            format!("{prefix}.done"),
            F32View::borrowed(vec![n], &b.done[..n]),
        ),
    ]
}

/// Pending n-step steps as tensors `{prefix}.obs` etc. (none when nothing is pending).
fn pending_tensors<'a>(
    prefix: &str,
    p: &'a PendingSteps,
    o: usize,
    a: usize,
) -> Vec<(String, F32View<'a>)> {
    if p.is_empty() {
        return Vec::new();
    }
    let m = p.len();
    vec![
        (
            format!("{prefix}.obs"),
            F32View::borrowed(vec![m, o], &p.obs),
        ),
        (
            format!("{prefix}.act"),
            F32View::borrowed(vec![m, a], &p.act),
        ),
        (
            format!("{prefix}.reward"),
            F32View::borrowed(vec![m], &p.reward),
        ),
    ]
}

/// A buffer of `capacity` rows holding the `len` rows `{prefix}.*` of a checkpoint.
fn read_buffer(
    loaded: &Loaded,
    prefix: &str,
    (o, a): (usize, usize),
    capacity: usize,
    len: usize,
    pos: usize,
) -> Result<ReplayBuffer> {
    let n = len;
    let mut buf = ReplayBuffer::new(o, a, capacity);
    buf.obs[..n * o].copy_from_slice(&loaded.get(&format!("{prefix}.obs"), &[n, o])?);
    buf.act[..n * a].copy_from_slice(&loaded.get(&format!("{prefix}.act"), &[n, a])?);
    buf.reward[..n].copy_from_slice(&loaded.get(&format!("{prefix}.reward"), &[n])?);
    buf.next_obs[..n * o].copy_from_slice(&loaded.get(&format!("{prefix}.next_obs"), &[n, o])?);
    buf.done[..n].copy_from_slice(&loaded.get(&format!("{prefix}.done"), &[n])?);
    buf.len = n;
    buf.pos = pos;
    Ok(buf)
}

/// `m` pending steps `{prefix}.*` of a checkpoint.
fn read_pending(
    loaded: &Loaded,
    prefix: &str,
    (o, a): (usize, usize),
    m: usize,
) -> Result<PendingSteps> {
    let mut p = PendingSteps::default();
    if m > 0 {
        p.obs = loaded.get(&format!("{prefix}.obs"), &[m, o])?;
        p.act = loaded.get(&format!("{prefix}.act"), &[m, a])?;
        p.reward = loaded.get(&format!("{prefix}.reward"), &[m])?;
    }
    Ok(p)
}

impl Sac {
    fn weight_tensors(&self) -> Result<Vec<(String, F32View<'static>)>> {
        let mut out = Vec::new();
        for group in [&self.actor, &self.critic] {
            let vals = kernels::to_host(&group.flat_values()?)?;
            for s in &group.specs {
                out.push((
                    s.name.clone(),
                    F32View::owned(s.shape.clone(), &vals[s.offset..s.offset + s.len()]),
                ));
            }
        }
        let tgt = kernels::to_host(&self.target)?;
        for s in &self.critic.specs {
            out.push((
                format!("target.{}", s.name),
                F32View::owned(s.shape.clone(), &tgt[s.offset..s.offset + s.len()]),
            ));
        }
        let la = kernels::to_host(&self.log_alpha.flat_values()?)?;
        out.push(("log_alpha".into(), F32View::owned(vec![1], &la)));
        Ok(out)
    }

    fn dims_meta(&self, format: &str) -> HashMap<String, String> {
        let mut meta = HashMap::from([
            ("format".to_string(), format.to_string()),
            ("version".to_string(), FORMAT_VERSION.to_string()),
            ("obs_dim".to_string(), self.obs_dim.to_string()),
            ("act_dim".to_string(), self.act_dim.to_string()),
            ("hidden".to_string(), format!("{:?}", self.config.hidden)),
        ]);
        if self.config.critic_layer_norm {
            meta.insert(LAYER_NORM_KEY.to_string(), "true".to_string());
        }
        meta
    }

    /// Write actor, critics, target critics and log α to one safetensors file.
    pub fn save_weights(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        save_tensors(path, self.weight_tensors()?, self.dims_meta(WEIGHTS_FORMAT))
    }

    /// Read weights written by [`Sac::save_weights`] into this learner (same dimensions and
    /// hidden sizes). Adam state, counters and the replay buffer are left as they are.
    pub fn load_weights(&mut self, path: impl AsRef<Path>) -> Result<()> {
        let loaded = Loaded::read(path.as_ref())?;
        check_format(&loaded, WEIGHTS_FORMAT)?;
        self.load_weight_tensors(&loaded)
    }

    /// A learner holding the weights of a file written by [`Sac::save_weights`] (a stage's
    /// `weights.safetensors`), for acting: its sizes, hidden layers and critic LayerNorm come
    /// from the file's metadata, the rest of its configuration is the default.
    pub fn from_weights(path: impl AsRef<Path>, device: &candle_core::Device) -> Result<Sac> {
        let path = path.as_ref();
        let loaded = Loaded::read(path)?;
        let meta = check_format(&loaded, WEIGHTS_FORMAT)?;
        let size = |key: &str| -> Result<usize> {
            meta.get(key).and_then(|v| v.parse().ok()).ok_or_else(|| {
                corrupt(
                    path,
                    format!("missing or unreadable `{key}` in the metadata"),
                )
            })
        };
        let hidden: Vec<usize> = meta
            .get("hidden")
            .and_then(|h| serde_json::from_str(h).ok())
            .ok_or_else(|| corrupt(path, "missing or unreadable `hidden` in the metadata"))?;
        let critic_layer_norm = match meta.get(LAYER_NORM_KEY).map(|v| v.parse::<bool>()) {
            None => false,
            Some(Ok(v)) => v,
            Some(Err(_)) => {
                return Err(corrupt(
                    path,
                    format!("unreadable `{LAYER_NORM_KEY}` in the metadata"),
                ))
            }
        };
        let config = super::SacConfig {
            hidden,
            critic_layer_norm,
            ..super::SacConfig::sb3()
        };
        let mut sac = Sac::new(size("obs_dim")?, size("act_dim")?, &config, 0, device)?;
        sac.load_weight_tensors(&loaded)?;
        Ok(sac)
    }

    fn load_weight_tensors(&mut self, loaded: &Loaded) -> Result<()> {
        // Read and check everything first, so a bad file changes nothing.
        let names = loaded.names()?;
        if !self.critic_shape.hidden.is_empty() {
            let file_ln = names.iter().any(|n| n.starts_with("critic.l0.ln."));
            if file_ln != self.config.critic_layer_norm {
                let has = |b: bool| {
                    if b {
                        "have LayerNorm"
                    } else {
                        "have no LayerNorm"
                    }
                };
                return Err(RlError::Incompatible {
                    path: loaded.path.clone(),
                    what: format!(
                        "the file's critics {}, this learner's {} (critic_layer_norm = {})",
                        has(file_ln),
                        has(self.config.critic_layer_norm),
                        self.config.critic_layer_norm
                    ),
                });
            }
        }
        let mut actor = kernels::to_host(&self.actor.flat_values()?)?;
        for s in &self.actor.specs {
            actor[s.offset..s.offset + s.len()].copy_from_slice(&loaded.get(&s.name, &s.shape)?);
        }
        let mut critic = vec![0f32; self.critic.n];
        let mut target = vec![0f32; self.critic.n];
        for s in &self.critic.specs {
            critic[s.offset..s.offset + s.len()].copy_from_slice(&loaded.get(&s.name, &s.shape)?);
            target[s.offset..s.offset + s.len()]
                .copy_from_slice(&loaded.get(&format!("target.{}", s.name), &s.shape)?);
        }
        let la = loaded.get("log_alpha", &[1])?;
        // Every tensor of the file must be one the learner read (no silently dropped layer).
        let known = |n: &str| {
            n == "log_alpha"
                || self.actor.specs.iter().any(|s| s.name == n)
                || self
                    .critic
                    .specs
                    .iter()
                    .any(|s| s.name == n || n.strip_prefix("target.") == Some(s.name.as_str()))
        };
        if let Some(extra) = names.iter().find(|n| !known(n)) {
            return Err(RlError::Incompatible {
                path: loaded.path.clone(),
                what: format!("tensor `{extra}` is not part of this learner's networks"),
            });
        }
        let k = self.kernels;
        kernels::write_host(k, &self.actor.flat_values()?, |d| d.copy_from_slice(&actor))?;
        kernels::write_host(k, &self.critic.flat_values()?, |d| {
            d.copy_from_slice(&critic)
        })?;
        kernels::write_host(k, &self.target, |d| d.copy_from_slice(&target))?;
        kernels::write_host(k, &self.log_alpha.flat_values()?, |d| {
            d.copy_from_slice(&la)
        })?;
        let alpha = (la[0] as f64).exp() as f32;
        if let super::EntCoefConfig::Auto { .. } = self.config.ent_coef {
            kernels::write_host(k, &self.alpha, |d| d[0] = alpha)?;
        }
        Ok(())
    }

    /// Write the complete learner state into directory `dir` (created if needed).
    pub fn save_checkpoint(&self, dir: impl AsRef<Path>) -> Result<()> {
        let dir = dir.as_ref();
        std::fs::create_dir_all(dir).map_err(|e| io_err(dir, e))?;
        let mut tensors = Vec::new();
        for (name, g) in [
            ("actor.adam", &self.actor),
            ("critic.adam", &self.critic),
            ("log_alpha.adam", &self.log_alpha),
        ] {
            tensors.push((
                name.to_string(),
                F32View::owned(vec![3, g.n], &kernels::to_host(&g.state)?),
            ));
        }
        tensors.push((
            "target".to_string(),
            F32View::owned(vec![self.critic.n], &kernels::to_host(&self.target)?),
        ));
        tensors.push((
            "alpha".to_string(),
            F32View::owned(vec![1], &kernels::to_host(&self.alpha)?),
        ));
        let losses = [
            kernels::to_host(&self.ws.critic_loss)?[0],
            kernels::to_host(&self.ws.actor_loss)?[0],
            kernels::to_host(&self.ws.alpha_grad)?[0],
            kernels::to_host(&self.ws.alpha_grad)?[1],
        ];
        tensors.push(("last_losses".to_string(), F32View::owned(vec![4], &losses)));
        // The behaviour-cloning term only where there is one: without, the file is as before.
        if self.config.demo_bc > 0.0 {
            tensors.push((
                "last_bc_loss".to_string(),
                F32View::owned(vec![1], &kernels::to_host(&self.ws.bc_loss)?),
            ));
        }
        let b = &self.buffer;
        let (o, a) = (self.obs_dim, self.act_dim);
        tensors.extend(buffer_tensors("buffer", b));
        let p = &self.pending;
        tensors.extend(pending_tensors("pending", p, o, a));
        // Demonstrations only when there are some: without, the file is as before.
        if !self.demo.is_empty() {
            tensors.extend(buffer_tensors("demo", &self.demo));
        }
        tensors.extend(pending_tensors("demo_pending", &self.demo_pending, o, a));
        save_tensors(
            &dir.join(CHECKPOINT_TENSORS),
            tensors,
            self.dims_meta(CHECKPOINT_FORMAT),
        )?;

        let meta = Meta {
            format: CHECKPOINT_FORMAT.into(),
            version: FORMAT_VERSION,
            obs_dim: self.obs_dim,
            act_dim: self.act_dim,
            seed: self.seed,
            config: self.config.clone(),
            env_steps: self.env_steps,
            stage_steps: self.stage_steps,
            updates: self.updates,
            ws_updates: self.ws.updates,
            actor_adam_t: self.actor.adam_t,
            critic_adam_t: self.critic.adam_t,
            log_alpha_adam_t: self.log_alpha.adam_t,
            rng_seed: self.rng.get_seed(),
            rng_stream: self.rng.get_stream(),
            rng_word_pos: self.rng.get_word_pos().to_string(),
            buffer_capacity: b.capacity,
            buffer_len: b.len,
            buffer_pos: b.pos,
            pending_len: p.len(),
            demo_len: self.demo.len,
            demo_pos: self.demo.pos,
            demo_pending_len: self.demo_pending.len(),
        };
        let json = serde_json::to_vec_pretty(&meta).map_err(|e| io_err(dir, e))?;
        write_atomic(&dir.join(CHECKPOINT_META), &json)
    }

    /// A learner restored from a checkpoint directory on `device`.
    pub fn from_checkpoint(dir: impl AsRef<Path>, device: &candle_core::Device) -> Result<Sac> {
        let meta = read_meta(dir.as_ref())?;
        let mut sac = Sac::new(meta.obs_dim, meta.act_dim, &meta.config, meta.seed, device)?;
        sac.load_checkpoint(dir)?;
        Ok(sac)
    }

    /// Restore the complete state saved by [`Sac::save_checkpoint`] (configuration included);
    /// the observation and action sizes must match. On error nothing is changed.
    pub fn load_checkpoint(&mut self, dir: impl AsRef<Path>) -> Result<()> {
        let dir = dir.as_ref();
        let meta = read_meta(dir)?;
        let meta_path = dir.join(CHECKPOINT_META);
        if (meta.obs_dim, meta.act_dim) != (self.obs_dim, self.act_dim) {
            return Err(RlError::Incompatible {
                path: meta_path,
                what: format!(
                    "observation/action sizes {}/{}, this learner has {}/{}",
                    meta.obs_dim, meta.act_dim, self.obs_dim, self.act_dim
                ),
            });
        }
        super::sac::validate_config(&meta.config)
            .map_err(|e| corrupt(&meta_path, e.to_string()))?;
        let word_pos: u128 = meta
            .rng_word_pos
            .parse()
            .map_err(|_| corrupt(&meta_path, "unreadable RNG position"))?;
        if meta.buffer_len > meta.buffer_capacity
            || meta.buffer_pos >= meta.buffer_capacity.max(1)
            || meta.buffer_capacity != meta.config.buffer_size
        {
            return Err(corrupt(&meta_path, "inconsistent replay-buffer counters"));
        }
        if meta.demo_len > meta.config.buffer_size
            || meta.demo_pos >= meta.config.buffer_size.max(1)
            || meta.demo_pending_len > meta.config.n_step
            || meta.pending_len > meta.config.n_step
        {
            return Err(corrupt(
                &meta_path,
                "inconsistent demonstration-buffer counters",
            ));
        }
        let loaded = Loaded::read(&dir.join(CHECKPOINT_TENSORS))?;
        check_format(&loaded, CHECKPOINT_FORMAT)?;

        // A learner shaped like the checkpoint, filled from the files, then swapped in.
        let mut fresh = Sac::new(
            self.obs_dim,
            self.act_dim,
            &meta.config,
            meta.seed,
            &self.device,
        )?;
        fresh.kernels = self.kernels;
        let k = fresh.kernels;
        for (name, g) in [
            ("actor.adam", &mut fresh.actor),
            ("critic.adam", &mut fresh.critic),
            ("log_alpha.adam", &mut fresh.log_alpha),
        ] {
            let v = loaded.get(name, &[3, g.n])?;
            kernels::write_host(k, &g.state, |d| d.copy_from_slice(&v))?;
        }
        fresh.actor.adam_t = meta.actor_adam_t;
        fresh.critic.adam_t = meta.critic_adam_t;
        fresh.log_alpha.adam_t = meta.log_alpha_adam_t;
        let t = loaded.get("target", &[fresh.critic.n])?;
        kernels::write_host(k, &fresh.target, |d| d.copy_from_slice(&t))?;
        let al = loaded.get("alpha", &[1])?;
        kernels::write_host(k, &fresh.alpha, |d| d.copy_from_slice(&al))?;
        let losses = loaded.get("last_losses", &[4])?;
        kernels::write_host(k, &fresh.ws.critic_loss, |d| d[0] = losses[0])?;
        kernels::write_host(k, &fresh.ws.actor_loss, |d| d[0] = losses[1])?;
        kernels::write_host(k, &fresh.ws.alpha_grad, |d| {
            d.copy_from_slice(&losses[2..4])
        })?;
        if meta.config.demo_bc > 0.0 {
            let bc = loaded.get("last_bc_loss", &[1])?;
            kernels::write_host(k, &fresh.ws.bc_loss, |d| d.copy_from_slice(&bc))?;
        }
        fresh.ws.updates = meta.ws_updates;

        let dims = (self.obs_dim, self.act_dim);
        fresh.buffer = read_buffer(
            &loaded,
            "buffer",
            dims,
            meta.buffer_capacity,
            meta.buffer_len,
            meta.buffer_pos,
        )?;
        fresh.pending = read_pending(&loaded, "pending", dims, meta.pending_len)?;
        if meta.demo_len > 0 {
            fresh.demo = read_buffer(
                &loaded,
                "demo",
                dims,
                meta.config.buffer_size,
                meta.demo_len,
                meta.demo_pos,
            )?;
        }
        fresh.demo_pending = read_pending(&loaded, "demo_pending", dims, meta.demo_pending_len)?;

        let mut rng = <ChaCha8Rng as rand::SeedableRng>::from_seed(meta.rng_seed);
        rng.set_stream(meta.rng_stream);
        rng.set_word_pos(word_pos);
        fresh.rng = rng;
        fresh.env_steps = meta.env_steps;
        fresh.stage_steps = meta.stage_steps;
        fresh.updates = meta.updates;
        *self = fresh;
        Ok(())
    }
}

fn read_meta(dir: &Path) -> Result<Meta> {
    let path = dir.join(CHECKPOINT_META);
    let text = std::fs::read(&path).map_err(|e| io_err(&path, e))?;
    let meta: Meta = serde_json::from_slice(&text).map_err(|e| corrupt(&path, e.to_string()))?;
    if meta.format != CHECKPOINT_FORMAT {
        return Err(RlError::Incompatible {
            path,
            what: format!("format `{}`, expected `{CHECKPOINT_FORMAT}`", meta.format),
        });
    }
    if meta.version != FORMAT_VERSION {
        return Err(RlError::Incompatible {
            path,
            what: format!(
                "format version {}, this build reads {FORMAT_VERSION}",
                meta.version
            ),
        });
    }
    Ok(meta)
}
