//! The terrain spec (TOML).

use super::{Flat, FrictionPatch, Ground, HeightField, PatchMask, Slope, Terrain};
use crate::contact::rft::{self, Granular};
use crate::contact::{ContactModel, Coulomb};
use serde::Deserialize;
use wormesh_core::error::{check_range, SpecError};

/// Default Coulomb friction coefficient (assumption: plastic on a hard floor).
pub const DEFAULT_FRICTION: f64 = 0.5;
/// Default contact stiffness per contact point, N/mm (assumption; see docs/simulation.md).
pub const DEFAULT_STIFFNESS_N_PER_MM: f64 = 20.0;
/// Default contact damping per contact point, N s/m (inertial mode).
pub const DEFAULT_DAMPING_N_S_PER_M: f64 = 40.0;
/// Default slip-velocity scale of the inertial mode's regularised friction, mm/s.
pub const DEFAULT_SLIP_SCALE_MM_S: f64 = 0.01;

/// The terrain spec as written in TOML; every field optional.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerrainSpec {
    /// `flat` (the default: the plane z = 0), `slope` (a plane at `angle_deg` to the
    /// horizontal, rising towards `uphill_deg`), `heightfield` (a CSV grid of heights,
    /// `file`, `cell_mm`, `origin_mm`) or `gravel` (rough ground generated from `seed`,
    /// `rms_mm`, `correlation_mm`, `size_mm`, `cell_mm`): Coulomb friction,
    /// spring-damper contacts; or `granular` (level ground of a granular medium,
    /// `medium` or `zeta_n_per_cm3`: resistive force theory, [`crate::contact::rft`]).
    pub kind: Option<String>,
    /// Granular ground (or a granular slope, with `kind = "slope"`): a medium preset
    /// ([`crate::contact::rft::MEDIA`]: `poppy_seeds`, `glass_beads`).
    pub medium: Option<String>,
    /// Granular ground: the medium's RFT scale zeta (a horizontal plate's intrusion
    /// stress per unit depth), N/cm^3, in [0.01, 100]; overrides the preset's.
    pub zeta_n_per_cm3: Option<f64>,
    /// A height field's CSV file (heights in mm, one row per line, rows along +Y),
    /// relative to the terrain file.
    pub file: Option<String>,
    /// Node spacing of a height field or gravel, mm, in [0.5, 1000].
    pub cell_mm: Option<f64>,
    /// Position of a height field's first node, mm [default: the grid centred on the
    /// origin].
    pub origin_mm: Option<[f64; 2]>,
    /// A PNG height field's height at full scale (255 or 65535), mm, in (0, 1000].
    pub height_scale_mm: Option<f64>,
    /// Gravel: the seed of its heights (the same seed gives the same ground).
    pub seed: Option<u64>,
    /// Gravel: standard deviation of the heights, mm, in [0, 50] (default 3).
    pub rms_mm: Option<f64>,
    /// Gravel: correlation length, mm, in [1, 500] (default 15).
    pub correlation_mm: Option<f64>,
    /// Gravel: side of the square it covers, centred on the origin, mm, in [100, 20000]
    /// (default 3000).
    pub size_mm: Option<f64>,
    /// Patches, `[[patch]]` tables: a rectangle `x_mm = [from, to]`, `y_mm = [from,
    /// to]`, or a PNG `mask` with `cell_mm` and `origin_mm`; and `friction` (a rigid
    /// patch; on granular ground a slab) or `medium` (a granular patch, only on `flat`
    /// or `granular` ground) (at most [`MAX_PATCHES`]; where they overlap, the last
    /// listed).
    pub patch: Option<Vec<PatchSpec>>,
    /// Where `file` and the patches' masks are looked for (the terrain file's folder; set by
    /// its reader).
    #[serde(skip)]
    pub dir: Option<std::path::PathBuf>,
    /// A slope's angle to the horizontal, deg (`kind = "slope"`), in [0, 45].
    pub angle_deg: Option<f64>,
    /// A slope's uphill direction in its plane, deg from +X_g counter-clockwise
    /// (`kind = "slope"`; default 0, uphill along +X_g), in [-360, 360].
    pub uphill_deg: Option<f64>,
    /// Coulomb friction coefficient (not with `granular`: its drag is resistive force
    /// theory's).
    pub friction: Option<f64>,
    /// Contact stiffness per contact point, N/mm (on granular ground only for its friction
    /// patches, the rigid slabs: the medium's is zeta times the element's area).
    pub stiffness_n_per_mm: Option<f64>,
    /// Contact damping per contact point, N s/m.
    pub damping_n_s_per_m: Option<f64>,
    /// Slip-velocity scale of regularised friction (inertial mode), mm/s.
    pub slip_scale_mm_s: Option<f64>,
}

