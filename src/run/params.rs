//! A stage's resolved plan parameters as the learner's configuration (a stage start logs
//! the plan's parameters themselves, `rundir::LoggedParams`).

use crate::plan::{EntCoef, Params, TargetEntropy};
use crate::rl::{EntCoefConfig, SacConfig};

/// Convert a stage's [`Params`] into a [`SacConfig`]. Every field of the plan maps to one
/// field of the learner; learner fields the plan does not set keep their defaults.
pub fn sac_config(params: &Params) -> SacConfig {
    SacConfig {
        learning_rate: params.learning_rate.value,
        tau: params.tau.value,
        gamma: params.gamma.value,
        ent_coef: match &params.ent_coef {
            EntCoef::Fixed { value } => EntCoefConfig::Fixed(value.value),
            EntCoef::Auto { init } => EntCoefConfig::Auto { init: init.value },
        },
        target_entropy: match &params.target_entropy {
            TargetEntropy::Auto => None,
            TargetEntropy::Value { value } => Some(value.value),
        },
        batch_size: params.batch_size as usize,
        buffer_size: usize::try_from(params.buffer_size).unwrap_or(usize::MAX),
        learning_starts: params.learning_starts as usize,
        train_freq: params.train_freq as usize,
        gradient_steps: params.gradient_steps as usize,
        hidden: params.hidden.iter().map(|&h| h as usize).collect(),
        n_step: params.n_step as usize,
        critic_layer_norm: params.critic_layer_norm,
        // Demonstrations are sampled only where the stage has some.
        demo_ratio: match (&params.demo_ratio, params.demos) {
            (Some(r), n) if n > 0 => r.value,
            _ => 0.0,
        },
        demo_bc: match (&params.demo_bc, params.demos) {
            (Some(b), n) if n > 0 => b.value,
            _ => 0.0,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::num::Num;

    fn num(t: &str) -> Num {
        Num::parse(t).unwrap()
    }

    #[test]
    fn every_plan_field_reaches_the_learner() {
        let p = Params {
            name: "lr_1e5".into(),
            learning_rate: num("1e-5"),
            tau: num("1e-4"),
            gamma: num("0.95"),
            ent_coef: EntCoef::Fixed { value: num("1e-4") },
            target_entropy: TargetEntropy::Value { value: num("-9") },
            batch_size: 256,
            buffer_size: 1_000_000,
            learning_starts: 1000,
            train_freq: 2,
            gradient_steps: 3,
            hidden: vec![64, 32],
            n_step: 3,
            critic_layer_norm: true,
            script: Some(crate::plan::Script::Lift),
            demos: 10,
            demo_ratio: Some(num("0.25")),
            demo_bc: None,
            scripted_starts: None,
        };
        let c = sac_config(&p);
        assert_eq!(c.learning_rate, 1e-5);
        assert_eq!(c.tau, 1e-4);
        assert_eq!(c.gamma, 0.95);
        assert_eq!(c.ent_coef, EntCoefConfig::Fixed(1e-4));
        assert_eq!(c.target_entropy, Some(-9.0));
        assert_eq!(
            (c.batch_size, c.buffer_size, c.learning_starts),
            (256, 1_000_000, 1000)
        );
        assert_eq!((c.train_freq, c.gradient_steps), (2, 3));
        assert_eq!(c.n_step, 3);
        assert!(c.critic_layer_norm);
        assert_eq!(c.demo_ratio, 0.25);
        assert_eq!(c.hidden, vec![64, 32]);

        let auto = Params {
            ent_coef: EntCoef::Auto { init: num("0.5") },
            target_entropy: TargetEntropy::Auto,
            ..p
        };
        let c = sac_config(&auto);
        assert_eq!(c.ent_coef, EntCoefConfig::Auto { init: 0.5 });
        assert_eq!(c.target_entropy, None);
    }
}
