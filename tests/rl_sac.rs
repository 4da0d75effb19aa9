//! The SAC learner's public contract: shapes, log-probabilities, Polyak math, weights and
//! checkpoints, stage switches, and that it learns a small control problem.

use candle_core::{Device, Tensor};
use kcac::env::{Env, EnvError, Step};
use kcac::rl::kernels::{self, Kernels};
use kcac::rl::pendulum::Pendulum;
use kcac::rl::{ActMode, EntCoefConfig, RlError, Sac, SacConfig, Transfer};

fn small_config() -> SacConfig {
    SacConfig {
        learning_rate: 3e-3,
        batch_size: 32,
        buffer_size: 5_000,
        learning_starts: 50,
        hidden: vec![32, 32],
        ..SacConfig::default()
    }
}

/// A point on a line: observation (position, target − position), action = velocity,
/// reward = −|target − position|, 20-step episodes with a random start and target.
struct PointReach {
    x: f32,
    target: f32,
    t: usize,
    rng: u64,
}

impl PointReach {
    fn new() -> Self {
        PointReach {
            x: 0.0,
            target: 0.0,
            t: 0,
            rng: 1,
        }
    }
    fn uniform(&mut self) -> f32 {
        // xorshift: a private stream, independent of the learner's RNG.
        self.rng ^= self.rng << 13;
        self.rng ^= self.rng >> 7;
        self.rng ^= self.rng << 17;
        (self.rng >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
    }
    fn obs(&self, obs: &mut [f32]) {
        obs[0] = self.x;
        obs[1] = self.target - self.x;
    }
}

impl Env for PointReach {
    fn observation_dim(&self) -> usize {
        2
    }
    fn action_dim(&self) -> usize {
        1
    }
    fn reset(&mut self, seed: u64, obs: &mut [f32]) -> Result<(), EnvError> {
        self.rng = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        self.x = self.uniform();
        self.target = self.uniform();
        self.t = 0;
        self.obs(obs);
        Ok(())
    }
    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<Step, EnvError> {
        self.x = (self.x + 0.2 * action[0]).clamp(-1.5, 1.5);
        self.t += 1;
        self.obs(obs);
        Ok(Step {
            reward: -(self.target - self.x).abs() as f64,
            terminated: false,
            truncated: self.t >= 20,
        })
    }
}

/// Run `steps` environment steps of exploration + learning.
fn train(sac: &mut Sac, env: &mut dyn Env, steps: usize, episode_seed: &mut u64) {
    let (o, a) = (env.observation_dim(), env.action_dim());
    let mut obs = vec![0f32; o];
    let mut next = vec![0f32; o];
    let mut act = vec![0f32; a];
    env.reset(*episode_seed, &mut obs).unwrap();
    for _ in 0..steps {
        sac.act(&obs, ActMode::Explore, &mut act).unwrap();
        let st = env.step(&act, &mut next).unwrap();
        sac.observe(
            &obs,
            &act,
            st.reward as f32,
            &next,
            st.terminated,
            st.truncated,
        )
        .unwrap();
        if st.terminated || st.truncated {
            *episode_seed += 1;
            env.reset(*episode_seed, &mut obs).unwrap();
        } else {
            obs.copy_from_slice(&next);
        }
    }
}

fn evaluate(sac: &mut Sac, env: &mut dyn Env, episodes: u64) -> f64 {
    let (o, a) = (env.observation_dim(), env.action_dim());
    let mut obs = vec![0f32; o];
    let mut next = vec![0f32; o];
    let mut act = vec![0f32; a];
    let mut total = 0.0;
    for e in 0..episodes {
        env.reset(10_000 + e, &mut obs).unwrap();
        loop {
            sac.act(&obs, ActMode::Deterministic, &mut act).unwrap();
            let st = env.step(&act, &mut next).unwrap();
            total += st.reward;
            obs.copy_from_slice(&next);
            if st.terminated || st.truncated {
                break;
            }
        }
    }
    total / episodes as f64
}

#[test]
fn actions_have_the_right_shape_and_range() {
    let mut sac = Sac::new(5, 3, &small_config(), 0, &Device::Cpu).unwrap();
    let obs = [0.1, -0.2, 0.3, 0.0, 1.0];
    let mut act = [0f32; 3];
    for mode in [ActMode::Explore, ActMode::Deterministic] {
        sac.act(&obs, mode, &mut act).unwrap();
        assert!(act.iter().all(|a| (-1.0..=1.0).contains(a)), "{act:?}");
    }
    // after learning_starts the explore action is a policy sample, still in range
    for _ in 0..60 {
        sac.observe(&obs, &act, 0.0, &obs, false, false).unwrap();
    }
    sac.act(&obs, ActMode::Explore, &mut act).unwrap();
    assert!(act.iter().all(|a| (-1.0..=1.0).contains(a)));
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let mut sac = Sac::new(4, 2, &small_config(), 0, &Device::Cpu).unwrap();
    let mut act = [0f32; 2];
    assert!(matches!(
        sac.act(&[0.0; 3], ActMode::Explore, &mut act),
        Err(RlError::Length {
            what: "observation",
            expected: 4,
            got: 3
        })
    ));
    assert!(matches!(
        sac.act(&[0.0; 4], ActMode::Explore, &mut [0f32; 3]),
        Err(RlError::Length { .. })
    ));
    assert!(matches!(
        sac.observe(
            &[0.0, f32::NAN, 0.0, 0.0],
            &act,
            0.0,
            &[0.0; 4],
            false,
            false
        ),
        Err(RlError::NonFinite {
            what: "observation",
            index: 1
        })
    ));
    assert!(matches!(
        sac.observe(&[0.0; 4], &act, f32::INFINITY, &[0.0; 4], false, false),
        Err(RlError::NonFinite { .. })
    ));
    let bad = SacConfig {
        batch_size: 0,
        ..small_config()
    };
    assert!(matches!(
        Sac::new(4, 2, &bad, 0, &Device::Cpu),
        Err(RlError::InvalidConfig { .. })
    ));
    let bad = SacConfig {
        learning_rate: -1.0,
        ..small_config()
    };
    assert!(matches!(
        Sac::new(4, 2, &bad, 0, &Device::Cpu),
        Err(RlError::InvalidConfig { .. })
    ));
    let bad = SacConfig {
        hidden: vec![16, 0],
        ..small_config()
    };
    assert!(matches!(
        Sac::new(4, 2, &bad, 0, &Device::Cpu),
        Err(RlError::InvalidConfig { .. })
    ));
}

/// log π of a tanh-squashed Gaussian in f64: log N(u; μ, σ) − log(1 − tanh²u), the last
/// term written as log sech²u = −2 log cosh u (1 − a² itself cancels badly near |a| = 1).
fn logp_reference(mu: f64, log_std: f64, eps: f64) -> (f64, f64) {
    let ls = log_std.clamp(-20.0, 2.0);
    let u = mu + ls.exp() * eps;
    let a = u.tanh();
    let z = (u - mu) / ls.exp();
    let gauss = -0.5 * z * z - ls - 0.5 * (2.0 * std::f64::consts::PI).ln();
    (a, gauss + 2.0 * u.cosh().ln())
}

#[test]
fn squashed_gaussian_log_probabilities_match_hand_computed_values() {
    // rows: (mu0, mu1, ls0, ls1), noise (e0, e1)
    let head = [
        0.3f32, -0.7, -0.5, 0.2, 1.2, 0.0, 3.0, -25.0, -0.1, 0.4, -1.0, 1.0,
    ];
    let eps = [0.5f32, -1.5, 2.0, 0.3, 0.0, -0.8];
    for mode in [Kernels::Fused, Kernels::Composite] {
        let h = Tensor::from_slice(&head, (3, 4), &Device::Cpu).unwrap();
        let e = Tensor::from_slice(&eps, (3, 2), &Device::Cpu).unwrap();
        let dst = Tensor::zeros((3, 3), candle_core::DType::F32, &Device::Cpu).unwrap();
        kernels::squash_fwd(mode, &dst, &h, &e).unwrap();
        let got = dst.to_vec2::<f32>().unwrap();
        for r in 0..3 {
            let mut lp = 0.0;
            for j in 0..2 {
                let (a, l) = logp_reference(
                    head[r * 4 + j] as f64,
                    head[r * 4 + 2 + j] as f64,
                    eps[r * 2 + j] as f64,
                );
                assert!(
                    (got[r][j] as f64 - a).abs() < 1e-6,
                    "{mode:?} row {r} action {j}"
                );
                lp += l;
            }
            assert!(
                (got[r][2] as f64 - lp).abs() < 1e-4,
                "{mode:?} row {r}: {} vs {lp}",
                got[r][2]
            );
        }
    }
    // hand value: mu 0, log std 0, noise 0 → u = 0, a = 0, log π = −½ ln 2π per entry
    let h = Tensor::zeros((1, 2), candle_core::DType::F32, &Device::Cpu).unwrap();
    let e = Tensor::zeros((1, 1), candle_core::DType::F32, &Device::Cpu).unwrap();
    let dst = Tensor::zeros((1, 2), candle_core::DType::F32, &Device::Cpu).unwrap();
    kernels::squash_fwd(Kernels::Fused, &dst, &h, &e).unwrap();
    let got = dst.to_vec2::<f32>().unwrap();
    assert_eq!(got[0][0], 0.0);
    assert!((got[0][1] + 0.918_938_5).abs() < 1e-6);
}

#[test]
fn log_probability_stays_finite_at_saturation() {
    // u = 40: tanh(u) rounds to 1 in f32, so log(1 − a²) would be −inf; the pre-tanh form is not.
    let h = Tensor::from_slice(&[40.0f32, 0.0], (1, 2), &Device::Cpu).unwrap();
    let e = Tensor::zeros((1, 1), candle_core::DType::F32, &Device::Cpu).unwrap();
    for mode in [Kernels::Fused, Kernels::Composite] {
        let dst = Tensor::zeros((1, 2), candle_core::DType::F32, &Device::Cpu).unwrap();
        kernels::squash_fwd(mode, &dst, &h, &e).unwrap();
        let got = dst.to_vec2::<f32>().unwrap();
        // log(1 − tanh²u) = 2(ln 2 − u − softplus(−2u)) ≈ 2 ln 2 − 80
        let expected = -0.918_938_5 - 2.0 * (std::f64::consts::LN_2 - 40.0);
        assert!(
            (got[0][1] as f64 - expected).abs() < 1e-3,
            "{mode:?}: {}",
            got[0][1]
        );
    }
}

#[test]
fn polyak_averaging_is_a_convex_combination() {
    for mode in [Kernels::Fused, Kernels::Composite] {
        let t = Tensor::from_slice(&[1.0f32, -2.0, 4.0], 3, &Device::Cpu).unwrap();
        let o = Tensor::from_slice(&[3.0f32, 2.0, 0.0], 3, &Device::Cpu).unwrap();
        kernels::polyak(mode, &t, &o, 0.25).unwrap();
        let got = t.to_vec1::<f32>().unwrap();
        assert_eq!(got, vec![1.5, -1.0, 3.0], "{mode:?}");
        kernels::polyak(mode, &t, &o, 1.0).unwrap();
        assert_eq!(t.to_vec1::<f32>().unwrap(), vec![3.0, 2.0, 0.0]);
        kernels::polyak(
            mode,
            &t,
            &Tensor::zeros(3, candle_core::DType::F32, &Device::Cpu).unwrap(),
            0.0,
        )
        .unwrap();
        assert_eq!(t.to_vec1::<f32>().unwrap(), vec![3.0, 2.0, 0.0]);
    }
}

fn tensors_of(path: &std::path::Path) -> Vec<(String, Vec<usize>, Vec<u8>)> {
    let bytes = std::fs::read(path).unwrap();
    let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let mut v: Vec<_> = st
        .tensors()
        .into_iter()
        .map(|(n, t)| (n, t.shape().to_vec(), t.data().to_vec()))
        .collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    v
}

#[test]
fn weights_round_trip_bit_exact() {
    let dir = tempfile::tempdir().unwrap();
    let mut a = Sac::new(3, 1, &small_config(), 7, &Device::Cpu).unwrap();
    let mut env = Pendulum::new();
    let mut ep = 0;
    train(&mut a, &mut env, 120, &mut ep); // some updates: weights, targets, α all moved
    let p1 = dir.path().join("a.safetensors");
    a.save_weights(&p1).unwrap();
    let mut b = Sac::new(3, 1, &small_config(), 99, &Device::Cpu).unwrap();
    b.load_weights(&p1).unwrap();
    let p2 = dir.path().join("b.safetensors");
    b.save_weights(&p2).unwrap();
    let (ta, tb) = (tensors_of(&p1), tensors_of(&p2));
    assert_eq!(ta, tb);
    let names: Vec<&str> = ta.iter().map(|t| t.0.as_str()).collect();
    assert!(
        names.contains(&"actor.l0.weight") && names.contains(&"target.critic.l2.bias"),
        "{names:?}"
    );
    assert!(names.contains(&"log_alpha"));
    let obs = [0.3f32, -0.9, 0.5];
    let (mut x, mut y) = ([0f32], [0f32]);
    a.act(&obs, ActMode::Deterministic, &mut x).unwrap();
    b.act(&obs, ActMode::Deterministic, &mut y).unwrap();
    assert_eq!(x, y);
    assert_eq!(a.stats().unwrap().alpha, b.stats().unwrap().alpha);
}

#[test]
fn loading_bad_weight_files_reports_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let mut sac = Sac::new(3, 1, &small_config(), 0, &Device::Cpu).unwrap();
    let missing = dir.path().join("nope.safetensors");
    match sac.load_weights(&missing) {
        Err(RlError::Io { path, .. }) => assert_eq!(path, missing),
        other => panic!("{other:?}"),
    }
    let garbage = dir.path().join("garbage.safetensors");
    std::fs::write(&garbage, b"not a safetensors file").unwrap();
    assert!(matches!(
        sac.load_weights(&garbage),
        Err(RlError::Corrupt { .. })
    ));
    // another network size
    let other = Sac::new(
        3,
        1,
        &SacConfig {
            hidden: vec![16, 32],
            ..small_config()
        },
        0,
        &Device::Cpu,
    )
    .unwrap();
    let p = dir.path().join("other.safetensors");
    other.save_weights(&p).unwrap();
    assert!(matches!(
        sac.load_weights(&p),
        Err(RlError::ShapeMismatch { .. })
    ));
    // a truncated checkpoint directory
    let ck = dir.path().join("ck");
    sac.save_checkpoint(&ck).unwrap();
    std::fs::remove_file(ck.join(kcac::rl::CHECKPOINT_TENSORS)).unwrap();
    assert!(matches!(sac.load_checkpoint(&ck), Err(RlError::Io { .. })));
    assert!(matches!(
        Sac::from_checkpoint(dir.path().join("none"), &Device::Cpu),
        Err(RlError::Io { .. })
    ));
}

