//! Tessellation settings: defaults and per-part rules matched by name or assembly path, from the
//! command line (`--part 'bolt*=chord:0.01mm,angle:10'`) or a TOML file (`--settings`).
//!
//! A part's options are resolved from the [`Quality::Medium`] preset, then the defaults, then
//! every rule whose pattern matches the part, least specific first, so that the most specific
//! match decides each value it sets. A pattern that starts with `/` matches the part's assembly
//! paths (`/top/sub/bolt`, one per placed instance; `*` stays within one level, `**` crosses
//! levels); any other pattern matches the part's name. Patterns are globs (`*`, `?`, `[abc]`,
//! `{a,b}`). Path patterns are more specific than name patterns; among patterns of one kind, the
//! one with more literal characters is more specific; at equal specificity the later rule wins.

use mesher::{Chord, MeshOptions, Quality};
use serde::Deserialize;

/// A length as given: in the file's unit, or in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Length {
    /// In the model's unit.
    Model(f64),
    /// In metres.
    Metres(f64),
}

impl Length {
    /// The length in model units, for a model whose unit is `unit_in_metres` metres.
    pub fn in_model(self, unit_in_metres: f64) -> f64 {
        match self {
            Length::Model(v) => v,
            Length::Metres(m) => m / unit_in_metres,
        }
    }

    /// Parses `0.05mm`, `2.5E-2`, `1 in`: a positive number with an optional unit (mm, cm, m,
    /// in); a bare number is in the file's unit.
    pub fn parse(s: &str) -> Result<Length, SettingsError> {
        let bad = |why: &str| SettingsError::Value(format!("{s:?}: {why}"));
        let t = s.trim();
        // A known unit suffix, so that exponents (`1e-3mm`, `2.5E-2`) stay with the number.
        let unit = ["mm", "cm", "in", "m"].into_iter().find(|u| t.ends_with(u) && !t.ends_with(&format!("e{u}")));
        let (num, unit) = match unit {
            Some(u) => (&t[..t.len() - u.len()], u),
            None if t.ends_with(|c: char| c.is_ascii_alphabetic()) => {
                let i = t.rfind(|c: char| !c.is_ascii_alphabetic()).map_or(0, |i| i + 1);
                (&t[..i], &t[i..])
            }
            None => (t, ""),
        };
        let v: f64 = num.trim().parse().map_err(|_| bad("not a length (like 0.05mm or 0.1)"))?;
        if !(v.is_finite() && v > 0.0) {
            return Err(bad("a length must be positive"));
        }
        if unit.is_empty() {
            return Ok(Length::Model(v));
        }
        let m = unit_in_metres(unit.trim()).ok_or_else(|| bad("unknown unit (mm, cm, m, in)"))?;
        Ok(Length::Metres(v * m))
    }
}

/// Metres per unit name (mm, cm, m, in).
pub fn unit_in_metres(unit: &str) -> Option<f64> {
    Some(match unit {
        "mm" => 1e-3,
        "cm" => 1e-2,
        "m" => 1.0,
        "in" => 0.0254,
        _ => return None,
    })
}

/// A chord as given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ChordSetting {
    /// An absolute length.
    Length(Length),
    /// A fraction of the part's bounding-box diagonal.
    Relative(f64),
}

/// Values a rule (or the defaults) sets; `None` leaves the value to the less specific layers.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PartSettings {
    /// A preset for chord and angle, applied before this layer's own chord and angle.
    pub quality: Option<Quality>,
    /// Chordal deflection.
    pub chord: Option<ChordSetting>,
    /// Largest angle between neighbouring normals, radians.
    pub angle: Option<f64>,
    /// Longest triangle edge.
    pub max_edge: Option<Length>,
    /// Normals split at edges sharper than this, radians.
    pub crease_angle: Option<f64>,
    /// A UV atlas for the part (when the conversion makes UVs at all).
    pub uv: Option<bool>,
}

impl PartSettings {
    /// Parses `chord:0.01mm,angle:10` (keys: quality, chord, chord_rel, angle, max_edge,
    /// crease, uv; angles in degrees, uv on or off).
    pub fn parse_list(s: &str) -> Result<PartSettings, SettingsError> {
        let mut out = PartSettings::default();
        for kv in s.split(',').map(str::trim).filter(|kv| !kv.is_empty()) {
            let (k, v) = kv
                .split_once(':')
                .or_else(|| kv.split_once('='))
                .ok_or_else(|| SettingsError::Value(format!("{kv:?}: expected key:value")))?;
            out.set(k.trim(), v.trim())?;
        }
        Ok(out)
    }

