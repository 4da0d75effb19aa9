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
        ..SacConfig::sb3()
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

#[test]
fn demo_ratio_outside_zero_one_is_an_invalid_configuration() {
    for ratio in [-0.1, 1.5, f64::NAN, f64::INFINITY] {
        let bad = SacConfig {
            demo_ratio: ratio,
            ..small_config()
        };
        match Sac::new(4, 2, &bad, 0, &Device::Cpu) {
            Err(RlError::InvalidConfig { what }) => assert!(what.contains("demo_ratio"), "{what}"),
            other => panic!("{ratio}: {:?}", other.map(|_| ())),
        }
        let mut sac = Sac::new(4, 2, &small_config(), 0, &Device::Cpu).unwrap();
        assert!(matches!(
            sac.switch_stage(&bad, &Transfer::EVERYTHING),
            Err(RlError::InvalidConfig { .. })
        ));
    }
    for ratio in [0.0, 0.5, 1.0] {
        let ok = SacConfig {
            demo_ratio: ratio,
            ..small_config()
        };
        assert!(Sac::new(4, 2, &ok, 0, &Device::Cpu).is_ok());
    }
}

#[test]
fn demo_bc_negative_or_non_finite_is_an_invalid_configuration() {
    for w in [-0.1, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let bad = SacConfig {
            demo_bc: w,
            ..small_config()
        };
        match Sac::new(4, 2, &bad, 0, &Device::Cpu) {
            Err(RlError::InvalidConfig { what }) => assert!(what.contains("demo_bc"), "{what}"),
            other => panic!("{w}: {:?}", other.map(|_| ())),
        }
        let mut sac = Sac::new(4, 2, &small_config(), 0, &Device::Cpu).unwrap();
        assert!(matches!(
            sac.switch_stage(&bad, &Transfer::EVERYTHING),
            Err(RlError::InvalidConfig { .. })
        ));
    }
    for w in [0.0, 0.5, 10.0] {
        let ok = SacConfig {
            demo_bc: w,
            ..small_config()
        };
        assert!(Sac::new(4, 2, &ok, 0, &Device::Cpu).is_ok());
    }
    // 0 is not written, so default configurations serialise as before.
    let json = serde_json::to_value(small_config()).unwrap();
    assert!(json.get("demo_bc").is_none(), "{json}");
    let with = SacConfig {
        demo_bc: 0.25,
        ..small_config()
    };
    let back: SacConfig = serde_json::from_value(serde_json::to_value(&with).unwrap()).unwrap();
    assert_eq!(back, with);
}

/// The deterministic action's mean distance from `demo(obs)` over a grid of observations.
fn bc_distance(sac: &mut Sac, demo: impl Fn(f32) -> f32) -> f32 {
    let mut act = [0f32; 1];
    let mut sum = 0.0;
    for i in 0..21 {
        let x = -1.0 + 0.1 * i as f32;
        sac.act(&[x, 0.5], ActMode::Deterministic, &mut act)
            .unwrap();
        sum += (act[0] - demo(x)).abs();
    }
    sum / 21.0
}

