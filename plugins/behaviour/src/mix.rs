//! The mixer: one [`FapSource`] made of several, layered by FAP group or
//! added by the player's blending rules.
//!
//! # Precedence
//! Layers are listed bottom to top. Each layer drives only the FAPs of its
//! mask (its `groups`; all FAPs by default). For every FAP, the layers are
//! taken in order and each layer that holds a value for it acts on what the
//! layers below made:
//! - [`Blend::Layer`] (the default) replaces it: the topmost such layer
//!   wins, so `[speech: mouth, idle: eyes]` gives speech's mouth and idle
//!   life's eyes, and a layer listed later overrides an earlier one where
//!   their groups overlap;
//! - [`Blend::Add`] combines with it as the player blends FAPs: low-level
//!   FAPs (3-68) add; visemes (FAP 1) average (each frame's two viseme
//!   weights sum to one, so the average does too), the two heaviest kept;
//!   expressions (FAP 2) add their intensities (at most 63), the two
//!   strongest kept.
//!
//! A layer's value for a FAP is the one in force: the last frame at or
//! before the output time that carried the FAP (a FAP a frame does not
//! carry keeps its value, as in the player). Output frames come at the
//! mixer's rate (by default the first finite layer's).
//!
//! # Time and the end
//! To give the frame at time `t`, every layer that has not ended must have
//! sent a frame after `t` (or ended); while one is [`Pull::Pending`] short
//! of that, the mixer is `Pending`. A layer that ends keeps its last values.
//! The mixer ends by its [`EndPolicy`]: by default when every finite layer
//! has ended (a layer marked endless, such as idle life, never holds the
//! mix open); a mix of endless layers only runs until the caller stops it.

use fap_source::{Audio, FapSource, Pull, SourceError, StreamInfo};
use mpeg4_fap::{Expression, FapFrame, FapMask, Viseme};

use crate::groups;

/// How a layer acts on the layers below it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Blend {
    /// Replaces the FAPs of its mask.
    #[default]
    Layer,
    /// Adds to them by the player's blending rules.
    Add,
}

/// When the mix is over.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EndPolicy {
    /// When every layer not marked endless has ended (every layer, when
    /// all are endless).
    #[default]
    Finite,
    /// When every layer has ended.
    All,
    /// When the first layer has ended.
    First,
}

/// One source in a mix.
pub struct Layer {
    name: String,
    source: Box<dyn FapSource>,
    mask: FapMask,
    blend: Blend,
    endless: bool,
}

impl Layer {
    /// `source`, driving every FAP, replacing what is below, finite.
    /// `name` labels its errors.
    pub fn new(name: impl Into<String>, source: Box<dyn FapSource>) -> Layer {
        Layer {
            name: name.into(),
            source,
            mask: FapMask::ALL,
            blend: Blend::Layer,
            endless: false,
        }
    }

    /// Drives only the FAPs of `mask`.
    pub fn with_mask(mut self, mask: FapMask) -> Layer {
        self.mask = FapMask(mask.0 & FapMask::ALL.0);
        self
    }

    /// Acts by `blend` on the layers below.
    pub fn with_blend(mut self, blend: Blend) -> Layer {
        self.blend = blend;
        self
    }

    /// Never ends (or its end does not end the mix).
    pub fn endless(mut self, endless: bool) -> Layer {
        self.endless = endless;
        self
    }

    /// The FAPs it may drive.
    pub fn mask(&self) -> FapMask {
        self.mask
    }
}

/// The FAP values a layer has in force.
#[derive(Clone, Debug, PartialEq)]
pub struct Held {
    /// The FAPs that have had a value.
    pub mask: FapMask,
    /// Their values (`values[n - 1]` for FAP n, as in [`FapFrame`]).
    pub values: [f32; 68],
    /// FAP 1 in force.
    pub viseme: Viseme,
    /// FAP 2 in force.
    pub expression: Expression,
}

impl Default for Held {
    fn default() -> Held {
        Held {
            mask: FapMask::default(),
            values: [0.0; 68],
            viseme: Viseme::default(),
            expression: Expression::default(),
        }
    }
}

