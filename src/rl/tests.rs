//! The hand-written backward passes against candle's autograd on the same update.

use candle_core::{DType, Device, Tensor, Var};

use super::kernels::{self, Kernels};
use super::sac::Sac;
use super::{EntCoefConfig, SacConfig};

/// A block MLP evaluated with plain candle ops on `Var`s (autograd-capable); with
/// `layer_norm`, every hidden layer is Linear → LayerNorm (ε 1e-5, gain and bias after the
/// layer's bias in the parameter list) → ReLU.
fn mlp(
    params: &[Tensor],
    inputs: &[&Tensor],
    block: usize,
    n_inputs: usize,
    layers: usize,
    layer_norm: bool,
) -> candle_core::Result<Tensor> {
    let mut h: Option<Tensor> = None;
    let mut idx = 0;
    for l in 0..layers {
        let mut z: Option<Tensor> = None;
        let xs: Vec<Tensor> = if l == 0 {
            inputs.iter().map(|x| (*x).clone()).collect()
        } else {
            vec![h.clone().unwrap()]
        };
        let n_w = if l == 0 { n_inputs } else { 1 };
        for (j, x) in xs.iter().enumerate().take(n_w) {
            let w = params[idx + j].get(block)?;
            let p = x.matmul(&w.t()?)?;
            z = Some(match z {
                None => p,
                Some(acc) => (acc + p)?,
            });
        }
        let b = params[idx + n_w].get(block)?;
        idx += n_w + 1;
        let y = z.unwrap().broadcast_add(&b)?;
        h = Some(if l + 1 < layers {
            let y = if layer_norm {
                let (gain, beta) = (params[idx].get(block)?, params[idx + 1].get(block)?);
                idx += 2;
                let centred = y.broadcast_sub(&y.mean_keepdim(1)?)?;
                let std = (centred.sqr()?.mean_keepdim(1)? + 1e-5)?.sqrt()?;
                centred
                    .broadcast_div(&std)?
                    .broadcast_mul(&gain)?
                    .broadcast_add(&beta)?
            } else {
                y
            };
            y.relu()?
        } else {
            y
        });
    }
    Ok(h.unwrap())
}

fn vars(flat: &[f32], sac_specs: &[super::nets::ParamSpec]) -> Vec<Var> {
    sac_specs
        .iter()
        .map(|s| {
            let t = Tensor::from_slice(
                &flat[s.offset..s.offset + s.len()],
                s.shape.as_slice(),
                &Device::Cpu,
            )
            .unwrap();
            Var::from_tensor(&t).unwrap()
        })
        .collect()
}

fn close(name: &str, got: &[f32], want: &[f32]) {
    let scale = want.iter().fold(1e-3f32, |m, v| m.max(v.abs()));
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= 2e-4 * scale,
            "{name}[{i}]: {g} vs autograd {w} (scale {scale})"
        );
    }
}

/// Move the LayerNorm gains and biases (of the critics and their targets) off their
/// initial 1 and 0, so that the gradients see a gain that matters.
fn perturb_layer_norms(sac: &Sac) {
    for flat in [sac.critic.flat_values().unwrap(), sac.target.clone()] {
        let mut host = kernels::to_host(&flat).unwrap();
        for s in sac.critic.specs.iter().filter(|s| s.name.contains(".ln.")) {
            for (i, v) in host[s.offset..s.offset + s.len()].iter_mut().enumerate() {
                let w = (i as f32 * 1.7 + s.offset as f32).sin();
                *v = if s.name.ends_with("weight") {
                    1.0 + 0.4 * w
                } else {
                    0.3 * w
                };
            }
        }
        kernels::write_host(Kernels::Composite, &flat, |d| d.copy_from_slice(&host)).unwrap();
    }
    // the parameters kept their other values
    let values = kernels::to_host(&sac.critic.flat_values().unwrap()).unwrap();
    assert!(values.iter().filter(|v| **v != 0.0).count() > values.len() / 2);
}