#[test]
fn demo_bc_pulls_the_mean_action_toward_the_demonstrations() {
    // Demonstrations only (no online step: every batch is all demonstrations), zero
    // rewards, so the critics give the actor no direction of their own.
    let demo = |x: f32| 0.4 + 0.5 * x;
    let run = |demo_bc: f64, kernels: Kernels| {
        let cfg = SacConfig {
            batch_size: 32,
            demo_ratio: 0.5,
            demo_bc,
            ..small_config()
        };
        let mut sac = Sac::new(2, 1, &cfg, 5, &Device::Cpu).unwrap();
        sac.set_kernels(kernels);
        for i in 0..40 {
            let x = -1.0 + 2.0 * (i as f32 * 0.618).fract();
            let o = [x, 0.5];
            sac.observe_demo(&o, &[demo(x)], 0.0, &o, false, i % 10 == 9)
                .unwrap();
        }
        let before = bc_distance(&mut sac, demo);
        for _ in 0..300 {
            sac.update().unwrap();
        }
        let after = bc_distance(&mut sac, demo);
        (before, after, sac.stats().unwrap())
    };
    let (before, after, stats) = run(2.0, Kernels::Fused);
    assert!(
        before > 0.2,
        "starts away from the demonstrations: {before}"
    );
    assert!(after < 0.25 * before, "{before} → {after}");
    assert!(stats.bc_loss.unwrap() < 0.05, "{stats:?}");
    let (_, composite_after, _) = run(2.0, Kernels::Composite);
    assert!(
        (composite_after - after).abs() < 0.02,
        "{after} vs {composite_after}"
    );
    // Without the term the demonstrations are only transitions to value, not to copy.
    let (_, plain_after, plain) = run(0.0, Kernels::Fused);
    assert!(plain.bc_loss.is_none());
    assert!(
        after < 0.5 * plain_after,
        "{after} vs without {plain_after}"
    );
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

/// A stream of pendulum demonstrations (a damping controller), in 30-step episodes.
#[derive(Clone)]
struct Demos {
    env: Pendulum,
    obs: [f32; 3],
    episode: u64,
    t: usize,
}

impl Demos {
    fn new(episode: u64) -> Demos {
        let mut env = Pendulum::new();
        let mut obs = [0f32; 3];
        env.reset(episode, &mut obs).unwrap();
        Demos {
            env,
            obs,
            episode,
            t: 0,
        }
    }

    /// The next `steps` steps into `sac.observe_demo` (the last episode may stay unfinished).
    fn feed(&mut self, sac: &mut Sac, steps: usize) {
        let mut next = [0f32; 3];
        for _ in 0..steps {
            let act = [(-0.5 * self.obs[2]).clamp(-1.0, 1.0)];
            let st = self.env.step(&act, &mut next).unwrap();
            self.t += 1;
            let truncated = st.truncated || self.t % 30 == 0;
            sac.observe_demo(
                &self.obs,
                &act,
                st.reward as f32,
                &next,
                st.terminated,
                truncated,
            )
            .unwrap();
            self.obs = next;
            if truncated {
                self.episode += 1;
                self.env.reset(self.episode, &mut self.obs).unwrap();
            }
        }
    }
}

#[test]
fn checkpoint_resume_continues_bit_identically() {
    let cfg = SacConfig {
        buffer_size: 150,
        ..small_config()
    }; // the ring wraps around
    resume_continues_bit_identically(&cfg, false);
}

#[test]
fn checkpoint_resume_with_demonstrations_and_critic_layer_norm_continues_bit_identically() {
    let cfg = SacConfig {
        buffer_size: 150,
        n_step: 3,
        critic_layer_norm: true,
        demo_ratio: 0.5,
        ..small_config()
    }; // both rings wrap around, demonstrations pending at the checkpoint
    resume_continues_bit_identically(&cfg, true);
}

#[test]
fn checkpoint_resume_with_demo_bc_continues_bit_identically() {
    let cfg = SacConfig {
        buffer_size: 150,
        demo_ratio: 0.5,
        demo_bc: 0.5,
        ..small_config()
    };
    resume_continues_bit_identically(&cfg, true);
}

/// Train, checkpoint, restore, and continue both copies (with more demonstrations when
/// `demos`): the same actions, statistics and weights.
fn resume_continues_bit_identically(cfg: &SacConfig, demos: bool) {
    let dir = tempfile::tempdir().unwrap();
    let mut env_a = Pendulum::new();
    let mut a = Sac::new(3, 1, cfg, 3, &Device::Cpu).unwrap();
    let mut ep_a = 0;
    let mut demos_a = Demos::new(900);
    if demos {
        demos_a.feed(&mut a, 180); // wraps the 150-row ring
        assert_eq!(a.demo_len(), 150);
    }
    train(&mut a, &mut env_a, 180, &mut ep_a);
    if demos {
        demos_a.feed(&mut a, 44); // ends mid-episode: steps pending at the checkpoint
    }
    let mut demos_b = demos_a.clone();
    let ck = dir.path().join("ck");
    a.save_checkpoint(&ck).unwrap();
    let env_at_checkpoint = env_a.clone();
    let ep_at_checkpoint = ep_a;
    // note: train() restarts the env at the given episode; copy both envs' state instead
    let mut b = Sac::from_checkpoint(&ck, &Device::Cpu).unwrap();
    assert_eq!(a.stats().unwrap(), b.stats().unwrap());
    assert_eq!(a.demo_buffer(), b.demo_buffer());
    assert_eq!(b.config(), cfg);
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
    if demos {
        demos_a.feed(&mut a, 25);
        demos_b.feed(&mut b, 25);
    }
    let ta = cont(&mut a, &mut env_a, &mut ep_a);
    let tb = cont(&mut b, &mut env_b, &mut ep_b);
    assert_eq!(ta, tb);
    assert_eq!(a.demo_buffer(), b.demo_buffer());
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
    fused_and_composite_agree(&small_config());
}

#[test]
fn fused_and_composite_kernels_compute_the_same_training_with_critic_layer_norm() {
    fused_and_composite_agree(&SacConfig {
        critic_layer_norm: true,
        ..small_config()
    });
}

fn fused_and_composite_agree(cfg: &SacConfig) {
    let mut env = Pendulum::new();
    let mut results = Vec::new();
    for mode in [Kernels::Fused, Kernels::Composite] {
        let mut sac = Sac::new(3, 1, cfg, 21, &Device::Cpu).unwrap();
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
        ..SacConfig::sb3()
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

/// Deterministic pseudo-random values in [−1, 1).
fn noise(n: usize, seed: u32) -> Vec<f32> {
    let mut x = seed.wrapping_mul(2_654_435_761) | 1;
    (0..n)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            (x >> 8) as f32 / (1u32 << 23) as f32 - 1.0
        })
        .collect()
}

fn tensor(v: &[f32], shape: &[usize]) -> Tensor {
    Tensor::from_slice(v, shape, &Device::Cpu).unwrap()
}

/// LayerNorm + ReLU forward and its three gradients (gain, bias, input) for
/// `loss = Σ c ⊙ h`: (h, dgain, dbias, dz).
fn layer_norm_pass(
    mode: Kernels,
    z: &[f32],
    gain: &[f32],
    beta: &[f32],
    c: &[f32],
    (k, rows, o): (usize, usize, usize),
) -> [Vec<f32>; 4] {
    let zt = tensor(z, &[k, rows, o]);
    let (gt, bt) = (tensor(gain, &[k, o]), tensor(beta, &[k, o]));
    let h = Tensor::zeros((k, rows, o), candle_core::DType::F32, &Device::Cpu).unwrap();
    kernels::layer_norm_relu_fwd(mode, &h, &zt, &gt, &bt).unwrap();
    let hv = h.flatten_all().unwrap().to_vec1::<f32>().unwrap();
    // ∂loss/∂(LayerNorm output): c through the ReLU
    let gy: Vec<f32> = c
        .iter()
        .zip(&hv)
        .map(|(c, h)| if *h > 0.0 { *c } else { 0.0 })
        .collect();
    let g = tensor(&gy, &[k, rows, o]);
    let dgain = Tensor::zeros((k, o), candle_core::DType::F32, &Device::Cpu).unwrap();
    let dbias = Tensor::zeros((k, o), candle_core::DType::F32, &Device::Cpu).unwrap();
    kernels::layer_norm_gain_grad(mode, &dgain, &g, &zt).unwrap();
    kernels::bias_grad(mode, &dbias, &g).unwrap();
    kernels::layer_norm_bwd(mode, &g, &zt, &gt).unwrap();
    let flat = |t: &Tensor| t.flatten_all().unwrap().to_vec1::<f32>().unwrap();
    [hv, flat(&dgain), flat(&dbias), flat(&g)]
}

/// Inputs whose normalised outputs all keep a distance from the ReLU's kink.
fn layer_norm_inputs(dims: (usize, usize, usize)) -> [Vec<f32>; 4] {
    let (k, rows, o) = dims;
    let z: Vec<f32> = noise(k * rows * o, 3)
        .iter()
        .map(|v| 2.0 * v + 0.5)
        .collect();
    let gain: Vec<f32> = noise(k * o, 4).iter().map(|v| 1.0 + 0.5 * v).collect();
    let beta: Vec<f32> = noise(k * o, 5).iter().map(|v| 0.3 * v).collect();
    let c = noise(k * rows * o, 6);
    [z, gain, beta, c]
}

#[test]
fn layer_norm_kernels_fused_and_composite_agree() {
    // o = 37: two 16-lane chunks and a tail; rows of both blocks
    let dims = (2, 5, 37);
    let [z, gain, beta, c] = layer_norm_inputs(dims);
    let fused = layer_norm_pass(Kernels::Fused, &z, &gain, &beta, &c, dims);
    let composite = layer_norm_pass(Kernels::Composite, &z, &gain, &beta, &c, dims);
    for (name, (f, r)) in ["h", "dgain", "dbias", "dz"]
        .iter()
        .zip(fused.iter().zip(&composite))
    {
        assert_eq!(f.len(), r.len());
        let scale = r.iter().fold(1.0f32, |m, v| m.max(v.abs()));
        for (i, (a, b)) in f.iter().zip(r).enumerate() {
            assert!((a - b).abs() <= 1e-5 * scale, "{name}[{i}]: {a} vs {b}");
        }
    }
    // the ReLU is in: no negative output, and both sides of the kink occur
    assert!(fused[0].iter().all(|h| *h >= 0.0));
    assert!(fused[0].iter().any(|h| *h > 0.0) && fused[0].contains(&0.0));
}

/// LayerNorm + ReLU in f64, by hand: (pre-ReLU values, h).
fn layer_norm_reference(
    z: &[f32],
    gain: &[f32],
    beta: &[f32],
    (k, rows, o): (usize, usize, usize),
) -> (Vec<f64>, Vec<f64>) {
    let mut y = vec![0f64; z.len()];
    for kb in 0..k {
        for r in 0..rows {
            let row = &z[(kb * rows + r) * o..(kb * rows + r + 1) * o];
            let mean = row.iter().map(|v| *v as f64).sum::<f64>() / o as f64;
            let var = row.iter().map(|v| (*v as f64 - mean).powi(2)).sum::<f64>() / o as f64;
            for (c, v) in row.iter().enumerate() {
                y[(kb * rows + r) * o + c] = gain[kb * o + c] as f64 * (*v as f64 - mean)
                    / (var + 1e-5).sqrt()
                    + beta[kb * o + c] as f64;
            }
        }
    }
    let h = y.iter().map(|v| v.max(0.0)).collect();
    (y, h)
}

#[test]
fn layer_norm_backward_matches_finite_differences() {
    let dims = (2, 3, 19);
    let [z, gain, beta, c] = layer_norm_inputs(dims);
    for mode in [Kernels::Fused, Kernels::Composite] {
        let [h, dgain, dbias, dz] = layer_norm_pass(mode, &z, &gain, &beta, &c, dims);
        // the forward against the definition
        let (_, want) = layer_norm_reference(&z, &gain, &beta, dims);
        for (i, (a, b)) in h.iter().zip(&want).enumerate() {
            assert!((*a as f64 - b).abs() < 1e-5, "{mode:?} h[{i}]: {a} vs {b}");
        }
        // central differences of loss = Σ c ⊙ h, skipping the entries whose step moves a
        // value across the ReLU's kink
        let step = 1e-3f32;
        let (mut checked, mut skipped) = (0, 0);
        let base = [z.clone(), gain.clone(), beta.clone()];
        for (which, name, analytic) in [(0, "z", &dz), (1, "gain", &dgain), (2, "bias", &dbias)] {
            for (i, want) in analytic.iter().enumerate() {
                let side = |sign: f32| {
                    let mut p = base.clone();
                    p[which][i] += sign * step;
                    let [h, ..] = layer_norm_pass(mode, &p[0], &p[1], &p[2], &c, dims);
                    h
                };
                let (hp, hm) = (side(1.0), side(-1.0));
                let crosses = hp
                    .iter()
                    .zip(&hm)
                    .zip(&h)
                    .any(|((p, m), b)| (*p > 0.0) != (*b > 0.0) || (*m > 0.0) != (*b > 0.0));
                if crosses {
                    skipped += 1;
                    continue;
                }
                let loss = |h: &[f32]| -> f64 {
                    h.iter().zip(&c).map(|(h, c)| *h as f64 * *c as f64).sum()
                };
                let fd = (loss(&hp) - loss(&hm)) / (2.0 * step as f64);
                assert!(
                    (fd - *want as f64).abs() <= 2e-3 + 1e-2 * fd.abs(),
                    "{mode:?} {name}[{i}]: finite difference {fd}, backward {want}"
                );
                checked += 1;
            }
        }
        assert!(
            checked >= 9 * (checked + skipped) / 10,
            "{checked} checked, {skipped} skipped"
        );
    }
}

#[test]
fn learns_to_reach_a_target_with_critic_layer_norm() {
    let cfg = SacConfig {
        learning_rate: 3e-3,
        batch_size: 64,
        buffer_size: 10_000,
        learning_starts: 100,
        hidden: vec![32, 32],
        gamma: 0.9,
        critic_layer_norm: true,
        ..SacConfig::sb3()
    };
    for seed in 0..2 {
        let mut sac = Sac::new(2, 1, &cfg, seed, &Device::Cpu).unwrap();
        let mut env = PointReach::new();
        let before = evaluate(&mut sac, &mut env, 20);
        let mut ep = seed * 1000;
        train(&mut sac, &mut env, 1500, &mut ep);
        let after = evaluate(&mut sac, &mut env, 20);
        assert!(
            after > -5.0 && after > before + 3.0,
            "seed {seed}: {before:.2} → {after:.2}"
        );
    }
}

#[test]
fn learns_to_reach_a_target_with_demonstrations() {
    let cfg = SacConfig {
        learning_rate: 3e-3,
        batch_size: 64,
        buffer_size: 10_000,
        learning_starts: 100,
        hidden: vec![32, 32],
        gamma: 0.9,
        demo_ratio: 0.5,
        ..SacConfig::sb3()
    };
    let mut sac = Sac::new(2, 1, &cfg, 0, &Device::Cpu).unwrap();
    let mut env = PointReach::new();
    // 20 scripted episodes walking straight to the target
    let (mut obs, mut next) = ([0f32; 2], [0f32; 2]);
    for e in 0..20 {
        env.reset(50_000 + e, &mut obs).unwrap();
        loop {
            let act = [(obs[1] / 0.2).clamp(-1.0, 1.0)];
            let st = env.step(&act, &mut next).unwrap();
            sac.observe_demo(&obs, &act, st.reward as f32, &next, false, st.truncated)
                .unwrap();
            obs = next;
            if st.truncated {
                break;
            }
        }
    }
    assert_eq!(sac.demo_len(), 400);
    let before = evaluate(&mut sac, &mut env, 20);
    let mut ep = 0;
    train(&mut sac, &mut env, 1500, &mut ep);
    let after = evaluate(&mut sac, &mut env, 20);
    assert!(
        after > -5.0 && after > before + 3.0,
        "{before:.2} → {after:.2}"
    );
    let s = sac.stats().unwrap();
    assert_eq!(
        (s.env_steps, s.updates),
        (1500, 1400),
        "demonstrations count no step"
    );
}

#[test]
fn critic_layer_norm_weights_round_trip_and_mismatches_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let ln = SacConfig {
        critic_layer_norm: true,
        ..small_config()
    };
    let mut a = Sac::new(3, 1, &ln, 7, &Device::Cpu).unwrap();
    let mut env = Pendulum::new();
    let mut ep = 0;
    train(&mut a, &mut env, 120, &mut ep); // LayerNorm gains and biases have moved
    let p1 = dir.path().join("a.safetensors");
    a.save_weights(&p1).unwrap();
    let ta = tensors_of(&p1);
    let names: Vec<&str> = ta.iter().map(|t| t.0.as_str()).collect();
    for n in [
        "critic.l0.ln.weight",
        "critic.l1.ln.bias",
        "target.critic.l0.ln.bias",
        "target.critic.l1.ln.weight",
    ] {
        assert!(names.contains(&n), "{n} in {names:?}");
    }
    assert!(!names
        .iter()
        .any(|n| n.starts_with("actor.") && n.contains(".ln.")));
    assert!(
        !names.contains(&"critic.l2.ln.weight"),
        "the output layer has none"
    );
    let gain = ta.iter().find(|t| t.0 == "critic.l0.ln.weight").unwrap();
    assert_eq!(gain.1, vec![2, 32]);
    assert!(
        gain.2
            .chunks_exact(4)
            .any(|b| f32::from_le_bytes(b.try_into().unwrap()) != 1.0),
        "Adam moved the gains"
    );
    let target_gain = ta
        .iter()
        .find(|t| t.0 == "target.critic.l0.ln.weight")
        .unwrap();
    assert_ne!(
        gain.2, target_gain.2,
        "the targets trail the critics (Polyak)"
    );

    let mut b = Sac::new(3, 1, &ln, 99, &Device::Cpu).unwrap();
    b.load_weights(&p1).unwrap();
    let p2 = dir.path().join("b.safetensors");
    b.save_weights(&p2).unwrap();
    assert_eq!(ta, tensors_of(&p2));
    // from_weights reads the LayerNorm from the file's metadata
    let mut c = Sac::from_weights(&p1, &Device::Cpu).unwrap();
    assert!(c.config().critic_layer_norm);
    let p3 = dir.path().join("c.safetensors");
    c.save_weights(&p3).unwrap();
    assert_eq!(ta, tensors_of(&p3));
    let obs = [0.3f32, -0.9, 0.5];
    let (mut x, mut y) = ([0f32], [0f32]);
    a.act(&obs, ActMode::Deterministic, &mut x).unwrap();
    c.act(&obs, ActMode::Deterministic, &mut y).unwrap();
    assert_eq!(x, y);

    // LayerNorm weights into a learner without, and the other way round: clear errors.
    let mut plain = Sac::new(3, 1, &small_config(), 0, &Device::Cpu).unwrap();
    let before = dir.path().join("plain0.safetensors");
    plain.save_weights(&before).unwrap();
    match plain.load_weights(&p1) {
        Err(RlError::Incompatible { path, what }) => {
            assert_eq!(path, p1);
            assert!(what.contains("LayerNorm"), "{what}");
        }
        other => panic!("{other:?}"),
    }
    let after = dir.path().join("plain1.safetensors");
    plain.save_weights(&after).unwrap();
    assert_eq!(
        tensors_of(&before),
        tensors_of(&after),
        "a refused file changes nothing"
    );
    match b.load_weights(&before) {
        Err(RlError::Incompatible { what, .. }) => assert!(what.contains("LayerNorm"), "{what}"),
        other => panic!("{other:?}"),
    }

    // A checkpoint with LayerNorm restores its configuration and networks.
    let ck = dir.path().join("ck");
    a.save_checkpoint(&ck).unwrap();
    let mut d = Sac::from_checkpoint(&ck, &Device::Cpu).unwrap();
    assert_eq!(d.config(), &ln);
    assert_eq!(d.stats().unwrap(), a.stats().unwrap());
    let p4 = dir.path().join("d.safetensors");
    d.save_weights(&p4).unwrap();
    assert_eq!(ta, tensors_of(&p4));
    d.act(&obs, ActMode::Deterministic, &mut y).unwrap();
    assert_eq!(x, y);
    // ... and its state does not fit a configuration without LayerNorm.
    let json = ck.join(kcac::rl::CHECKPOINT_META);
    let mut meta: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let config = meta["config"].as_object_mut().unwrap();
    assert_eq!(config.remove("critic_layer_norm"), Some(true.into()));
    std::fs::write(&json, serde_json::to_vec(&meta).unwrap()).unwrap();
    assert!(matches!(
        plain.load_checkpoint(&ck),
        Err(RlError::ShapeMismatch { .. })
    ));
}