#[test]
fn checkpoint_resume_continues_bit_identically() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = SacConfig {
        buffer_size: 150,
        ..small_config()
    }; // the ring wraps around
    let mut env_a = Pendulum::new();
    let mut a = Sac::new(3, 1, &cfg, 3, &Device::Cpu).unwrap();
    let mut ep_a = 0;
    train(&mut a, &mut env_a, 180, &mut ep_a);
    let ck = dir.path().join("ck");
    a.save_checkpoint(&ck).unwrap();
    let env_at_checkpoint = env_a.clone();
    let ep_at_checkpoint = ep_a;
    // note: train() restarts the env at the given episode; copy both envs' state instead
    let mut b = Sac::from_checkpoint(&ck, &Device::Cpu).unwrap();
    assert_eq!(a.stats().unwrap(), b.stats().unwrap());
    let mut env_b = env_at_checkpoint;
    let mut ep_b = ep_at_checkpoint;
    // continue both from the same environment state
    let cont = |sac: &mut Sac, env: &mut Pendulum, ep: &mut u64| {
        let mut obs = [0f32; 3];
        env.reset(*ep + 500, &mut obs).unwrap();
        let mut next = [0f32; 3];
        let mut act = [0f32; 1];
        let mut trace = Vec::new();
        for _ in 0..100 {
            sac.act(&obs, ActMode::Explore, &mut act).unwrap();
            let st = env.step(&act, &mut next).unwrap();
            sac.observe(
                &obs,
                &act,
                st.reward as f32,
                &next,
                st.terminated,
                st.truncated,
            )
            .unwrap();
            trace.push(act[0]);
            obs = next;
            if st.truncated {
                *ep += 1;
                env.reset(*ep + 500, &mut obs).unwrap();
            }
        }
        trace
    };
    let ta = cont(&mut a, &mut env_a, &mut ep_a);
    let tb = cont(&mut b, &mut env_b, &mut ep_b);
    assert_eq!(ta, tb);
    assert_eq!(a.stats().unwrap(), b.stats().unwrap());
    let (pa, pb) = (dir.path().join("a.st"), dir.path().join("b.st"));
    a.save_weights(&pa).unwrap();
    b.save_weights(&pb).unwrap();
    assert_eq!(tensors_of(&pa), tensors_of(&pb));
}