    /// Sets one value from its text form.
    fn set(&mut self, key: &str, value: &str) -> Result<(), SettingsError> {
        let number = |v: &str| -> Result<f64, SettingsError> {
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| SettingsError::Value(format!("{key}: {v:?} is not a number")))
        };
        match key {
            "quality" => self.quality = Some(parse_quality(value)?),
            "chord" => self.chord = Some(ChordSetting::Length(Length::parse(value)?)),
            "chord_rel" | "chord-rel" => self.chord = Some(ChordSetting::Relative(number(value)?)),
            "angle" => self.angle = Some(number(value)?.to_radians()),
            "max_edge" | "max-edge" => self.max_edge = Some(Length::parse(value)?),
            "crease" => self.crease_angle = Some(number(value)?.to_radians()),
            "uv" => {
                self.uv = Some(match value {
                    "on" | "true" | "atlas" => true,
                    "off" | "false" => false,
                    _ => return Err(SettingsError::Value(format!("uv: {value:?} (on or off)"))),
                })
            }
            _ => {
                return Err(SettingsError::Value(format!(
                    "unknown setting {key:?} (quality, chord, chord_rel, angle, max_edge, crease, uv)"
                )))
            }
        }
        Ok(())
    }

    /// This layer applied over `o`.
    fn apply(&self, o: &mut MeshOptions, unit_in_metres: f64) {
        if let Some(q) = self.quality {
            let p = MeshOptions::preset(q);
            o.chord = p.chord;
            o.angle = p.angle;
        }
        match self.chord {
            Some(ChordSetting::Length(l)) => o.chord = Chord::Absolute(l.in_model(unit_in_metres)),
            Some(ChordSetting::Relative(r)) => o.chord = Chord::Relative(r),
            None => {}
        }
        if let Some(a) = self.angle {
            o.angle = a;
        }
        if let Some(m) = self.max_edge {
            o.max_edge = Some(m.in_model(unit_in_metres));
        }
        if let Some(c) = self.crease_angle {
            o.crease_angle = c;
        }
    }
}

fn parse_quality(s: &str) -> Result<Quality, SettingsError> {
    Ok(match s.trim().to_ascii_lowercase().as_str() {
        "low" => Quality::Low,
        "medium" => Quality::Medium,
        "high" => Quality::High,
        "max" => Quality::Max,
        other => return Err(SettingsError::Value(format!("quality {other:?}: use low, medium, high or max"))),
    })
}

/// A per-part rule: a pattern and what it sets.
#[derive(Clone, Debug, PartialEq)]
pub struct Rule {
    /// A glob on the part name, or on its assembly paths when it starts with `/`.
    pub pattern: String,
    /// What it sets.
    pub settings: PartSettings,
}

impl Rule {
    /// Parses `PATTERN=key:value,...` (the `--part` flag).
    pub fn parse(s: &str) -> Result<Rule, SettingsError> {
        let (pattern, list) =
            s.rsplit_once('=').ok_or_else(|| SettingsError::Value(format!("{s:?}: expected PATTERN=key:value,...")))?;
        if pattern.trim().is_empty() {
            return Err(SettingsError::Value(format!("{s:?}: the pattern is empty")));
        }
        Ok(Rule { pattern: pattern.trim().to_string(), settings: PartSettings::parse_list(list)? })
    }
}

/// Why settings could not be used.
#[derive(Debug, thiserror::Error)]
pub enum SettingsError {
    /// A value is malformed.
    #[error("{0}")]
    Value(String),
    /// A pattern is not a valid glob.
    #[error("pattern {pattern:?}: {reason}")]
    Pattern {
        /// The pattern.
        pattern: String,
        /// Why.
        reason: String,
    },
    /// The settings file is not valid.
    #[error("settings file: {0}")]
    File(String),
}

/// Defaults and per-part rules.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Settings {
    /// What every part gets unless a rule says otherwise.
    pub defaults: PartSettings,
    /// Rules in the order given.
    pub rules: Vec<Rule>,
    /// Forced UV chart merges and splits.
    pub uv_charts: Vec<ChartRule>,
}

/// Whether a [`ChartRule`] merges faces into one chart or keeps them apart.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChartRuleKind {
    /// The faces are charted together: one chart where they meet (split again only where the
    /// distortion bound requires it).
    Merge,
    /// The faces keep a chart each, whatever merge rule covers them.
    Split,
}

