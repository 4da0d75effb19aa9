//! `params` sets (known keys, value kinds and ranges) and the `scene` block.

use super::checker::{did_you_mean, Checker};
use super::diagnostic::Label;
use super::model::{self, EntCoef, Script, TargetEntropy};
use crate::sim::ActionMode;
use crate::syntax::ast::{self, NumLit, ParamValue};
use crate::syntax::Span;

pub(crate) const PARAM_KEYS: [&str; 18] = [
    "learning_rate",
    "tau",
    "gamma",
    "ent_coef",
    "target_entropy",
    "batch_size",
    "buffer_size",
    "learning_starts",
    "train_freq",
    "gradient_steps",
    "hidden",
    "n_step",
    "critic_layer_norm",
    "script",
    "demos",
    "demo_ratio",
    "demo_bc",
    "scripted_starts",
];

const SCENE_KEYS: [&str; 4] = ["physics_hz", "skip_frame", "action", "action_rate"];

/// A whole number in `lo..=hi`, or `None`.
fn whole(n: &NumLit, lo: f64, hi: f64) -> Option<u64> {
    let v = n.num.value;
    (v.fract() == 0.0 && v >= lo && v <= hi).then_some(v as u64)
}

impl Checker<'_> {
    fn value_kind(&mut self, file: usize, key: &str, v: &ParamValue, want: &str) {
        let found = match v {
            ParamValue::Number(_) => "a number",
            ParamValue::Auto { .. } => "`auto`",
            ParamValue::List { .. } => "a list",
            ParamValue::Word(_) => "a word",
        };
        self.error(
            "kcac::params::value",
            file,
            v.span(),
            format!("`{key}` takes {want}, found {found}"),
            format!("{found} here"),
        );
    }

    /// A number in range, or an error at it with `what` as the message.
    fn number_in(
        &mut self,
        file: usize,
        key: &str,
        v: &ParamValue,
        ok: impl Fn(f64) -> bool,
        what: &str,
    ) -> Option<crate::num::Num> {
        match v {
            ParamValue::Number(n) if ok(n.num.value) => Some(n.num.clone()),
            ParamValue::Number(n) => {
                self.range(
                    file,
                    n.span,
                    &format!("`{key}` {what}, found {}", n.num.text),
                );
                None
            }
            other => {
                self.value_kind(file, key, other, "a number");
                None
            }
        }
    }

    /// A count that fits the learner's `u32` fields: a whole number from `lo` up.
    fn count_from(&mut self, file: usize, key: &str, v: &ParamValue, lo: u32) -> Option<u32> {
        self.whole_in(
            file,
            key,
            v,
            lo as f64,
            u32::MAX as f64,
            &format!("must be a whole number ≥ {lo}"),
        )
        .map(|x| x as u32)
    }

    fn whole_in(
        &mut self,
        file: usize,
        key: &str,
        v: &ParamValue,
        lo: f64,
        hi: f64,
        what: &str,
    ) -> Option<u64> {
        match v {
            ParamValue::Number(n) => match whole(n, lo, hi) {
                Some(x) => Some(x),
                None => {
                    self.range(
                        file,
                        n.span,
                        &format!("`{key}` {what}, found {}", n.num.text),
                    );
                    None
                }
            },
            other => {
                self.value_kind(file, key, other, "a whole number");
                None
            }
        }
    }

    /// `demos` and `scripted_starts` come from a scripted job, which `script` names; a
    /// `demo_ratio` or `demo_bc` without demonstrations would silently do nothing.
    fn levers_need_script(&mut self, file: usize, set: &model::ParamSet, seen: &[(&str, Span)]) {
        let at = |key: &str| seen.iter().find(|(k, _)| *k == key).map(|(_, s)| *s);
        let uses_script = set.demos.is_some_and(|n| n > 0)
            || set.scripted_starts.as_ref().is_some_and(|s| s.value > 0.0);
        if uses_script && set.script.is_none() {
            let span = at("demos")
                .filter(|_| set.demos.is_some_and(|n| n > 0))
                .or_else(|| at("scripted_starts"));
            if let Some(span) = span {
                self.error(
                    "kcac::params::script",
                    file,
                    span,
                    "demonstrations and scripted starts need the scripted job they come from"
                        .to_string(),
                    "no `script` in this set",
                )
                .help = Some("add `script grasp`, `script lift` or `script stack`".into());
            }
        }
        for key in ["demo_ratio", "demo_bc"] {
            let written = match key {
                "demo_ratio" => set.demo_ratio.is_some(),
                _ => set.demo_bc.is_some(),
            };
            let has_demos = set.demos.is_some_and(|n| n > 0);
            if has_demos || !written {
                continue;
            }
            if let Some(span) = at(key) {
                self.error(
                    "kcac::params::script",
                    file,
                    span,
                    format!("`{key}` without demonstrations has nothing to work on"),
                    "no `demos N` in this set",
                )
                .help = Some(format!(
                    "add `demos 20` (episodes of the script), or remove `{key}`"
                ));
            }
        }
    }

    pub(crate) fn params_pass(&mut self) -> Vec<model::ParamSet> {
        let mut out = Vec::new();
        for i in 0..self.params.len() {
            let d = self.params[i];
            let file = d.file;
            let mut set = model::ParamSet {
                name: d.node.name.name.clone(),
                doc: d.item.doc.clone(),
                learning_rate: None,
                tau: None,
                gamma: None,
                ent_coef: None,
                target_entropy: None,
                batch_size: None,
                buffer_size: None,
                learning_starts: None,
                train_freq: None,
                gradient_steps: None,
                hidden: None,
                n_step: None,
                critic_layer_norm: None,
                script: None,
                demos: None,
                demo_ratio: None,
                demo_bc: None,
                scripted_starts: None,
                keys: Vec::new(),
                loc: self.loc(file, d.node.name.span),
            };
            let mut seen: Vec<(&str, Span)> = Vec::new();
            let mut batch_at = None;
            let mut buffer_at = None;
            for e in &d.node.entries {
                let key = e.key.name.as_str();
                if !PARAM_KEYS.contains(&key) {
                    let help = match did_you_mean(key, &PARAM_KEYS) {
                        Some(s) => {
                            format!("did you mean `{s}`? The keys are {}", PARAM_KEYS.join(", "))
                        }
                        None => format!("the keys are {}", PARAM_KEYS.join(", ")),
                    };
                    self.error(
                        "kcac::params::unknown_key",
                        file,
                        e.key.span,
                        format!("unknown parameter `{key}`"),
                        "not a parameter",
                    )
                    .help = Some(help);
                    continue;
                }
                if let Some((_, first)) = seen.iter().find(|(k, _)| *k == key) {
                    let first = *first;
                    self.error(
                        "kcac::params::duplicate_key",
                        file,
                        e.key.span,
                        format!("`{key}` is set twice"),
                        "set again here",
                    )
                    .secondary
                    .push(Label {
                        span: first,
                        text: "first set here".into(),
                    });
                    continue;
                }
                seen.push((key, e.key.span));
                set.keys.push((key.to_string(), self.loc(file, e.span)));
                let v = &e.value;
                match key {
                    "learning_rate" => {
                        set.learning_rate =
                            self.number_in(file, key, v, |x| x > 0.0, "must be greater than 0")
                    }
                    "tau" => {
                        set.tau = self.number_in(
                            file,
                            key,
                            v,
                            |x| x > 0.0 && x <= 1.0,
                            "must be in (0, 1]",
                        )
                    }
                    "gamma" => {
                        set.gamma = self.number_in(
                            file,
                            key,
                            v,
                            |x| x > 0.0 && x < 1.0,
                            "must be in (0, 1)",
                        )
                    }
                    "ent_coef" => {
                        set.ent_coef = match v {
                            // Stable-Baselines' `auto` starts the learned coefficient at 1.
                            ParamValue::Auto { init: None, .. } => Some(EntCoef::Auto {
                                init: crate::num::Num::parse("1").expect("a valid literal"),
                            }),
                            ParamValue::Auto { init: Some(n), .. } if n.num.value > 0.0 => {
                                Some(EntCoef::Auto {
                                    init: n.num.clone(),
                                })
                            }
                            ParamValue::Auto { init: Some(n), .. } => {
                                self.range(
                                    file,
                                    n.span,
                                    &format!(
                                        "the initial `ent_coef` must be greater than 0, found {}",
                                        n.num.text
                                    ),
                                );
                                None
                            }
                            ParamValue::List { .. } | ParamValue::Word(_) => {
                                self.value_kind(
                                    file,
                                    key,
                                    v,
                                    "a number, `auto` or `auto <initial value>`",
                                );
                                None
                            }
                            ParamValue::Number(_) => self
                                .number_in(file, key, v, |x| x > 0.0, "must be greater than 0")
                                .map(|value| EntCoef::Fixed { value }),
                        }
                    }
                    "target_entropy" => {
                        set.target_entropy = match v {
                            ParamValue::Auto { init: None, .. } => Some(TargetEntropy::Auto),
                            ParamValue::Number(n) => Some(TargetEntropy::Value {
                                value: n.num.clone(),
                            }),
                            _ => {
                                self.value_kind(file, key, v, "`auto` or a number");
                                None
                            }
                        }
                    }
                    "batch_size" => {
                        set.batch_size = self.count_from(file, key, v, 1);
                        batch_at = Some(v.span());
                    }
                    "buffer_size" => {
                        set.buffer_size = self.whole_in(
                            file,
                            key,
                            v,
                            1.0,
                            9.007_199_254_740_992e15,
                            "must be a whole number ≥ 1",
                        );
                        buffer_at = Some(v.span());
                    }
                    "learning_starts" => set.learning_starts = self.count_from(file, key, v, 0),
                    "train_freq" => set.train_freq = self.count_from(file, key, v, 1),
                    "gradient_steps" => set.gradient_steps = self.count_from(file, key, v, 1),
                    "n_step" => {
                        set.n_step = self.count_from(file, key, v, 1);
                        if set.n_step.is_some_and(|n| n > 1000) {
                            self.range(file, v.span(), "`n_step` must lie in 1..=1000");
                            set.n_step = None;
                        }
                    }
                    "critic_layer_norm" => {
                        set.critic_layer_norm = match v {
                            ParamValue::Word(w) if w.name == "true" => Some(true),
                            ParamValue::Word(w) if w.name == "false" => Some(false),
                            _ => {
                                self.value_kind(file, key, v, "`true` or `false`");
                                None
                            }
                        }
                    }
                    "script" => {
                        set.script = match v {
                            ParamValue::Word(w) => match Script::from_name(&w.name) {
                                Some(s) => Some(s),
                                None => {
                                    let names: Vec<&str> =
                                        Script::ALL.iter().map(|s| s.as_str()).collect();
                                    self.error(
                                        "kcac::params::value",
                                        file,
                                        w.span,
                                        format!("there is no scripted job `{}`", w.name),
                                        "not a scripted job",
                                    )
                                    .help =
                                        Some(format!("the scripted jobs are {}", names.join(", ")));
                                    None
                                }
                            },
                            _ => {
                                self.value_kind(
                                    file,
                                    key,
                                    v,
                                    "a scripted job: grasp, lift or stack",
                                );
                                None
                            }
                        }
                    }
                    "demos" => set.demos = self.count_from(file, key, v, 0),
                    "demo_ratio" => {
                        set.demo_ratio = self.number_in(
                            file,
                            key,
                            v,
                            |x| (0.0..=1.0).contains(&x),
                            "must be in [0, 1]",
                        )
                    }
                    "demo_bc" => {
                        set.demo_bc = self.number_in(
                            file,
                            key,
                            v,
                            |x| x >= 0.0 && x.is_finite(),
                            "must be ≥ 0",
                        )
                    }
                    "scripted_starts" => {
                        set.scripted_starts = self.number_in(
                            file,
                            key,
                            v,
                            |x| (0.0..=1.0).contains(&x),
                            "must be in [0, 1]",
                        )
                    }
                    _ => {
                        set.hidden = match v {
                            ParamValue::List { items, span } => {
                                if items.is_empty() {
                                    self.range(
                                        file,
                                        *span,
                                        "`hidden` lists at least one layer width",
                                    );
                                    None
                                } else {
                                    let mut widths = Vec::new();
                                    for n in items {
                                        match whole(n, 1.0, 65536.0) {
                                            Some(w) => widths.push(w as u32),
                                            None => self.range(
                                                file,
                                                n.span,
                                                &format!("a layer width is a whole number in 1..=65536, found {}", n.num.text),
                                            ),
                                        }
                                    }
                                    (widths.len() == items.len()).then_some(widths)
                                }
                            }
                            _ => {
                                self.value_kind(
                                    file,
                                    key,
                                    v,
                                    "a list of layer widths, e.g. `[256, 256]`",
                                );
                                None
                            }
                        }
                    }
                }
            }
            self.levers_need_script(file, &set, &seen);
            if let (Some(b), Some(n), Some(bs), Some(ns)) =
                (set.batch_size, set.buffer_size, batch_at, buffer_at)
            {
                if b as u64 > n {
                    self.error(
                        "kcac::value::range",
                        file,
                        bs,
                        format!("`batch_size` {b} is larger than `buffer_size` {n}"),
                        "batch here",
                    )
                    .secondary
                    .push(Label {
                        span: ns,
                        text: "buffer here".into(),
                    });
                }
            }
            out.push(set);
        }
        out
    }

    pub(crate) fn scene(&mut self) -> model::Scene {
        let mut scene = model::Scene::default();
        if self.scenes.len() > 1 {
            for k in 1..self.scenes.len() {
                let d = self.scenes[k];
                let first = self.scenes[0];
                let mut diag = super::diagnostic::Diagnostic::error(
                    "kcac::name::duplicate",
                    "a second `scene` block",
                )
                .at(&self.files[d.file], d.node.keyword, "declared again here");
                if first.file == d.file {
                    diag = diag.with_label(first.node.keyword, "first declared here");
                } else {
                    let f = &self.files[first.file];
                    let (line, col) = f.line_col(first.node.keyword.start);
                    diag = diag.with_help(format!(
                        "the first is at {}:{line}:{col}; a program has one scene",
                        f.name()
                    ));
                }
                self.push(diag);
            }
        }
        let Some(&d) = self.scenes.first() else {
            return scene;
        };
        scene.loc = Some(self.loc(d.file, d.node.keyword));
        let mut seen: Vec<(&str, Span)> = Vec::new();
        let mut rate_at: Option<Span> = None;
        for s in &d.node.settings {
            let key = s.key.name.as_str();
            if !SCENE_KEYS.contains(&key) {
                let help = match did_you_mean(key, &SCENE_KEYS) {
                    Some(k) => {
                        format!("did you mean `{k}`? The settings are physics_hz, skip_frame, action and action_rate")
                    }
                    None => {
                        "the settings are physics_hz, skip_frame, action and action_rate".into()
                    }
                };
                self.error(
                    "kcac::scene::unknown_key",
                    d.file,
                    s.key.span,
                    format!("unknown scene setting `{key}`"),
                    "not a setting",
                )
                .help = Some(help);
                continue;
            }
            if let Some((_, first)) = seen.iter().find(|(k, _)| *k == key) {
                let first = *first;
                self.error(
                    "kcac::params::duplicate_key",
                    d.file,
                    s.key.span,
                    format!("`{key}` is set twice"),
                    "set again here",
                )
                .secondary
                .push(Label {
                    span: first,
                    text: "first set here".into(),
                });
                continue;
            }
            seen.push((key, s.key.span));
            let modes: Vec<&str> = ActionMode::ALL.iter().map(|m| m.as_str()).collect();
            let value = match (&s.value, key) {
                (ast::SettingValue::Word(w), "action") => {
                    match ActionMode::from_name(&w.name) {
                        Some(m) => scene.action = m,
                        None => {
                            let list = modes.join(", ");
                            let help = match did_you_mean(&w.name, &modes) {
                                Some(k) => format!("did you mean `{k}`? The modes are {list}"),
                                None => format!("the modes are {list}"),
                            };
                            self.error(
                                "kcac::scene::action",
                                d.file,
                                w.span,
                                format!("unknown action mode `{}`", w.name),
                                "not an action mode",
                            )
                            .help = Some(help);
                        }
                    }
                    continue;
                }
                (ast::SettingValue::Number(n), "action") => {
                    self.error(
                        "kcac::params::value",
                        d.file,
                        n.span,
                        format!("`action` is a mode name, found the number {}", n.num.text),
                        "a number",
                    )
                    .help = Some(format!("the modes are {}", modes.join(", ")));
                    continue;
                }
                (ast::SettingValue::Word(w), _) => {
                    self.error(
                        "kcac::params::value",
                        d.file,
                        w.span,
                        format!("`{key}` is a whole number, found `{}`", w.name),
                        "not a number",
                    )
                    .help = Some(format!(
                        "e.g. `{key} {}`",
                        if key == "physics_hz" { 250 } else { 10 }
                    ));
                    continue;
                }
                (ast::SettingValue::Number(n), "action_rate") => {
                    if n.num.value > 0.0 && n.num.value <= 100.0 {
                        scene.action_rate = Some(n.num.clone());
                        rate_at = Some(n.span);
                    } else {
                        self.range(
                            d.file,
                            n.span,
                            &format!(
                                "`action_rate` is a number in (0, 100], found {}",
                                n.num.text
                            ),
                        );
                    }
                    continue;
                }
                (ast::SettingValue::Number(n), _) => n,
            };
            let (hi, what) = if key == "physics_hz" {
                (100_000.0, "in 1..=100000")
            } else {
                (1000.0, "in 1..=1000")
            };
            match whole(value, 1.0, hi) {
                Some(v) if key == "physics_hz" => scene.physics_hz = v as u32,
                Some(v) => scene.skip_frame = v as u32,
                None => self.range(
                    d.file,
                    value.span,
                    &format!("`{key}` is a whole number {what}, found {}", value.num.text),
                ),
            }
        }
        if let (Some(span), false) = (rate_at, scene.action.is_delta()) {
            self.error(
                "kcac::scene::action_rate",
                d.file,
                span,
                format!(
                    "`action_rate` has no meaning with `action {}`",
                    scene.action.as_str()
                ),
                "a rate for an absolute mode",
            )
            .help = Some(
                "a rate bounds a delta mode's change per second: use `action joint_deltas` \
                 (rad/s) or `action tip_deltas` (m/s), or remove it"
                    .into(),
            );
        }
        scene
    }
}