/// The media presets' names.
fn medium_names() -> Vec<&'static str> {
    rft::MEDIA.iter().map(|m| m.name).collect()
}

/// The granular law of preset `medium` or scale `zeta` N/cm^3 (zeta wins), contact
/// damping `damping` N s/m; `field` names the fields in errors.
fn granular_law(
    medium: Option<&str>,
    zeta: Option<f64>,
    damping: f64,
    field: &dyn Fn(&str) -> String,
) -> Result<Granular, SpecError> {
    let names = medium_names();
    let preset =
        match medium {
            Some(name) => Some(rft::medium(name).ok_or_else(|| {
                SpecError::unknown("granular medium", field("medium"), name, &names)
            })?),
            None => None,
        };
    let zeta = match (zeta, preset) {
        (Some(z), _) => check_range(&field("zeta_n_per_cm3"), z, 0.01, 100.0, "N/cm^3")? * 1e6,
        (None, Some(m)) => m.zeta,
        (None, None) => {
            return Err(SpecError::invalid(
                field("medium"),
                "missing",
                format!(
                    "a medium ({}) or zeta_n_per_cm3 in [0.01, 100] (kind = \"granular\")",
                    names.join(", ")
                ),
            ))
        }
    };
    Ok(Granular {
        zeta,
        damping,
        medium: preset.map_or("custom medium", |p| p.name),
    })
}

/// A patch's `medium`: a preset's name or a table of `medium` and `zeta_n_per_cm3`, as
/// `kind = "granular"` takes them (`field` names the patch's fields in errors).
fn patch_medium(
    value: &toml::Value,
    damping: f64,
    field: &dyn Fn(&str) -> String,
) -> Result<Granular, SpecError> {
    let allowed = || {
        format!(
            "a medium preset's name ({}) or a table with medium and/or zeta_n_per_cm3 \
             (as kind = \"granular\" takes)",
            medium_names().join(", ")
        )
    };
    match value {
        toml::Value::String(name) => granular_law(Some(name), None, damping, field),
        toml::Value::Table(t) => {
            let mut name = None;
            let mut zeta = None;
            for (key, v) in t {
                let at = field(&format!("medium.{key}"));
                match (key.as_str(), v) {
                    ("medium", toml::Value::String(n)) => name = Some(n.as_str()),
                    ("zeta_n_per_cm3", toml::Value::Float(z)) => zeta = Some(*z),
                    ("zeta_n_per_cm3", toml::Value::Integer(z)) => zeta = Some(*z as f64),
                    ("medium", other) => {
                        return Err(SpecError::invalid(at, other.to_string(), allowed()))
                    }
                    ("zeta_n_per_cm3", other) => {
                        return Err(SpecError::invalid(
                            at,
                            other.to_string(),
                            "a number in [0.01, 100] (N/cm^3)",
                        ))
                    }
                    (other, _) => {
                        return Err(SpecError::invalid(
                            field("medium"),
                            format!("unknown field `{other}`"),
                            "a table of medium and zeta_n_per_cm3",
                        ))
                    }
                }
            }
            granular_law(name, zeta, damping, &|f: &str| {
                field(&format!("medium.{f}"))
            })
        }
        other => Err(SpecError::invalid(
            field("medium"),
            other.to_string(),
            allowed(),
        )),
    }
}