/// A forced UV chart layout for faces of the parts a pattern matches (the `[[uv.merge]]` and
/// `[[uv.split]]` tables of the settings file). By default every B-rep face is its own chart.
#[derive(Clone, Debug, PartialEq)]
pub struct ChartRule {
    /// Merge or split.
    pub kind: ChartRuleKind,
    /// A pattern like a [`Rule`]'s: the part name, or its assembly paths when it starts with `/`.
    pub pattern: String,
    /// The faces' STEP entity ids (`#123` is 123); empty: every face of the part.
    pub faces: Vec<u64>,
}

/// The chart layout a part resolved to.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct UvLayout {
    /// Per matching merge rule, in order, its faces (`None`: every face of the part).
    merges: Vec<Option<std::collections::BTreeSet<u64>>>,
    split_all: bool,
    split: std::collections::BTreeSet<u64>,
}

impl UvLayout {
    /// The merge group of a face (by its STEP entity id): the first matching merge rule that
    /// lists it or covers every face, unless a split rule lists it. Faces of one group are
    /// charted together; `None`: the face is a chart of its own.
    pub fn merge_group(&self, face: u64) -> Option<usize> {
        if self.split_all || self.split.contains(&face) {
            return None;
        }
        self.merges.iter().position(|m| m.as_ref().is_none_or(|set| set.contains(&face)))
    }

    fn add(&mut self, rule: &ChartRule) {
        let faces = (!rule.faces.is_empty()).then(|| rule.faces.iter().copied().collect());
        match rule.kind {
            ChartRuleKind::Merge => self.merges.push(faces),
            ChartRuleKind::Split => match faces {
                None => self.split_all = true,
                Some(f) => self.split.extend(f),
            },
        }
    }
}

/// What a part resolved to.
#[derive(Clone, Debug, PartialEq)]
pub struct Resolved {
    /// The mesh options.
    pub mesh: MeshOptions,
    /// The patterns of the rules that matched, least specific first (the last one decided).
    pub rules: Vec<String>,
    /// Whether the part gets a UV atlas (default yes).
    pub uv: bool,
    /// Its forced chart merges and splits.
    pub uv_layout: UvLayout,
}

/// A rule's pattern, compiled.
struct Matcher {
    glob: globset::GlobMatcher,
    on_paths: bool,
    specificity: (bool, usize),
}

/// The literal characters of a glob: not `*` or `?`, nothing inside `[...]` or `{...}`, and an
/// escaped character (`\x`) once.
fn literal_chars(pattern: &str) -> usize {
    let (mut n, mut depth, mut escaped) = (0usize, 0usize, false);
    for c in pattern.chars() {
        if escaped {
            escaped = false;
            n += usize::from(depth == 0);
            continue;
        }
        match c {
            '\\' => escaped = true,
            '[' | '{' => depth += 1,
            ']' | '}' => depth = depth.saturating_sub(1),
            '*' | '?' => {}
            _ => n += usize::from(depth == 0),
        }
    }
    n
}

impl Matcher {
    fn new(pattern: &str) -> Result<Matcher, SettingsError> {
        let on_paths = pattern.starts_with('/');
        let glob = globset::GlobBuilder::new(pattern)
            .literal_separator(on_paths)
            .build()
            .map_err(|e| SettingsError::Pattern { pattern: pattern.to_string(), reason: e.kind().to_string() })?
            .compile_matcher();
        let literal = literal_chars(pattern);
        Ok(Matcher { glob, on_paths, specificity: (on_paths, literal) })
    }

    fn matches(&self, name: &str, paths: &[String]) -> bool {
        if self.on_paths {
            paths.iter().any(|p| self.glob.is_match(p))
        } else {
            self.glob.is_match(name)
        }
    }
}

/// Settings with their patterns compiled, ready to resolve parts.
pub struct Resolver<'a> {
    settings: &'a Settings,
    matchers: Vec<Matcher>,
    chart_matchers: Vec<Matcher>,
    unit_in_metres: f64,
    /// Chords multiplied by this (a level of detail); angles by its square root, at most 60°.
    scale: f64,
}

/// The largest angle a level of detail's scaling gives, radians.
const LOD_MAX_ANGLE: f64 = std::f64::consts::FRAC_PI_3;