/// One update's gradients against autograd; with `demo_bc` > 0, half of the batch comes
/// from demonstrations and the actor's loss has the behaviour-cloning term on them.
fn check_update_gradients(mode: Kernels, layer_norm: bool, demo_bc: f64) {
    let cfg = SacConfig {
        demo_ratio: if demo_bc > 0.0 { 0.5 } else { 0.0 },
        demo_bc,
        batch_size: 6,
        buffer_size: 50,
        learning_starts: 1000,
        hidden: vec![5, 4],
        ent_coef: EntCoefConfig::Auto { init: 0.7 },
        critic_layer_norm: layer_norm,
        ..SacConfig::sb3()
    };
    let (o, a) = (3, 2);
    let mut sac = Sac::new(o, a, &cfg, 17, &Device::Cpu).unwrap();
    sac.set_kernels(mode);
    let mut x = 0.3f32;
    for i in 0..20 {
        let mut next = || {
            x = (x * 3.7 + 0.11).sin();
            x
        };
        let obs = [next(), next(), next()];
        let act = [next() * 0.9, next() * 0.9];
        let nobs = [next(), next(), next()];
        sac.observe(&obs, &act, next(), &nobs, i % 7 == 3, false)
            .unwrap();
        if demo_bc > 0.0 && i % 2 == 0 {
            let demo_act = [next() * 0.95, -next() * 0.95];
            sac.observe_demo(&nobs, &demo_act, next(), &obs, i % 5 == 1, false)
                .unwrap();
        }
    }
    if layer_norm {
        perturb_layer_norms(&sac);
    }
    let actor0 = kernels::to_host(&sac.actor.flat_values().unwrap()).unwrap();
    let critic0 = kernels::to_host(&sac.critic.flat_values().unwrap()).unwrap();
    let target0 = kernels::to_host(&sac.target).unwrap();
    let log_alpha0 = kernels::to_host(&sac.log_alpha.flat_values().unwrap()).unwrap()[0];
    sac.update().unwrap();
    let critic1 = kernels::to_host(&sac.critic.flat_values().unwrap()).unwrap();
    let b = cfg.batch_size;
    let ws = &sac.ws;
    let obs2 = ws.obs2.clone();
    let obs = obs2.narrow(0, 0, b).unwrap();
    let next_obs = obs2.narrow(0, b, b).unwrap();
    let eps = ws.eps.clone();
    let alpha = (log_alpha0 as f64).exp();
    let layers = cfg.hidden.len() + 1;

    // the policy on both halves, from the pre-update actor
    let actor_vars = vars(&actor0, &sac.actor.specs);
    let actor_p: Vec<Tensor> = actor_vars.iter().map(|v| v.as_tensor().clone()).collect();
    let squash = |x: &Tensor, e: &Tensor| -> (Tensor, Tensor) {
        let head = mlp(&actor_p, &[x], 0, 1, layers, false).unwrap();
        let mu = head.narrow(1, 0, a).unwrap();
        let ls = head.narrow(1, a, a).unwrap().clamp(-20f32, 2f32).unwrap();
        let u = (&mu + (ls.exp().unwrap() * e).unwrap()).unwrap();
        let act = u.tanh().unwrap();
        let gauss = ((e.sqr().unwrap() * -0.5).unwrap() - &ls)
            .unwrap()
            .affine(1.0, -0.918_938_533)
            .unwrap();
        let corr = act
            .sqr()
            .unwrap()
            .neg()
            .unwrap()
            .affine(1.0, 1.0)
            .unwrap()
            .log()
            .unwrap();
        let logp = (gauss - corr).unwrap().sum(1).unwrap();
        (act, logp)
    };
    let (pi_next, logp_next) = squash(&next_obs, &eps.narrow(0, b, b).unwrap());
    let target_p: Vec<Tensor> = vars(&target0, &sac.critic.specs)
        .iter()
        .map(|v| v.as_tensor().detach())
        .collect();
    let qt: Vec<Tensor> = (0..2)
        .map(|k| {
            mlp(
                &target_p,
                &[&next_obs, &pi_next.detach()],
                k,
                2,
                layers,
                layer_norm,
            )
            .unwrap()
            .squeeze(1)
            .unwrap()
        })
        .collect();
    let v = (qt[0].minimum(&qt[1]).unwrap() - (logp_next.detach() * alpha).unwrap()).unwrap();
    let y = (&ws.reward
        + ((ws.done.neg().unwrap() + 1.0).unwrap() * v)
            .unwrap()
            .affine(cfg.gamma, 0.0)
            .unwrap())
    .unwrap()
    .detach();

    // critic loss at the pre-update critic
    let critic_vars = vars(&critic0, &sac.critic.specs);
    let critic_p: Vec<Tensor> = critic_vars.iter().map(|v| v.as_tensor().clone()).collect();
    let mut loss: Option<Tensor> = None;
    for k in 0..2 {
        let q = mlp(&critic_p, &[&obs, &ws.act], k, 2, layers, layer_norm)
            .unwrap()
            .squeeze(1)
            .unwrap();
        let l = ((q - &y).unwrap().sqr().unwrap().mean_all().unwrap() * 0.5).unwrap();
        loss = Some(match loss {
            None => l,
            Some(acc) => (acc + l).unwrap(),
        });
    }
    let grads = loss.unwrap().backward().unwrap();
    let ours = kernels::to_host(&sac.critic.grad).unwrap();
    for (s, var) in sac.critic.specs.iter().zip(&critic_vars) {
        let want = grads
            .get(var.as_tensor())
            .unwrap()
            .flatten_all()
            .unwrap()
            .to_vec1::<f32>()
            .unwrap();
        close(&s.name, &ours[s.offset..s.offset + s.len()], &want);
    }

    // actor loss through the updated critic
    let (pi, logp) = squash(&obs, &eps.narrow(0, 0, b).unwrap());
    let post_p: Vec<Tensor> = vars(&critic1, &sac.critic.specs)
        .iter()
        .map(|v| v.as_tensor().detach())
        .collect();
    let q: Vec<Tensor> = (0..2)
        .map(|k| {
            mlp(&post_p, &[&obs, &pi], k, 2, layers, layer_norm)
                .unwrap()
                .squeeze(1)
                .unwrap()
        })
        .collect();
    let actor_loss = ((&logp * alpha).unwrap() - q[0].minimum(&q[1]).unwrap())
        .unwrap()
        .mean_all()
        .unwrap();
    // behaviour cloning: demo_bc · mean over the demonstration rows of Σ_j (tanh μ − a)²
    let nd = ws.demo_rows;
    assert_eq!(nd, if demo_bc > 0.0 { b / 2 } else { 0 });
    let total_loss = if nd > 0 {
        let head = mlp(&actor_p, &[&obs], 0, 1, layers, false).unwrap();
        let mu = head.narrow(0, 0, nd).unwrap().narrow(1, 0, a).unwrap();
        let demo_act = ws.act.narrow(0, 0, nd).unwrap();
        let bc = ((mu.tanh().unwrap() - demo_act)
            .unwrap()
            .sqr()
            .unwrap()
            .sum_all())
        .unwrap()
        .affine(demo_bc / nd as f64, 0.0)
        .unwrap();
        let ours = kernels::to_host(&ws.bc_loss).unwrap()[0];
        close("bc_loss", &[ours], &[bc.to_scalar::<f32>().unwrap()]);
        assert!(ours > 0.0);
        assert_eq!(sac.stats().unwrap().bc_loss, Some(ours as f64));
        (&actor_loss + bc).unwrap()
    } else {
        assert_eq!(sac.stats().unwrap().bc_loss, None);
        actor_loss.clone()
    };
    let grads = total_loss.backward().unwrap();
    let ours = kernels::to_host(&sac.actor.grad).unwrap();
    for (s, var) in sac.actor.specs.iter().zip(&actor_vars) {
        let want = grads
            .get(var.as_tensor())
            .unwrap()
            .flatten_all()
            .unwrap()
            .to_vec1::<f32>()
            .unwrap();
        close(&s.name, &ours[s.offset..s.offset + s.len()], &want);
    }
    let al = kernels::to_host(&ws.actor_loss).unwrap()[0];
    close(
        "actor_loss",
        &[al],
        &[actor_loss.to_scalar::<f32>().unwrap()],
    );

    // entropy coefficient: ∂/∂log α of −log α·mean(logπ + H)
    let g_alpha = kernels::to_host(&ws.alpha_grad).unwrap()[0];
    let want = -(logp.mean_all().unwrap().to_scalar::<f32>().unwrap() - a as f32);
    close("log_alpha", &[g_alpha], &[want]);
    let _ = DType::F32;
}