#[test]
fn stage_switches_keep_layer_norm_with_the_weights() {
    let ln = SacConfig {
        critic_layer_norm: true,
        ..small_config()
    };
    let mut sac = Sac::new(3, 1, &ln, 5, &Device::Cpu).unwrap();
    let mut env = Pendulum::new();
    let mut ep = 0;
    train(&mut sac, &mut env, 80, &mut ep);
    let dir = tempfile::tempdir().unwrap();
    let (p, q) = (dir.path().join("p"), dir.path().join("q"));
    sac.save_weights(&p).unwrap();
    sac.switch_stage(&ln, &Transfer::EVERYTHING).unwrap();
    sac.save_weights(&q).unwrap();
    assert_eq!(
        tensors_of(&p),
        tensors_of(&q),
        "the gains and biases carry over"
    );
    assert!(matches!(
        sac.switch_stage(&small_config(), &Transfer::EVERYTHING),
        Err(RlError::Transfer { .. })
    ));
    // without the weights the networks are rebuilt, and train
    sac.switch_stage(&small_config(), &Transfer::NOTHING)
        .unwrap();
    assert!(!sac.config().critic_layer_norm);
    train(&mut sac, &mut env, 60, &mut ep);
    sac.save_weights(&q).unwrap();
    assert!(!tensors_of(&q).iter().any(|t| t.0.contains(".ln.")));
    sac.switch_stage(&ln, &Transfer::NOTHING).unwrap();
    train(&mut sac, &mut env, 60, &mut ep);
    assert_eq!(sac.stats().unwrap().updates, 30 + 10 + 10);
}