impl<'a> Resolver<'a> {
    /// Compiles the patterns; `unit_in_metres` is the model's unit, for lengths given in metres.
    pub fn new(settings: &'a Settings, unit_in_metres: f64) -> Result<Resolver<'a>, SettingsError> {
        let matchers = settings.rules.iter().map(|r| Matcher::new(&r.pattern)).collect::<Result<_, _>>()?;
        let chart_matchers = settings.uv_charts.iter().map(|r| Matcher::new(&r.pattern)).collect::<Result<_, _>>()?;
        Ok(Resolver { settings, matchers, chart_matchers, unit_in_metres, scale: 1.0 })
    }

    /// The same resolver for a coarser level of detail: every chord (absolute or relative, in
    /// the defaults and in the rules) times `scale`, every angle times √scale up to 60° — on a
    /// circle the sag of a segment grows as the square of its angle, so the two bounds stay in
    /// proportion.
    pub fn with_scale(mut self, scale: f64) -> Resolver<'a> {
        self.scale = scale;
        self
    }

    /// The options of a part with this name and these assembly paths.
    pub fn resolve(&self, name: &str, paths: &[String]) -> Resolved {
        let mut o = MeshOptions::preset(Quality::Medium);
        self.settings.defaults.apply(&mut o, self.unit_in_metres);
        let mut hits: Vec<usize> =
            (0..self.matchers.len()).filter(|&i| self.matchers[i].matches(name, paths)).collect();
        // Stable: equal specificity keeps the given order, so the later rule applies last.
        hits.sort_by_key(|&i| self.matchers[i].specificity);
        for &i in &hits {
            self.settings.rules[i].settings.apply(&mut o, self.unit_in_metres);
        }
        if self.scale != 1.0 {
            o.chord = match o.chord {
                Chord::Absolute(c) => Chord::Absolute(c * self.scale),
                Chord::Relative(r) => Chord::Relative(r * self.scale),
            };
            o.angle = (o.angle * self.scale.sqrt()).min(LOD_MAX_ANGLE.max(o.angle));
        }
        let uv = hits.iter().rev().find_map(|&i| self.settings.rules[i].settings.uv).or(self.settings.defaults.uv);
        let mut uv_layout = UvLayout::default();
        for (r, m) in self.settings.uv_charts.iter().zip(&self.chart_matchers) {
            if m.matches(name, paths) {
                uv_layout.add(r);
            }
        }
        Resolved {
            mesh: o,
            rules: hits.iter().map(|&i| self.settings.rules[i].pattern.clone()).collect(),
            uv: uv.unwrap_or(true),
            uv_layout,
        }
    }
}