#[test]
fn fused_update_gradients_match_autograd() {
    check_update_gradients(Kernels::Fused, false, 0.0);
}

#[test]
fn composite_update_gradients_match_autograd() {
    check_update_gradients(Kernels::Composite, false, 0.0);
}

#[test]
fn fused_update_gradients_match_autograd_with_critic_layer_norm() {
    check_update_gradients(Kernels::Fused, true, 0.0);
}

#[test]
fn composite_update_gradients_match_autograd_with_critic_layer_norm() {
    check_update_gradients(Kernels::Composite, true, 0.0);
}

#[test]
fn fused_update_gradients_match_autograd_with_demo_bc() {
    check_update_gradients(Kernels::Fused, false, 2.5);
}

#[test]
fn composite_update_gradients_match_autograd_with_demo_bc() {
    check_update_gradients(Kernels::Composite, false, 2.5);
}

#[test]
fn fused_update_gradients_match_autograd_with_demo_bc_and_critic_layer_norm() {
    check_update_gradients(Kernels::Fused, true, 2.5);
}

/// A 2-observation, 1-action learner that never updates (learning_starts past the test).
fn nstep_learner(n_step: usize, gamma: f64) -> Sac {
    let config = SacConfig {
        gamma,
        n_step,
        batch_size: 4,
        buffer_size: 64,
        learning_starts: 1000,
        hidden: vec![4],
        ..SacConfig::sb3()
    };
    Sac::new(2, 1, &config, 7, &Device::Cpu).unwrap()
}