#[test]
fn default_learner_files_keep_their_format() {
    // Without LayerNorm and demonstrations, weights and checkpoints hold exactly what they
    // held before both settings existed, so old files and new ones are the same format.
    let dir = tempfile::tempdir().unwrap();
    let cfg = SacConfig {
        n_step: 2,
        ..small_config()
    };
    let mut sac = Sac::new(3, 1, &cfg, 1, &Device::Cpu).unwrap();
    let mut env = Pendulum::new();
    let mut ep = 0;
    train(&mut sac, &mut env, 75, &mut ep);
    let ck = dir.path().join("ck");
    sac.save_checkpoint(&ck).unwrap();
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(ck.join(kcac::rl::CHECKPOINT_META)).unwrap())
            .unwrap();
    let keys: Vec<&str> = json
        .as_object()
        .unwrap()
        .keys()
        .map(|k| k.as_str())
        .collect();
    let mut keys = keys;
    keys.sort();
    assert_eq!(
        keys,
        [
            "act_dim",
            "actor_adam_t",
            "buffer_capacity",
            "buffer_len",
            "buffer_pos",
            "config",
            "critic_adam_t",
            "env_steps",
            "format",
            "log_alpha_adam_t",
            "obs_dim",
            "pending_len",
            "rng_seed",
            "rng_stream",
            "rng_word_pos",
            "seed",
            "stage_steps",
            "updates",
            "version",
            "ws_updates"
        ]
    );
    let mut config_keys: Vec<&str> = json["config"]
        .as_object()
        .unwrap()
        .keys()
        .map(|k| k.as_str())
        .collect();
    config_keys.sort();
    assert_eq!(
        config_keys,
        [
            "batch_size",
            "buffer_size",
            "ent_coef",
            "gamma",
            "gradient_steps",
            "hidden",
            "learning_rate",
            "learning_starts",
            "n_step",
            "target_entropy",
            "tau",
            "train_freq"
        ]
    );
    let names: Vec<String> = tensors_of(&ck.join(kcac::rl::CHECKPOINT_TENSORS))
        .into_iter()
        .map(|t| t.0)
        .collect();
    assert!(names.iter().all(|n| !n.starts_with("demo")), "{names:?}");
    let w = dir.path().join("w.safetensors");
    sac.save_weights(&w).unwrap();
    assert!(tensors_of(&w).iter().all(|t| !t.0.contains(".ln.")));
    let bytes = std::fs::read(&w).unwrap();
    let (_, meta) = safetensors::SafeTensors::read_metadata(&bytes).unwrap();
    let meta = meta.metadata().clone().unwrap();
    let mut meta_keys: Vec<&str> = meta.keys().map(|k| k.as_str()).collect();
    meta_keys.sort();
    assert_eq!(
        meta_keys,
        ["act_dim", "format", "hidden", "obs_dim", "version"]
    );
    // A configuration written before the two fields existed still reads, with both off.
    let old: SacConfig = serde_json::from_value(json["config"].clone()).unwrap();
    assert_eq!(old, cfg);
    assert!(!old.critic_layer_norm && old.demo_ratio == 0.0);
    let mut back = Sac::from_checkpoint(&ck, &Device::Cpu).unwrap();
    assert_eq!(back.stats().unwrap(), sac.stats().unwrap());
    assert_eq!(back.demo_len(), 0);
    train(&mut back, &mut env, 5, &mut ep);
}