/// The settings file (TOML), as documented in the README.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct FileSettings {
    #[serde(default)]
    defaults: FileLayer,
    #[serde(default)]
    part: Vec<FileRule>,
    #[serde(default)]
    uv: FileUv,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct FileUv {
    #[serde(default)]
    merge: Vec<FileChartRule>,
    #[serde(default)]
    split: Vec<FileChartRule>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileChartRule {
    #[serde(rename = "match")]
    pattern: String,
    #[serde(default)]
    faces: Vec<u64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct FileLayer {
    quality: Option<String>,
    chord: Option<toml::Value>,
    chord_rel: Option<f64>,
    angle: Option<f64>,
    max_edge: Option<toml::Value>,
    crease: Option<f64>,
    uv: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileRule {
    #[serde(rename = "match")]
    pattern: String,
    #[serde(flatten)]
    layer: FileLayer,
}

impl FileLayer {
    fn to_settings(&self) -> Result<PartSettings, SettingsError> {
        let mut s = PartSettings::default();
        let text = |v: &toml::Value| match v {
            toml::Value::String(s) => Ok(s.clone()),
            toml::Value::Float(f) => Ok(f.to_string()),
            toml::Value::Integer(i) => Ok(i.to_string()),
            other => Err(SettingsError::File(format!("{other} is not a length"))),
        };
        if let Some(q) = &self.quality {
            s.set("quality", q)?;
        }
        if let Some(c) = &self.chord {
            s.set("chord", &text(c)?)?;
        }
        if self.chord.is_some() && self.chord_rel.is_some() {
            return Err(SettingsError::File("chord and chord_rel are alternatives: give one".into()));
        }
        if let Some(r) = self.chord_rel {
            s.set("chord_rel", &r.to_string())?;
        }
        if let Some(a) = self.angle {
            s.set("angle", &a.to_string())?;
        }
        if let Some(m) = &self.max_edge {
            s.set("max_edge", &text(m)?)?;
        }
        if let Some(c) = self.crease {
            s.set("crease", &c.to_string())?;
        }
        s.uv = self.uv;
        Ok(s)
    }
}

impl Settings {
    /// Checks every value: the defaults alone and each rule over them must give valid mesh
    /// options (a positive chord, an angle in (0, 90°], ...).
    pub fn validate(&self) -> Result<(), SettingsError> {
        let mut base = MeshOptions::preset(Quality::Medium);
        self.defaults.apply(&mut base, 1.0);
        base.validate().map_err(|e| SettingsError::Value(format!("defaults: {e}")))?;
        for r in &self.rules {
            Matcher::new(&r.pattern)?;
            let mut o = base;
            r.settings.apply(&mut o, 1.0);
            o.validate().map_err(|e| SettingsError::Value(format!("rule {:?}: {e}", r.pattern)))?;
        }
        Ok(())
    }

    /// Parses a settings file (TOML: a `[defaults]` table and `[[part]]` rules with `match`).
    pub fn from_toml(text: &str) -> Result<Settings, SettingsError> {
        let f: FileSettings = toml::from_str(text).map_err(|e| SettingsError::File(e.to_string()))?;
        let mut rules = Vec::with_capacity(f.part.len());
        for r in &f.part {
            let settings =
                r.layer.to_settings().map_err(|e| SettingsError::File(format!("[[part]] {:?}: {e}", r.pattern)))?;
            Matcher::new(&r.pattern)?;
            rules.push(Rule { pattern: r.pattern.clone(), settings });
        }
        let defaults = f.defaults.to_settings().map_err(|e| SettingsError::File(format!("[defaults]: {e}")))?;
        let mut uv_charts = Vec::new();
        for (kind, list) in [(ChartRuleKind::Merge, &f.uv.merge), (ChartRuleKind::Split, &f.uv.split)] {
            for r in list {
                Matcher::new(&r.pattern)?;
                uv_charts.push(ChartRule { kind, pattern: r.pattern.clone(), faces: r.faces.clone() });
            }
        }
        let s = Settings { defaults, rules, uv_charts };
        s.validate().map_err(|e| SettingsError::File(e.to_string()))?;
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_take_units_and_exponents() -> Result<(), SettingsError> {
        assert_eq!(Length::parse("0.05mm")?, Length::Metres(0.05e-3));
        assert_eq!(Length::parse("1e-3mm")?, Length::Metres(1e-6));
        assert_eq!(Length::parse("2.5E-2")?, Length::Model(2.5e-2));
        assert_eq!(Length::parse("2in")?, Length::Metres(2.0 * 0.0254));
        assert_eq!(Length::parse("0.5 m")?, Length::Metres(0.5));
        assert!(Length::parse("5 parsecs").is_err());
        assert!(Length::parse("-1mm").is_err());
        assert!(Length::parse("mm").is_err());
        Ok(())
    }

    #[test]
    fn the_most_specific_rule_decides() -> Result<(), SettingsError> {
        let settings = Settings {
            defaults: PartSettings::parse_list("chord:0.1")?,
            rules: vec![
                Rule::parse("bolt*=chord:0.02,angle:10")?,
                Rule::parse("bolt_m6=chord:0.01")?,
                Rule::parse("/asm/**/bolt_m6=max_edge:1mm")?,
                Rule::parse("*=crease:45,uv:off")?,
            ],
            ..Settings::default()
        };
        let r = Resolver::new(&settings, 1e-3)?;
        let paths = vec!["/asm/sub/bolt_m6".to_string()];
        let got = r.resolve("bolt_m6", &paths);
        assert_eq!(got.mesh.chord, Chord::Absolute(0.01));
        assert!((got.mesh.angle - 10f64.to_radians()).abs() < 1e-12);
        assert_eq!(got.mesh.max_edge, Some(1.0));
        assert!((got.mesh.crease_angle - 45f64.to_radians()).abs() < 1e-12);
        assert_eq!(got.rules, ["*", "bolt*", "bolt_m6", "/asm/**/bolt_m6"]);
        assert!(!got.uv);
        let other = r.resolve("plate", &["/asm/plate".to_string()]);
        assert_eq!(other.mesh.chord, Chord::Absolute(0.1));
        assert_eq!(other.rules, ["*"]);
        // Characters inside [...] and {...} are not literal: `part_12` beats `part_1[0-4]`.
        let classes = Settings {
            rules: vec![Rule::parse("part_12=chord:0.3")?, Rule::parse("part_1[0-4]=chord:0.7")?],
            ..Settings::default()
        };
        let r = Resolver::new(&classes, 1e-3)?;
        assert_eq!(r.resolve("part_12", &[]).mesh.chord, Chord::Absolute(0.3));
        assert_eq!(literal_chars("{bolt,nut}_[ab]\\*x"), 3);
        // `*` in a path pattern stays within one level.
        let one_level = Settings { rules: vec![Rule::parse("/asm/*=chord:0.5")?], ..Settings::default() };
        let r = Resolver::new(&one_level, 1e-3)?;
        assert_eq!(r.resolve("x", &["/asm/sub/x".to_string()]).rules.len(), 0);
        assert_eq!(r.resolve("x", &["/asm/x".to_string()]).rules.len(), 1);
        Ok(())
    }

    #[test]
    fn levels_scale_chords_and_angles() -> Result<(), SettingsError> {
        let settings = Settings { defaults: PartSettings::parse_list("chord:0.05mm,angle:20")?, ..Settings::default() };
        let r = Resolver::new(&settings, 1e-3)?.with_scale(4.0);
        let got = r.resolve("p", &[]);
        match got.mesh.chord {
            Chord::Absolute(c) => assert!((c - 0.2).abs() < 1e-12),
            other => panic!("{other:?}"),
        }
        assert!((got.mesh.angle - 40f64.to_radians()).abs() < 1e-12);
        let r = Resolver::new(&settings, 1e-3)?.with_scale(100.0);
        assert!((r.resolve("p", &[]).mesh.angle - 60f64.to_radians()).abs() < 1e-12);
        Ok(())
    }

    #[test]
    fn settings_files_parse_and_reject_mistakes() -> Result<(), SettingsError> {
        let s = Settings::from_toml(
            r#"
            [defaults]
            quality = "high"
            chord = "0.05mm"

            [[part]]
            match = "bolt*"
            chord = 0.01
            angle = 10

            [[part]]
            match = "/top/**"
            quality = "low"
            "#,
        )?;
        assert_eq!(s.defaults.quality, Some(Quality::High));
        assert_eq!(s.defaults.chord, Some(ChordSetting::Length(Length::Metres(0.05e-3))));
        assert_eq!(s.rules.len(), 2);
        assert_eq!(s.rules[0].settings.chord, Some(ChordSetting::Length(Length::Model(0.01))));
        assert!(Settings::from_toml("[defaults]\nchrod = 1").is_err());
        let charts = Settings::from_toml(
            "[[uv.merge]]\nmatch = \"bracket*\"\n\n[[uv.merge]]\nmatch = \"plate\"\nfaces = [12, 15]\n\n[[uv.split]]\nmatch = \"*\"\nfaces = [15]\n",
        )?;
        let r = Resolver::new(&charts, 1e-3)?;
        let plate = r.resolve("plate", &[]).uv_layout;
        assert_eq!([12, 15, 13].map(|f| plate.merge_group(f)), [Some(0), None, None]);
        let bracket = r.resolve("bracket_a", &[]).uv_layout;
        assert_eq!([13, 15].map(|f| bracket.merge_group(f)), [Some(0), None]);
        // Two merge rules are two groups.
        let two = Settings::from_toml(
            "[[uv.merge]]\nmatch = \"*\"\nfaces = [1, 2]\n\n[[uv.merge]]\nmatch = \"*\"\nfaces = [3, 4]\n",
        )?;
        let l = Resolver::new(&two, 1e-3)?.resolve("x", &[]).uv_layout;
        assert_eq!([1, 2, 3, 4, 5].map(|f| l.merge_group(f)), [Some(0), Some(0), Some(1), Some(1), None]);
        assert!(Settings::from_toml("[[uv.merge]]\nfaces = [1]").is_err(), "a merge needs a match");
        assert!(Settings::from_toml("[[part]]\nmatch = \"[\"\nchord = 1").is_err());
        assert!(Settings::from_toml("[[part]]\nmatch = \"a\"\nangle = \"x\"").is_err());
        assert!(Rule::parse("bolt=chord:0.01,colour:red").is_err());
        assert!(Rule::parse("=chord:1").is_err());
        assert!(Settings::from_toml("[[part]]\nmatch = \"a\"\nangle = 120").is_err(), "angle over 90°");
        let bad = Settings { rules: vec![Rule::parse("a=chord_rel:-1")?], ..Settings::default() };
        assert!(bad.validate().is_err());
        Ok(())
    }
}