#[test]
fn n_step_transitions_sum_discounted_rewards_and_stop_at_episode_ends() {
    let mut sac = nstep_learner(3, 0.5);
    let obs = |t: usize| [t as f32, 0.0];
    // One episode of 5 steps (rewards 1..5), truncated at the end.
    for t in 0..5 {
        let r = (t + 1) as f32;
        sac.observe(&obs(t), &[0.1], r, &obs(t + 1), false, t == 4)
            .unwrap();
        // Nothing is stored until 3 steps are pending; the episode's end flushes the rest.
        assert_eq!(sac.buffer.len(), [0, 0, 1, 2, 5][t], "after step {t}");
    }
    let b = &sac.buffer;
    assert_eq!(b.len(), 5);
    // (first obs, return, next obs, done = 1 − γ^(m−1))
    let want = [
        (0.0, 1.0 + 0.5 * 2.0 + 0.25 * 3.0, 3.0, 0.75),
        (1.0, 2.0 + 0.5 * 3.0 + 0.25 * 4.0, 4.0, 0.75),
        (2.0, 3.0 + 0.5 * 4.0 + 0.25 * 5.0, 5.0, 0.75),
        (3.0, 4.0 + 0.5 * 5.0, 5.0, 0.5),
        (4.0, 5.0, 5.0, 0.0),
    ];
    for (i, (o, r, next, done)) in want.iter().enumerate() {
        assert_eq!(b.obs[2 * i], *o as f32, "row {i}");
        assert!(
            (b.reward[i] - *r as f32).abs() < 1e-6,
            "row {i}: {}",
            b.reward[i]
        );
        assert_eq!(b.next_obs[2 * i], *next as f32, "row {i}");
        assert!(
            (b.done[i] - *done as f32).abs() < 1e-6,
            "row {i}: {}",
            b.done[i]
        );
    }
    assert!(sac.pending.is_empty());
    // A terminated episode stores done = 1 for every flushed step.
    sac.observe(&obs(10), &[0.1], 1.0, &obs(11), false, false)
        .unwrap();
    sac.observe(&obs(11), &[0.1], 1.0, &obs(12), true, false)
        .unwrap();
    assert_eq!(sac.buffer.len(), 7);
    assert_eq!(&sac.buffer.done[5..7], &[1.0, 1.0]);
    assert!((sac.buffer.reward[5] - 1.5).abs() < 1e-6);
}