impl Held {
    /// Takes the FAPs `frame` carries within `mask`.
    pub fn apply(&mut self, frame: &FapFrame, mask: FapMask) {
        let carried = FapMask(frame.mask.0 & mask.0 & FapMask::ALL.0);
        for n in carried.iter() {
            match n {
                1 => self.viseme = frame.viseme,
                2 => self.expression = frame.expression,
                _ => self.values[n - 1] = frame.values[n - 1],
            }
        }
        self.mask.0 |= carried.0;
    }

    /// Low-level FAP `n`'s value in force (0 before any).
    pub fn value(&self, n: usize) -> f32 {
        if self.mask.contains(n) && n >= 3 {
            self.values[n - 1]
        } else {
            0.0
        }
    }
}

struct Slot {
    layer: Layer,
    held: Held,
    ahead: Option<FapFrame>,
    ended: bool,
    last_time: Option<i64>,
}

impl Slot {
    /// Over at `t`: ended, and its last frame (if any) before `t`.
    fn over_at(&self, t: i64) -> bool {
        self.ended && self.ahead.is_none() && self.last_time.is_none_or(|l| l < t)
    }
}

/// The mixer's options.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MixOptions {
    /// Output frames a second (default: the first finite layer's rate).
    pub fps: Option<f64>,
    /// When the mix is over.
    pub end: EndPolicy,
}

/// Layers of sources as one [`FapSource`] (see the module docs for the
/// precedence).
pub struct Mixer {
    slots: Vec<Slot>,
    fps_num: u32,
    fps_den: u32,
    end: EndPolicy,
    frame: u64,
    done: bool,
}

/// The most layers a mix takes.
pub const MAX_LAYERS: usize = 64;

impl Mixer {
    /// The mix of `layers` (bottom first).
    pub fn new(layers: Vec<Layer>, options: MixOptions) -> Result<Mixer, SourceError> {
        if layers.is_empty() || layers.len() > MAX_LAYERS {
            return Err(SourceError::InvalidConfig(format!(
                "`layers`: give 1..={MAX_LAYERS} layers, not {}",
                layers.len()
            )));
        }
        let (fps_num, fps_den) = match options.fps {
            Some(fps) => StreamInfo::fps_fraction(fps)
                .filter(|_| fps <= 1000.0)
                .ok_or_else(|| {
                    SourceError::InvalidConfig(format!("`fps` {fps} is not in (0, 1000]"))
                })?,
            None => {
                let first = layers.iter().find(|l| !l.endless).unwrap_or(&layers[0]);
                let info = first.source.info();
                (info.fps_num.max(1), info.fps_den.max(1))
            }
        };
        Ok(Mixer {
            slots: layers
                .into_iter()
                .map(|layer| Slot {
                    layer,
                    held: Held::default(),
                    ahead: None,
                    ended: false,
                    last_time: None,
                })
                .collect(),
            fps_num,
            fps_den,
            end: options.end,
            frame: 0,
            done: false,
        })
    }

    fn time_of(&self, frame: u64) -> i64 {
        (u128::from(frame) * 1_000_000 * u128::from(self.fps_den) / u128::from(self.fps_num))
            .min(i64::MAX as u128) as i64
    }

    fn over(&self, t: i64) -> bool {
        let over = |s: &Slot| s.over_at(t);
        match self.end {
            EndPolicy::All => self.slots.iter().all(over),
            EndPolicy::First => over(&self.slots[0]),
            EndPolicy::Finite => {
                if self.slots.iter().all(|s| s.layer.endless) {
                    self.slots.iter().all(over)
                } else {
                    self.slots.iter().filter(|s| !s.layer.endless).all(over)
                }
            }
        }
    }

    /// The values each layer has in force (bottom first), for inspection.
    pub fn held(&self) -> impl Iterator<Item = &Held> {
        self.slots.iter().map(|s| &s.held)
    }
}

/// The output frame at `time_us` from layers' held values, by the
/// precedence of the module docs.
pub fn compose<'a>(
    time_us: i64,
    layers: impl IntoIterator<Item = (&'a Held, FapMask, Blend)>,
) -> FapFrame {
    let mut out = FapFrame {
        time_us,
        ..FapFrame::default()
    };
    for (held, mask, blend) in layers {
        let carried = FapMask(held.mask.0 & mask.0);
        for n in carried.iter() {
            let present = out.mask.contains(n);
            match (n, blend) {
                (1, Blend::Add) if present => out.viseme = add_visemes(out.viseme, held.viseme),
                (2, Blend::Add) if present => {
                    out.expression = add_expressions(out.expression, held.expression)
                }
                (1, _) => out.viseme = held.viseme,
                (2, _) => out.expression = held.expression,
                (_, Blend::Add) if present => out.values[n - 1] += held.values[n - 1],
                _ => out.values[n - 1] = held.values[n - 1],
            }
        }
        out.mask.0 |= carried.0;
    }
    out
}