/// Largest absolute difference between the actors of two weight files.
fn weight_delta(p: &std::path::Path, q: &std::path::Path, prefix: &str) -> f64 {
    let (a, b) = (tensors_of(p), tensors_of(q));
    let mut sq = 0.0;
    for ((na, _, da), (_, _, db)) in a.iter().zip(&b) {
        if !na.starts_with(prefix) {
            continue;
        }
        for (x, y) in da.chunks_exact(4).zip(db.chunks_exact(4)) {
            let d = f32::from_le_bytes(x.try_into().unwrap()) as f64
                - f32::from_le_bytes(y.try_into().unwrap()) as f64;
            sq += d * d;
        }
    }
    sq.sqrt()
}

#[test]
fn a_new_learning_rate_really_changes_the_step_size() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = SacConfig {
        learning_rate: 1e-4,
        ..small_config()
    };
    let run = |lr: f64, name: &str| {
        let mut sac = Sac::new(3, 1, &cfg, 11, &Device::Cpu).unwrap();
        let mut env = Pendulum::new();
        let mut ep = 0;
        train(&mut sac, &mut env, 80, &mut ep);
        sac.switch_stage(
            &SacConfig {
                learning_rate: lr,
                ..cfg.clone()
            },
            &Transfer::EVERYTHING,
        )
        .unwrap();
        let before = dir.path().join(format!("{name}0"));
        sac.save_weights(&before).unwrap();
        sac.update().unwrap();
        let after = dir.path().join(format!("{name}1"));
        sac.save_weights(&after).unwrap();
        (
            weight_delta(&before, &after, "critic."),
            weight_delta(&before, &after, "actor."),
        )
    };
    let (c1, a1) = run(1e-4, "small");
    let (c2, a2) = run(1e-3, "large");
    // Adam's step is proportional to the learning rate given the same moments.
    assert!(
        (c2 / c1 - 10.0).abs() < 0.5,
        "critic step ratio {}",
        c2 / c1
    );
    assert!((a2 / a1 - 10.0).abs() < 2.0, "actor step ratio {}", a2 / a1);
}