/// Most friction patches.
pub const MAX_PATCHES: usize = 1000;

/// One friction patch as written: a rectangle of the ground (mm) or a PNG mask, and its
/// coefficient.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PatchSpec {
    /// X_g range of a rectangle, mm.
    pub x_mm: Option<[f64; 2]>,
    /// Y_g range of a rectangle, mm.
    pub y_mm: Option<[f64; 2]>,
    /// A mask's PNG file (8-bit greyscale or RGB; a pixel at or above half of full scale
    /// belongs; image row 0 the largest Y_g, north up), relative to the terrain file.
    pub mask: Option<String>,
    /// A mask's pixel size, mm, in [0.5, 1000].
    pub cell_mm: Option<f64>,
    /// A mask's lower left corner (the bottom image row's first pixel's outer corner),
    /// mm [default: the mask centred on the origin].
    pub origin_mm: Option<[f64; 2]>,
    /// Coulomb coefficient on it (a rigid patch; not with `medium`).
    pub friction: Option<f64>,
    /// A granular medium on it (not with `friction`): a preset's name (`medium =
    /// "poppy_seeds"`) or the table `kind = "granular"` takes (`medium = { medium =
    /// "glass_beads" }`, `medium = { zeta_n_per_cm3 = 0.6 }`).
    pub medium: Option<toml::Value>,
}

/// Largest mask or height field cell, mm.
const MAX_CELL_MM: f64 = 1000.0;
/// Smallest mask or height field cell, mm.
const MIN_CELL_MM: f64 = 0.5;

/// Largest height field file read, bytes.
pub const MAX_FILE_BYTES: u64 = 64 << 20;