#[test]
fn one_step_is_the_plain_transition() {
    let mut sac = nstep_learner(1, 0.9);
    sac.observe(&[1.0, 2.0], &[0.5], 3.0, &[4.0, 5.0], false, false)
        .unwrap();
    assert_eq!(sac.buffer.len(), 1);
    assert_eq!((sac.buffer.reward[0], sac.buffer.done[0]), (3.0, 0.0));
    assert!(sac.pending.is_empty());
}

#[test]
fn pending_steps_survive_a_checkpoint() {
    let dir = std::env::temp_dir().join(format!("kcac-nstep-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut a = nstep_learner(4, 0.9);
    for t in 0..2 {
        a.observe(
            &[t as f32, 1.0],
            &[0.2],
            1.0,
            &[t as f32 + 1.0, 1.0],
            false,
            false,
        )
        .unwrap();
    }
    assert_eq!(a.pending.len(), 2);
    a.save_checkpoint(&dir).unwrap();
    let mut b = nstep_learner(4, 0.9);
    b.load_checkpoint(&dir).unwrap();
    assert_eq!(b.pending, a.pending);
    for s in [&mut a, &mut b] {
        s.observe(&[2.0, 1.0], &[0.2], 1.0, &[3.0, 1.0], false, true)
            .unwrap();
    }
    assert_eq!(a.buffer, b.buffer);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A learner for the demonstration tests: 2-D observations, 1-D actions, no automatic updates.
fn demo_learner(n_step: usize, demo_ratio: f64, batch_size: usize) -> Sac {
    let config = SacConfig {
        gamma: 0.5,
        n_step,
        batch_size,
        buffer_size: 64,
        learning_starts: 1000,
        hidden: vec![4],
        demo_ratio,
        ..SacConfig::sb3()
    };
    Sac::new(2, 1, &config, 7, &Device::Cpu).unwrap()
}

/// Rows of the latest batch whose reward is negative (the demonstrations' mark).
fn demo_rows_in_batch(sac: &Sac) -> Vec<usize> {
    let r = kernels::to_host(&sac.ws.reward).unwrap();
    (0..r.len()).filter(|&i| r[i] < 0.0).collect()
}

#[test]
fn demo_ratio_sets_the_share_of_demonstration_rows_in_a_batch() {
    let fill = |sac: &mut Sac| {
        for t in 0..10 {
            let (o, o2) = ([t as f32, 0.0], [t as f32 + 1.0, 0.0]);
            sac.observe(&o, &[0.1], 1.0 + t as f32, &o2, false, false)
                .unwrap();
            sac.observe_demo(&o, &[-0.1], -1.0 - t as f32, &o2, false, false)
                .unwrap();
        }
    };
    let mut sac = demo_learner(1, 0.0, 40);
    fill(&mut sac);
    assert_eq!((sac.buffer.len(), sac.demo_len()), (10, 10));
    // round(ratio · 40) rows, always the first ones
    for (ratio, want) in [
        (0.0, 0),
        (0.25, 10),
        (0.5, 20),
        (0.33, 13),
        (0.01, 0),
        (1.0, 40),
    ] {
        sac.config.demo_ratio = ratio;
        sac.update().unwrap();
        assert_eq!(sac.ws.demo_rows, want, "ratio {ratio}");
        assert_eq!(
            demo_rows_in_batch(&sac),
            (0..want).collect::<Vec<_>>(),
            "ratio {ratio}"
        );
    }
    // The same seed and data draw the same batch.
    let mut again = demo_learner(1, 0.5, 40);
    fill(&mut again);
    let mut first = demo_learner(1, 0.5, 40);
    fill(&mut first);
    first.update().unwrap();
    again.update().unwrap();
    assert_eq!(first.ws.idx, again.ws.idx);
    assert_eq!(
        kernels::to_host(&first.ws.reward).unwrap(),
        kernels::to_host(&again.ws.reward).unwrap()
    );

    // Before any online step, the whole batch comes from the demonstrations.
    let mut only_demos = demo_learner(1, 0.5, 8);
    assert!(only_demos.update().is_err(), "both buffers empty");
    only_demos
        .observe_demo(&[0.0, 0.0], &[0.1], -1.0, &[1.0, 0.0], false, false)
        .unwrap();
    only_demos.update().unwrap();
    assert_eq!(demo_rows_in_batch(&only_demos).len(), 8);
    // ... but with demo_ratio 0 demonstrations are never sampled.
    only_demos.config.demo_ratio = 0.0;
    assert!(matches!(
        only_demos.update(),
        Err(crate::rl::RlError::InvalidConfig { .. })
    ));
}

#[test]
fn demonstrations_have_their_own_n_step_accumulator_and_count_no_steps() {
    let mut sac = demo_learner(3, 0.5, 4);
    let obs = |t: usize| [t as f32, 0.0];
    for t in 0..5 {
        // Online steps (rewards 10, 20, ...) interleaved with a demonstration episode
        // (rewards 1..5, truncated after 5 steps).
        sac.observe(
            &obs(100 + t),
            &[0.3],
            10.0 * (t + 1) as f32,
            &obs(101 + t),
            false,
            false,
        )
        .unwrap();
        sac.observe_demo(&obs(t), &[0.1], (t + 1) as f32, &obs(t + 1), false, t == 4)
            .unwrap();
        assert_eq!(sac.demo_len(), [0, 0, 1, 2, 5][t], "after step {t}");
    }
    let d = &sac.demo;
    let want = [
        (0.0, 1.0 + 0.5 * 2.0 + 0.25 * 3.0, 3.0, 0.75),
        (1.0, 2.0 + 0.5 * 3.0 + 0.25 * 4.0, 4.0, 0.75),
        (2.0, 3.0 + 0.5 * 4.0 + 0.25 * 5.0, 5.0, 0.75),
        (3.0, 4.0 + 0.5 * 5.0, 5.0, 0.5),
        (4.0, 5.0, 5.0, 0.0),
    ];
    for (i, (o, r, next, done)) in want.iter().enumerate() {
        assert_eq!(d.obs[2 * i], *o as f32, "row {i}");
        assert!((d.reward[i] - *r as f32).abs() < 1e-6, "row {i}");
        assert_eq!(d.next_obs[2 * i], *next as f32, "row {i}");
        assert!((d.done[i] - *done as f32).abs() < 1e-6, "row {i}");
    }
    assert!(sac.demo_pending.is_empty());
    // The online episode goes on: 3 stored n-step rows of online rewards, 2 pending.
    assert_eq!((sac.buffer.len(), sac.pending.len()), (3, 2));
    assert!((sac.buffer.reward[0] - (10.0 + 0.5 * 20.0 + 0.25 * 30.0)).abs() < 1e-5);
    assert_eq!(sac.buffer.obs[0], 100.0);
    // A terminated demonstration stores done = 1.
    sac.observe_demo(&obs(9), &[0.1], 1.0, &obs(10), true, false)
        .unwrap();
    assert_eq!((sac.demo_len(), sac.demo.done[5]), (6, 1.0));
    let s = sac.stats().unwrap();
    assert_eq!((s.env_steps, s.stage_steps, s.updates), (5, 5, 0));
    assert_eq!(s.buffer_len, 3);
    // Demonstrations are checked like online steps.
    assert!(sac
        .observe_demo(&obs(0), &[f32::NAN], 0.0, &obs(1), false, false)
        .is_err());
    assert!(sac
        .observe_demo(&[0.0], &[0.1], 0.0, &obs(1), false, false)
        .is_err());
    assert_eq!(sac.demo_len(), 6);
}

#[test]
fn a_stage_switch_empties_the_demonstration_buffer() {
    let mut sac = demo_learner(2, 0.5, 4);
    for t in 0..3 {
        let (o, o2) = ([t as f32, 0.0], [t as f32 + 1.0, 0.0]);
        sac.observe(&o, &[0.1], 1.0, &o2, false, t == 2).unwrap();
        sac.observe_demo(&o, &[0.1], -1.0, &o2, false, false)
            .unwrap();
    }
    assert_eq!((sac.demo_len(), sac.demo_pending.len()), (2, 1));
    let config = sac.config.clone();
    sac.switch_stage(&config, &crate::rl::Transfer::EVERYTHING)
        .unwrap();
    assert_eq!((sac.demo_len(), sac.demo_pending.len()), (0, 0));
    assert_eq!(sac.demo.capacity(), config.buffer_size);
    assert_eq!(sac.buffer.len(), 3, "the online buffer carries over");
}

#[test]
fn demonstration_steps_survive_a_checkpoint() {
    let dir = std::env::temp_dir().join(format!("kcac-demo-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut a = demo_learner(3, 0.5, 4);
    for t in 0..4 {
        let (o, o2) = ([t as f32, 1.0], [t as f32 + 1.0, 1.0]);
        a.observe_demo(&o, &[0.2], t as f32, &o2, false, false)
            .unwrap();
    }
    assert_eq!((a.demo_len(), a.demo_pending.len()), (2, 2));
    a.save_checkpoint(&dir).unwrap();
    let mut b = demo_learner(3, 0.5, 4);
    b.load_checkpoint(&dir).unwrap();
    assert_eq!(b.demo, a.demo);
    assert_eq!(b.demo_pending, a.demo_pending);
    for s in [&mut a, &mut b] {
        s.observe_demo(&[4.0, 1.0], &[0.2], 1.0, &[5.0, 1.0], false, true)
            .unwrap();
    }
    assert_eq!(a.demo, b.demo);
    assert_eq!(a.demo_len(), 5);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn demo_bc_without_demonstration_rows_changes_nothing() {
    // demo_ratio 0: no batch holds demonstrations, so demo_bc > 0 adds no term at all.
    let run = |demo_bc: f64| {
        let mut sac = demo_learner(1, 0.0, 8);
        sac.config.demo_bc = demo_bc;
        for t in 0..10 {
            let (o, o2) = ([t as f32 * 0.1, 0.3], [t as f32 * 0.1 + 0.1, 0.3]);
            sac.observe(&o, &[0.2], 1.0, &o2, false, false).unwrap();
            sac.observe_demo(&o, &[-0.7], 0.5, &o2, false, false)
                .unwrap();
        }
        for _ in 0..3 {
            sac.update().unwrap();
        }
        assert_eq!(sac.ws.demo_rows, 0);
        let weights = kernels::to_host(&sac.actor.flat_values().unwrap()).unwrap();
        (weights, sac.stats().unwrap())
    };
    let (plain, plain_stats) = run(0.0);
    let (with, with_stats) = run(3.0);
    assert_eq!(plain, with);
    assert_eq!(plain_stats.bc_loss, None);
    assert_eq!(with_stats.bc_loss, Some(0.0));
    assert_eq!(plain_stats.actor_loss, with_stats.actor_loss);
}