/// The two heaviest of `weights` (viseme or expression number, weight).
fn top_two(weights: &[(u8, f32)]) -> [(u8, f32); 2] {
    let mut merged: Vec<(u8, f32)> = Vec::with_capacity(4);
    for &(k, w) in weights {
        match merged.iter_mut().find(|(m, _)| *m == k) {
            Some((_, acc)) => *acc += w,
            None => merged.push((k, w)),
        }
    }
    // Heaviest first; ties by number, so the result does not depend on order.
    merged.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    [
        merged.first().copied().unwrap_or((0, 0.0)),
        merged.get(1).copied().unwrap_or((0, 0.0)),
    ]
}

fn add_visemes(a: Viseme, b: Viseme) -> Viseme {
    let w = |v: Viseme| {
        let x = f32::from(v.blend.min(63)) / 63.0;
        [(v.select1, x * 0.5), (v.select2, (1.0 - x) * 0.5)]
    };
    let [wa, wb] = [w(a), w(b)];
    let [(s1, w1), (s2, w2)] = top_two(&[wa[0], wa[1], wb[0], wb[1]]);
    let total = w1 + w2;
    let blend = if total > 0.0 {
        (63.0 * w1 / total).round() as u8
    } else {
        63
    };
    Viseme {
        select1: s1,
        select2: s2,
        blend,
        def: a.def || b.def,
    }
}

fn add_expressions(a: Expression, b: Expression) -> Expression {
    let w = |e: Expression| {
        [
            (e.select1, f32::from(e.intensity1)),
            (e.select2, f32::from(e.intensity2)),
        ]
    };
    let [wa, wb] = [w(a), w(b)];
    let [(s1, i1), (s2, i2)] = top_two(&[wa[0], wa[1], wb[0], wb[1]]);
    Expression {
        select1: s1,
        intensity1: i1.min(63.0) as u8,
        select2: s2,
        intensity2: i2.min(63.0) as u8,
        init_face: a.init_face || b.init_face,
        def: a.def || b.def,
    }
}

fn labelled(name: &str, e: SourceError) -> SourceError {
    match e {
        SourceError::Malformed(c) => SourceError::Malformed(format!("layer {name}: {c}").into()),
        SourceError::Failed(c) => SourceError::Failed(format!("layer {name}: {c}").into()),
        SourceError::InvalidConfig(m) => SourceError::InvalidConfig(format!("layer {name}: {m}")),
        other => other,
    }
}

impl FapSource for Mixer {
    fn info(&self) -> StreamInfo {
        let finite: Vec<&Slot> = match self.end {
            EndPolicy::First => vec![&self.slots[0]],
            EndPolicy::All => self.slots.iter().collect(),
            EndPolicy::Finite => {
                let f: Vec<&Slot> = self.slots.iter().filter(|s| !s.layer.endless).collect();
                if f.is_empty() {
                    self.slots.iter().collect()
                } else {
                    f
                }
            }
        };
        let duration_us = finite
            .iter()
            .map(|s| {
                (!s.layer.endless)
                    .then(|| s.layer.source.info().duration_us)
                    .flatten()
            })
            .try_fold(0i64, |m, d| d.map(|d| m.max(d)));
        StreamInfo {
            fps_num: self.fps_num,
            fps_den: self.fps_den,
            duration_us,
        }
    }