#[test]
fn stage_switch_resets_what_is_not_transferred() {
    let mut sac = Sac::new(3, 1, &small_config(), 5, &Device::Cpu).unwrap();
    let mut env = Pendulum::new();
    let mut ep = 0;
    train(&mut sac, &mut env, 150, &mut ep);
    let s = sac.stats().unwrap();
    assert_eq!(s.updates, 100);
    assert!(s.alpha < 1.0, "α learned downwards: {}", s.alpha);
    let cfg2 = SacConfig {
        batch_size: 16,
        buffer_size: 40,
        ent_coef: EntCoefConfig::Auto { init: 0.5 },
        ..small_config()
    };
    sac.switch_stage(
        &cfg2,
        &Transfer {
            weights: true,
            alpha: false,
            optimizer: false,
            buffer: true,
        },
    )
    .unwrap();
    let s2 = sac.stats().unwrap();
    assert_eq!(
        s2.buffer_len, 40,
        "newest transitions kept in the smaller buffer"
    );
    assert!((s2.alpha - 0.5).abs() < 1e-6);
    assert_eq!(s2.stage_steps, 0);
    assert_eq!(s2.env_steps, 150);
    sac.switch_stage(&small_config(), &Transfer::NOTHING)
        .unwrap();
    assert_eq!(sac.stats().unwrap().buffer_len, 0);
    let wider = SacConfig {
        hidden: vec![64],
        ..small_config()
    };
    assert!(matches!(
        sac.switch_stage(&wider, &Transfer::EVERYTHING),
        Err(RlError::Transfer { .. })
    ));
    sac.switch_stage(&wider, &Transfer::NOTHING).unwrap();
    train(&mut sac, &mut env, 60, &mut ep); // the new shapes train
    assert_eq!(sac.stats().unwrap().updates, 110);
}