impl TerrainSpec {
    /// The friction patches, checked: finite ranges from low to high, coefficients in
    /// [0.001, 10] or a granular medium (contact damping `damping` N s/m), at most
    /// [`MAX_PATCHES`].
    fn patches(&self, damping: f64) -> Result<Vec<FrictionPatch>, SpecError> {
        let specs = self.patch.as_deref().unwrap_or_default();
        if specs.len() > MAX_PATCHES {
            return Err(SpecError::invalid(
                "patch",
                format!("{} patches", specs.len()),
                format!("at most {MAX_PATCHES}"),
            ));
        }
        specs
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let field = |name: &str| format!("patch {}: {name}", k + 1);
                let (friction, medium) = match (p.friction, &p.medium) {
                    (Some(f), None) => (check_range(&field("friction"), f, 1e-3, 10.0, "")?, None),
                    (None, Some(m)) => {
                        let law = patch_medium(m, damping, &field)?;
                        (Granular::drag_ratio(), Some(law))
                    }
                    (Some(_), Some(_)) => {
                        return Err(SpecError::invalid(
                            field("friction"),
                            "given with medium",
                            "one of friction (a rigid patch's Coulomb coefficient) or medium \
                             (a granular patch), not both",
                        ))
                    }
                    (None, None) => {
                        return Err(SpecError::invalid(
                            field("friction"),
                            "missing",
                            format!(
                                "friction in [0.001, 10] (a rigid patch) or medium ({} or a \
                                 table with medium or zeta_n_per_cm3: a granular patch)",
                                medium_names().join(", ")
                            ),
                        ))
                    }
                };
                match (&p.mask, p.x_mm, p.y_mm) {
                    (None, Some(x), Some(y)) => {
                        for (axis, r) in [("x_mm", x), ("y_mm", y)] {
                            if !(r.iter().all(|v| v.is_finite()) && r[0] < r[1]) {
                                return Err(SpecError::invalid(
                                    field(axis),
                                    format!("{r:?}"),
                                    "[from, to] with from < to, finite (mm)",
                                ));
                            }
                        }
                        for (name, given) in [
                            ("cell_mm", p.cell_mm.is_some()),
                            ("origin_mm", p.origin_mm.is_some()),
                        ] {
                            if given {
                                return Err(SpecError::invalid(
                                    field(name),
                                    "given with a rectangle",
                                    "only with a mask",
                                ));
                            }
                        }
                        Ok(FrictionPatch {
                            x: [x[0] * 1e-3, x[1] * 1e-3],
                            y: [y[0] * 1e-3, y[1] * 1e-3],
                            friction,
                            mask: None,
                            medium,
                        })
                    }
                    (Some(file), None, None) => {
                        let mask = self.mask(file, p, &field)?;
                        let (x, y) = mask.extent();
                        Ok(FrictionPatch {
                            x,
                            y,
                            friction,
                            mask: Some(mask),
                            medium,
                        })
                    }
                    (Some(_), _, _) => Err(SpecError::invalid(
                        field(if p.x_mm.is_some() { "x_mm" } else { "y_mm" }),
                        "given with a mask",
                        "a rectangle (x_mm and y_mm) or a mask, not both",
                    )),
                    (None, x, _) => Err(SpecError::invalid(
                        field(if x.is_none() { "x_mm" } else { "y_mm" }),
                        "missing",
                        "a rectangle (x_mm = [from, to] and y_mm = [from, to], mm) or a \
                         mask = \"FILE.png\" with cell_mm",
                    )),
                }
            })
            .collect()
    }

    /// The path of `name`, relative to the terrain file's folder.
    fn path_of(&self, name: &str) -> std::path::PathBuf {
        match &self.dir {
            Some(d) => d.join(name),
            None => name.into(),
        }
    }

    /// Patch `p`'s mask read from `file` (`field` names the patch's fields in errors).
    fn mask(
        &self,
        file: &str,
        p: &PatchSpec,
        field: &dyn Fn(&str) -> String,
    ) -> Result<PatchMask, SpecError> {
        let cell = p.cell_mm.ok_or_else(|| {
            SpecError::invalid(
                field("cell_mm"),
                "missing",
                format!("a mask's pixel size in [{MIN_CELL_MM}, {MAX_CELL_MM}] mm"),
            )
        })?;
        let cell = check_range(&field("cell_mm"), cell, MIN_CELL_MM, MAX_CELL_MM, "mm")? * 1e-3;
        let origin = match p.origin_mm {
            Some(o) if !o.iter().all(|v| v.is_finite()) => {
                return Err(SpecError::invalid(
                    field("origin_mm"),
                    format!("{o:?}"),
                    "finite [x, y] (mm)",
                ))
            }
            o => o.map(|o| [o[0] * 1e-3, o[1] * 1e-3]),
        };
        let path = self.path_of(file);
        let shown = path.display().to_string();
        let io = |e: std::io::Error| {
            SpecError::invalid(field("mask"), &shown, format!("a readable PNG file ({e})"))
        };
        let bytes = std::fs::metadata(&path).map_err(io)?.len();
        if bytes > MAX_FILE_BYTES {
            return Err(SpecError::invalid(
                field("mask"),
                format!("{shown} ({bytes} bytes)"),
                format!("at most {MAX_FILE_BYTES} bytes"),
            ));
        }
        let bytes = std::fs::read(&path).map_err(io)?;
        PatchMask::from_png(&shown, &bytes, cell, origin).map_err(|e| match e {
            SpecError::Invalid {
                field: f,
                value,
                expected,
            } => SpecError::invalid(field(&f), value, expected),
            other => other,
        })
    }

    /// The ground of `kind`: the plane, a height field's file read, or gravel generated.
    fn ground(&self, kind: &str) -> Result<Box<dyn Ground>, SpecError> {
        let cell = |default: Option<f64>| -> Result<f64, SpecError> {
            let c = self.cell_mm.or(default).ok_or_else(|| {
                SpecError::invalid("cell_mm", "missing", "the node spacing in [0.5, 1000] mm")
            })?;
            Ok(check_range("cell_mm", c, MIN_CELL_MM, MAX_CELL_MM, "mm")? * 1e-3)
        };
        match kind {
            "heightfield" => {
                let name = self.file.as_deref().ok_or_else(|| {
                    SpecError::invalid("file", "missing", "a CSV file of heights in mm")
                })?;
                let path = self.path_of(name);
                let shown = path.display().to_string();
                let io = |e: std::io::Error| {
                    SpecError::invalid("file", &shown, format!("a readable CSV file ({e})"))
                };
                let bytes = std::fs::metadata(&path).map_err(io)?.len();
                if bytes > MAX_FILE_BYTES {
                    return Err(SpecError::invalid(
                        "file",
                        format!("{shown} ({bytes} bytes)"),
                        format!("at most {MAX_FILE_BYTES} bytes"),
                    ));
                }
                let origin = self.origin_mm.map(|o| [o[0] * 1e-3, o[1] * 1e-3]);
                let png = path
                    .extension()
                    .is_some_and(|e| e.eq_ignore_ascii_case("png"));
                if png {
                    let scale = self.height_scale_mm.ok_or_else(|| {
                        SpecError::invalid(
                            "height_scale_mm",
                            "missing",
                            "a PNG's height at full scale in (0, 1000] mm",
                        )
                    })?;
                    let scale = check_range("height_scale_mm", scale, 1e-3, 1000.0, "mm")? * 1e-3;
                    let bytes = std::fs::read(&path).map_err(io)?;
                    return Ok(Box::new(HeightField::from_png(
                        &shown,
                        &bytes,
                        cell(None)?,
                        scale,
                        origin,
                    )?));
                }
                if self.height_scale_mm.is_some() {
                    return Err(SpecError::invalid(
                        "height_scale_mm",
                        "given with a CSV file",
                        "only for a PNG height field (a CSV holds mm)",
                    ));
                }
                let text = std::fs::read_to_string(&path).map_err(io)?;
                Ok(Box::new(HeightField::from_csv(
                    &shown,
                    &text,
                    cell(None)?,
                    origin,
                )?))
            }
            "gravel" => {
                let rms = check_range("rms_mm", self.rms_mm.unwrap_or(3.0), 0.0, 50.0, "mm")?;
                let corr = check_range(
                    "correlation_mm",
                    self.correlation_mm.unwrap_or(15.0),
                    1.0,
                    500.0,
                    "mm",
                )?;
                let size = check_range(
                    "size_mm",
                    self.size_mm.unwrap_or(3000.0),
                    100.0,
                    20000.0,
                    "mm",
                )?;
                Ok(Box::new(HeightField::gravel(
                    self.seed.unwrap_or(1),
                    rms * 1e-3,
                    corr * 1e-3,
                    size * 1e-3,
                    cell(Some(5.0))?,
                )?))
            }
            _ => Ok(Box::new(Flat)),
        }
    }

    /// The granular contact law: the medium's zeta (the preset's, or `zeta_n_per_cm3`);
    /// the elements' areas come with them from the formation the run uses.
    fn granular(&self, damping: f64) -> Result<Granular, SpecError> {
        granular_law(
            self.medium.as_deref(),
            self.zeta_n_per_cm3,
            damping,
            &|f: &str| f.to_string(),
        )
    }

    /// Parses a terrain spec from TOML text.
    pub fn from_toml(text: &str) -> Result<Self, SpecError> {
        toml::from_str(text).map_err(|e| SpecError::Toml {
            what: "terrain spec".into(),
            message: e.to_string(),
        })
    }

    /// The validated terrain.
    pub fn build(&self) -> Result<Terrain, SpecError> {
        let kind = self.kind.as_deref().unwrap_or("flat");
        const KINDS: [&str; 5] = ["flat", "slope", "heightfield", "gravel", "granular"];
        if !KINDS.contains(&kind) {
            return Err(SpecError::unknown("terrain kind", "kind", kind, &KINDS));
        }
        const NOT_GRANULAR: &[&str] = &["flat", "slope", "heightfield", "gravel"];
        let fields: [(&str, bool, &[&str]); 13] = [
            ("medium", self.medium.is_some(), &["granular", "slope"]),
            (
                "zeta_n_per_cm3",
                self.zeta_n_per_cm3.is_some(),
                &["granular", "slope"],
            ),
            ("friction", self.friction.is_some(), NOT_GRANULAR),
            (
                "height_scale_mm",
                self.height_scale_mm.is_some(),
                &["heightfield"],
            ),
            ("angle_deg", self.angle_deg.is_some(), &["slope"]),
            ("uphill_deg", self.uphill_deg.is_some(), &["slope"]),
            ("file", self.file.is_some(), &["heightfield"]),
            ("origin_mm", self.origin_mm.is_some(), &["heightfield"]),
            (
                "cell_mm",
                self.cell_mm.is_some(),
                &["heightfield", "gravel"],
            ),
            ("seed", self.seed.is_some(), &["gravel"]),
            ("rms_mm", self.rms_mm.is_some(), &["gravel"]),
            ("correlation_mm", self.correlation_mm.is_some(), &["gravel"]),
            ("size_mm", self.size_mm.is_some(), &["gravel"]),
        ];
        for (field, given, kinds) in fields {
            if given && !kinds.contains(&kind) {
                return Err(SpecError::invalid(
                    field,
                    format!("given with kind = \"{kind}\""),
                    format!("only with kind = \"{}\"", kinds.join("\" or \"")),
                ));
            }
        }
        let rigid_patches = self
            .patch
            .as_deref()
            .unwrap_or_default()
            .iter()
            .any(|p| p.medium.is_none());
        // A granular slope: a medium on kind = "slope".
        let medium = kind == "granular"
            || (kind == "slope" && (self.medium.is_some() || self.zeta_n_per_cm3.is_some()));
        if medium && kind == "slope" && self.friction.is_some() {
            return Err(SpecError::invalid(
                "friction",
                "given with a medium on kind = \"slope\"",
                "a slope of Coulomb friction or of a granular medium (its drag is resistive \
                 force theory's), not both",
            ));
        }
        if medium && self.stiffness_n_per_mm.is_some() && !rigid_patches {
            return Err(SpecError::invalid(
                "stiffness_n_per_mm",
                format!("given with kind = \"{kind}\" of a granular medium and no friction patch"),
                "only with kind = \"flat\", \"slope\", \"heightfield\" or \"gravel\", or on \
                 granular ground for its friction patches (rigid slabs)",
            ));
        }
        if let Some(k) = self
            .patch
            .as_deref()
            .unwrap_or_default()
            .iter()
            .position(|p| p.medium.is_some())
        {
            if !["flat", "granular"].contains(&kind) {
                return Err(SpecError::invalid(
                    format!("patch {}: medium", k + 1),
                    format!("given with kind = \"{kind}\""),
                    "a granular patch only on level ground, kind = \"flat\" or \"granular\" \
                     (resistive force theory on a slope or a height field is not modelled)",
                ));
            }
        }
        let slope = (kind == "slope")
            .then(|| -> Result<Slope, SpecError> {
                Ok(Slope {
                    angle: check_range(
                        "angle_deg",
                        self.angle_deg.ok_or_else(|| {
                            SpecError::invalid(
                                "angle_deg",
                                "missing",
                                "a slope's angle in [0, 45] deg (kind = \"slope\")",
                            )
                        })?,
                        0.0,
                        45.0,
                        "deg",
                    )?
                    .to_radians(),
                    uphill: check_range(
                        "uphill_deg",
                        self.uphill_deg.unwrap_or(0.0),
                        -360.0,
                        360.0,
                        "deg",
                    )?
                    .to_radians(),
                })
            })
            .transpose()?;
        let ground = self.ground(kind)?;
        let friction = check_range(
            "friction",
            self.friction.unwrap_or(DEFAULT_FRICTION),
            1e-3,
            10.0,
            "",
        )?;
        let stiffness = check_range(
            "stiffness_n_per_mm",
            self.stiffness_n_per_mm
                .unwrap_or(DEFAULT_STIFFNESS_N_PER_MM),
            0.01,
            1e5,
            "N/mm",
        )?;
        let damping = check_range(
            "damping_n_s_per_m",
            self.damping_n_s_per_m.unwrap_or(DEFAULT_DAMPING_N_S_PER_M),
            0.0,
            1e6,
            "N s/m",
        )?;
        let slip = check_range(
            "slip_scale_mm_s",
            self.slip_scale_mm_s.unwrap_or(DEFAULT_SLIP_SCALE_MM_S),
            1e-6,
            100.0,
            "mm/s",
        )?;
        let rigid = Coulomb {
            stiffness: stiffness * 1e3,
            damping,
        };
        let terrain = if medium {
            let law = self.granular(damping)?;
            Terrain::new(ground, Granular::drag_ratio(), Box::new(law), slip * 1e-3)
                .named(law.name())
                .with_medium(law.medium, law.zeta)
                .with_slab(rigid)
                .of_kind(kind)
        } else {
            Terrain::new(ground, friction, Box::new(rigid), slip * 1e-3).of_kind(kind)
        };
        let patches = self.patches(damping)?;
        let terrain = terrain.with_patches(patches);
        Ok(match slope {
            Some(s) => terrain.on_slope(s),
            None => terrain,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_and_errors() {
        let t = TerrainSpec::default().build().unwrap();
        assert_eq!(t.friction(1.0, 2.0), DEFAULT_FRICTION);
        assert_eq!(t.contact().linear_spring(), Some((2e4, 40.0)));
        let err = TerrainSpec::from_toml("friction = -1.0")
            .unwrap()
            .build()
            .unwrap_err()
            .to_string();
        assert!(err.contains("friction") && err.contains("-1"), "{err}");
        let err = TerrainSpec::from_toml("kind = \"sand\"")
            .unwrap()
            .build()
            .unwrap_err()
            .to_string();
        assert!(err.contains("sand") && err.contains("flat"), "{err}");
        assert!(TerrainSpec::from_toml("frction = 1").is_err());
        for (text, field) in [
            ("kind = \"slope\"", "angle_deg"),
            ("kind = \"slope\"\nangle_deg = 50", "angle_deg"),
            (
                "kind = \"slope\"\nangle_deg = 5\nuphill_deg = nan",
                "uphill_deg",
            ),
            ("angle_deg = 5", "angle_deg"),
        ] {
            let err = TerrainSpec::from_toml(text)
                .unwrap()
                .build()
                .unwrap_err()
                .to_string();
            assert!(err.contains(field), "{text}: {err}");
        }
    }

    #[test]
    fn gravity_leans_downhill_on_a_slope_and_keeps_its_size() {
        let t = TerrainSpec::from_toml("kind = \"slope\"\nangle_deg = 30\nuphill_deg = 90")
            .unwrap()
            .build()
            .unwrap();
        let g = t.gravity();
        let gravity = wormesh_core::GRAVITY;
        // Uphill along +Y_g: the pull is g sin 30 deg towards -Y_g, the normal part g cos 30.
        assert!(g.x.abs() < 1e-12 && (g.y + 0.5 * gravity).abs() < 1e-12);
        assert!((g.z + gravity * 30f64.to_radians().cos()).abs() < 1e-12);
        assert!((g.norm() - gravity).abs() < 1e-12);
        assert!(t.name().contains("slope of 30"), "{}", t.name());
        let flat = TerrainSpec::default().build().unwrap();
        assert_eq!(flat.gravity(), nalgebra::Vector3::new(0.0, 0.0, -gravity));
    }
}