    fn pull(&mut self) -> Result<Pull, SourceError> {
        if self.done {
            return Ok(Pull::End);
        }
        let t = self.time_of(self.frame);
        for slot in &mut self.slots {
            loop {
                if let Some(a) = slot.ahead {
                    if a.time_us > t {
                        break;
                    }
                    slot.held.apply(&a, slot.layer.mask);
                    slot.last_time = Some(a.time_us);
                    slot.ahead = None;
                }
                if slot.ended {
                    break;
                }
                match slot
                    .layer
                    .source
                    .pull()
                    .map_err(|e| labelled(&slot.layer.name, e))?
                {
                    Pull::Frame(f) => slot.ahead = Some(f),
                    Pull::Pending => return Ok(Pull::Pending),
                    Pull::End => slot.ended = true,
                }
            }
        }
        if self.over(t) {
            self.done = true;
            return Ok(Pull::End);
        }
        self.frame += 1;
        Ok(Pull::Frame(compose(
            t,
            self.slots
                .iter()
                .map(|s| (&s.held, s.layer.mask, s.layer.blend)),
        )))
    }

    fn seek(&mut self, time_us: i64) -> Result<(), SourceError> {
        for slot in &mut self.slots {
            // Each layer from the start, then forward: values in force at
            // the time need the frames before it.
            slot.layer
                .source
                .seek(0)
                .map_err(|e| labelled(&slot.layer.name, e))?;
            slot.held = Held::default();
            slot.ahead = None;
            slot.ended = false;
            slot.last_time = None;
        }
        let t = time_us.max(0) as u128;
        let per = 1_000_000 * u128::from(self.fps_den);
        self.frame = (t * u128::from(self.fps_num))
            .div_ceil(per)
            .min(u128::from(u64::MAX)) as u64;
        self.done = false;
        Ok(())
    }

    fn audio(&mut self) -> Result<Option<Audio>, SourceError> {
        // The first layer with sound gives it.
        for slot in &mut self.slots {
            if let Some(a) = slot
                .layer
                .source
                .audio()
                .map_err(|e| labelled(&slot.layer.name, e))?
            {
                return Ok(Some(a));
            }
        }
        Ok(None)
    }
}

/// The mixer's configuration, as `facekit play --source mix --config`
/// gives it.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MixConfig {
    /// The layers, bottom first.
    pub layers: Vec<LayerConfig>,
    /// Output frames a second.
    #[serde(default)]
    pub fps: Option<f64>,
    /// When the mix is over.
    #[serde(default)]
    pub end: EndPolicy,
}

/// One layer of a [`MixConfig`].
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LayerConfig {
    /// The source's name (the host resolves it).
    pub source: String,
    /// The source's own configuration.
    #[serde(default)]
    pub config: Option<serde_json::Value>,
    /// The FAP groups it drives ([`groups::mask_of`]); all by default.
    #[serde(default)]
    pub groups: Option<Vec<String>>,
    /// How it acts on the layers below.
    #[serde(default)]
    pub blend: Blend,
    /// Whether it never ends (default: the host's choice for the source).
    #[serde(default)]
    pub endless: Option<bool>,
}

impl MixConfig {
    /// Parses and checks a configuration: 1..=[`MAX_LAYERS`] layers, known
    /// group names.
    pub fn parse(json: &str) -> Result<MixConfig, SourceError> {
        let config: MixConfig =
            serde_json::from_str(json).map_err(|e| SourceError::InvalidConfig(e.to_string()))?;
        if config.layers.is_empty() || config.layers.len() > MAX_LAYERS {
            return Err(SourceError::InvalidConfig(format!(
                "`layers`: give 1..={MAX_LAYERS} layers, not {}",
                config.layers.len()
            )));
        }
        for (i, l) in config.layers.iter().enumerate() {
            l.mask()
                .map_err(|e| SourceError::InvalidConfig(format!("layers[{i}].groups: {e}")))?;
        }
        Ok(config)
    }
}

impl LayerConfig {
    /// The FAPs of its `groups`.
    pub fn mask(&self) -> Result<FapMask, groups::UnknownGroup> {
        match &self.groups {
            None => Ok(FapMask::ALL),
            Some(g) => groups::mask_of_all(g),
        }
    }

    /// The layer of `source` as this configuration says; `endless_default`
    /// when the configuration does not say.
    pub fn layer(
        &self,
        source: Box<dyn FapSource>,
        endless_default: bool,
    ) -> Result<Layer, SourceError> {
        let mask = self
            .mask()
            .map_err(|e| SourceError::InvalidConfig(e.to_string()))?;
        Ok(Layer::new(self.source.clone(), source)
            .with_mask(mask)
            .with_blend(self.blend)
            .endless(self.endless.unwrap_or(endless_default)))
    }
}