#[test]
fn fused_and_composite_kernels_compute_the_same_training() {
    let mut env = Pendulum::new();
    let mut results = Vec::new();
    for mode in [Kernels::Fused, Kernels::Composite] {
        let mut sac = Sac::new(3, 1, &small_config(), 21, &Device::Cpu).unwrap();
        sac.set_kernels(mode);
        let mut ep = 0;
        train(&mut sac, &mut env, 90, &mut ep);
        let mut a = [0f32];
        sac.act(&[0.2, 0.4, -0.3], ActMode::Deterministic, &mut a)
            .unwrap();
        results.push((a[0], sac.stats().unwrap()));
    }
    let ((a0, s0), (a1, s1)) = (&results[0], &results[1]);
    assert!((a0 - a1).abs() < 1e-4, "{a0} vs {a1}");
    assert!(
        (s0.critic_loss.unwrap() - s1.critic_loss.unwrap()).abs()
            < 1e-3 * s0.critic_loss.unwrap().abs().max(1.0)
    );
    assert!((s0.alpha - s1.alpha).abs() < 1e-5);
}

#[test]
fn same_seed_same_run() {
    let run = |seed| {
        let mut sac = Sac::new(2, 1, &small_config(), seed, &Device::Cpu).unwrap();
        let mut env = PointReach::new();
        let mut ep = 0;
        train(&mut sac, &mut env, 100, &mut ep);
        let mut a = [0f32];
        sac.act(&[0.1, 0.2], ActMode::Explore, &mut a).unwrap();
        (a[0], sac.stats().unwrap())
    };
    assert_eq!(run(4), run(4));
    assert_ne!(run(4).0, run(5).0);
}

#[test]
fn learns_to_reach_a_target_on_several_seeds() {
    let cfg = SacConfig {
        learning_rate: 3e-3,
        batch_size: 64,
        buffer_size: 10_000,
        learning_starts: 100,
        hidden: vec![32, 32],
        gamma: 0.9,
        ..SacConfig::default()
    };
    for seed in 0..3 {
        let mut sac = Sac::new(2, 1, &cfg, seed, &Device::Cpu).unwrap();
        let mut env = PointReach::new();
        let before = evaluate(&mut sac, &mut env, 20);
        let mut ep = seed * 1000;
        train(&mut sac, &mut env, 1500, &mut ep);
        let after = evaluate(&mut sac, &mut env, 20);
        // Staying put scores about −13 per episode; walking to the target about −3.
        assert!(
            after > -5.0 && after > before + 3.0,
            "seed {seed}: {before:.2} → {after:.2}"
        );
    }
}
